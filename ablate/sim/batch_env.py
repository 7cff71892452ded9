"""The loco-manipulation task as a batch of simulations over ``mujoco.batch`` (torch-free).

One model, ``n_envs`` simulations on a thread pool; a control step is one
``Batch.step(nstep=decimation)`` and everything else (support, reaching,
observations, rewards, terminations, resets) is numpy or compiled passes over all envs at
once. This class builds the model and the batch, holds the per-env state (its attributes
are ``ablate.sim.step.state``'s) and calls the step's parts in order; each part is a module
of ``ablate.sim.step`` (actions, forces, physics, terminations, resets, observe).

Observations are ``{"loco": (n, d_loco), "arm": (n, d_arm)}`` float32; actions are
``(n, a_loco + a_arm)``, loco first, each branch's block its applied joints then its
unapplied extras; rewards are ``(n, 2)`` float32, columns ``[loco, arm]``. ``step``
returns SB3's ``(obs, rewards, dones, infos)``; the rest of what a step produced is its
``StepReport`` (``ablate.sim.step_report``), ``report``. The stable-baselines3 ``VecEnv``
over this class is ``ablate.learn.sb3_env.LocoManipVecEnv``.
"""

from __future__ import annotations

from typing import Any, Literal

import mujoco
import mujoco.batch
import numpy as np

from ablate.sim.compiled_observations import CompiledObservations
from ablate.sim.compiled_rewards import CompiledRewards
from ablate.sim.frame import Bindings, gather
from ablate.sim.model import SimModel, build_model
from ablate.sim.reaching import TaskLevel, reach_outcomes
from ablate.sim.step import actions as step_actions
from ablate.sim.step import forces, observe, physics, resets, terminations
from ablate.sim.step.levels import TaskLevels
from ablate.sim.step.state import EnvState
from ablate.sim.step_report import COUNTERS, StepReport
from ablate.sim.support import PelvisSupport
from ablate.spec.schema import BRANCHES, RunConfig
from ablate.spec.terms import check_term_names

# A persistent batch keeps one MjData per env, so that the stage computed after each step
# (positions and velocities, for the observations) is where the next step starts, free;
# it is used while that memory stays under this bound, which it does for the humanoid
# at any n_envs here (34 kB each) and for the G1 (855 kB each) up to ~600 envs.
PERSISTENT_MEMORY_BYTES = 512 * 2**20

# SB3's VecEnvStepReturn: obs (branch -> (n, d) float32), rewards (n, 2) float32, dones (n,),
# infos (one dict per env: terminal_observation, TimeLimit.truncated, diverged where done)
StepReturn = tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, list[dict[str, Any]]]


class LocoManipBatchEnv(EnvState):
    """n_envs copies of the task of one resolved record (see the module docstring).

    After each step, besides the returned values: ``report`` (a ``StepReport``: reward
    terms, falls, truncations, divergences, terminal observations, this step's counts;
    ``reward_terms``, ``truncated``, ``terminal_obs`` read it), ``counters`` (``COUNTERS``
    -> cumulative since ``reset_counters``), ``level``,
    ``reach_rate``, ``ee_pos_body`` (n, 3: where the hand ended the step, also in the envs
    that were then reset), ``target_body`` (n, 3: the target the next step aims at, new
    where one was respawned or the env reset), ``last_applied_actions``
    (n, a_loco_applied + a_arm_applied). Body-frame positions are from the shoulder.

    ``protocol_mode`` builds the task from ``config.evaluation`` (its seed, support and
    target rules; standing: zero command, walking: ``walking_command``) with no
    curriculum; ``seed`` is then ignored, so every policy meets the same targets.
    """

    render_mode = None

    def __init__(
        self,
        config: RunConfig,
        *,
        seed: int,
        n_envs: int | None = None,
        protocol_mode: Literal["standing", "walking"] | None = None,
        n_threads: int | None = None,
    ) -> None:
        self.config = config
        self.task = config.task
        self.protocol_mode = protocol_mode
        if n_envs is None:
            n_envs = config.evaluation.n_envs if protocol_mode else config.budget.n_envs
        self.sim: SimModel = build_model(config)
        nbytes = mujoco.MjData(self.sim.model).nbuffer * n_envs
        self.batch = mujoco.batch.Batch(
            self.sim.model,
            n_envs,
            nthread=n_threads or 0,
            persistent=nbytes <= PERSISTENT_MEMORY_BYTES,
        )
        self.b = Bindings(self.batch)
        # a stored record may name a term this version no longer has
        check_term_names(
            {br: getattr(config.observations, br) for br in BRANCHES},
            {br: getattr(config.rewards, br) for br in BRANCHES},
        )

        self.init_constants(config, self.sim, protocol_mode)
        self._observe = CompiledObservations(self.obs_terms, config.observations.clip)
        step_actions.check_applied_dims(self.applied_dims, self.sim)
        self.num_envs = n_envs
        self.observation_space = observe.observation_space(self.obs_dims, config.observations.clip)
        self.action_space = step_actions.action_space(self.n_actions, config.control.action_clip)

        self._levels = TaskLevels(config, protocol_mode)
        self.curriculum = self._levels.curriculum
        self.seed_value = seed if protocol_mode is None else config.evaluation.seed
        self.reseed(self.seed_value)

        self.support = PelvisSupport(config.support, self.sim.total_mass, self.sim.nominal_height)
        self._rewards = CompiledRewards(self.weights, self.reward_scale)
        self.free_qadr, self.free_dadr = resets.free_joint_addresses(self.sim)
        self.nominal_ctrl = resets.nominal_controls(self.sim)
        self.joint_qadr = np.concatenate([self.sim.qpos_adr[g] for g in ("loco", "arm", "held")])
        self.init_episodes(n_envs)
        # when a list, each physics call appends the (n, nstate) state it starts from (benchmarks)
        self.physics_log: list[np.ndarray] | None = None

        self._init_state = resets.nominal_state(self.batch, self.b, self.sim, self.nominal_ctrl)
        self.feet_z0 = self.b.xpos[0, self.sim.foot_bodies, 2].copy()
        loco_joints = list(self.sim.joints["loco"])
        self.hip_index = np.array(
            [loco_joints.index(j) for j in config.robot.hip_joints or ()], dtype=np.int64
        )
        self._warnings = physics.warning_counts(self.batch)

    @staticmethod
    def n_actions_of(config: RunConfig) -> int:
        """Actor outputs of both branches, extras included: the action vector's width."""
        return int(config.derived.loco.action + config.derived.arm.action)

    # ------------------------------------------------------------------ the task level

    @property
    def task_level(self) -> TaskLevel:
        return self._levels.current()

    @property
    def reward_terms(self) -> dict[str, np.ndarray]:
        """The last step's weighted reward terms, "loco/vx" -> (n,)."""
        return self.report.reward_terms

    @property
    def truncated(self) -> np.ndarray:
        """(n,) bool: the envs whose episode hit its time limit in the last step."""
        return self.report.truncated

    @property
    def terminal_obs(self) -> dict[str, np.ndarray]:
        """branch -> (n, d) float32, valid where the env ended in the last step."""
        return self.report.terminal_obs

    @property
    def level(self) -> int:
        """The curriculum level of the whole batch; -1 in protocol mode (the protocol's task)."""
        return -1 if self.curriculum is None else self.curriculum.level

    @property
    def reach_rate(self) -> float:
        """Validated fraction of the last ``curriculum.window`` targets (protocol mode: all)."""
        if self.curriculum is not None:
            return self.curriculum.reach_rate
        return self.counters["validated"] / max(self.counters["targets"], 1)

    def reseed(self, seed: int) -> None:
        """Restart the random streams from ``seed`` (the next ``reset`` draws from them)."""
        self.seed_value = seed
        # independent streams, so that e.g. the initial states do not depend on how many
        # targets a policy happened to finish; a SeedSequence's k-th child does not depend on
        # how many are spawned after it, so a new stream goes last and the others keep theirs
        init_seq, target_seq, command_seq, push_seq = np.random.SeedSequence(seed).spawn(4)
        self._rng_init = np.random.default_rng(init_seq)
        self._rng_target = np.random.default_rng(target_seq)
        self._rng_command = np.random.default_rng(command_seq)
        self._rng_push = np.random.default_rng(push_seq)

    def reset_counters(self) -> None:
        self.counters = dict.fromkeys(COUNTERS, 0)

    # ------------------------------------------------------------------ reset and step

    def reset(self) -> dict[str, np.ndarray]:
        everyone = np.arange(self.num_envs)
        frame = resets.reset_envs(self, everyone)
        if self.curriculum is not None and self.task.stagger_episodes:
            # without this every env times out on the same step, and each iteration that holds
            # it sees the whole batch respawn at once (a dip in reward and reaches)
            self.episode_step[:] = self._rng_init.integers(
                0, self.episode_steps_limit, everyone.size
            )
        self.ee_pos_body[:] = frame.ee
        observe.observe_rows(self, everyone, frame)
        self.report.truncated = np.zeros(self.num_envs, dtype=bool)
        self.reset_infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        return {br: self._obs[br].copy() for br in BRANCHES}

    def step(self, actions: np.ndarray) -> StepReturn:
        """One control step of every env: ``(obs, rewards, dones, infos)``, and ``report``."""
        return self._step(self._validate_actions(actions))

    def close(self) -> None:
        pass

    # ------------------------------------------------------------------ the step

    def _validate_actions(self, actions: np.ndarray) -> np.ndarray:
        return step_actions.validate_actions(actions, (self.num_envs, self.n_actions))

    def _step(self, actions: np.ndarray) -> StepReturn:
        n = self.num_envs
        level = self.task_level
        # actions, support and pushes, physics
        step_actions.apply_actions(self, actions)
        forces.apply_forces(self, level.support)
        diverged, self._warnings = physics.advance(
            self.batch, self.b, self.decimation, self._warnings, self.physics_log
        )
        any_diverged = bool(diverged.any())

        # the new state: reaches, rewards, terminations and counts
        everyone = slice(None)
        frame = gather(self.sim, self.b, everyone, self.free_qadr, self.free_dadr)
        self.steps_since_spawn += 1
        self.episode_step += 1
        outcomes, dist = reach_outcomes(
            level,
            frame.ee,
            self.target_body,
            self.ee_at_spawn,
            self.steps_since_spawn,
            frame.palm_dir,
            self.palm_cmd,
        )
        if any_diverged:
            terminations.drop_outcomes(outcomes, diverged)
        # rows=everyone makes the inputs views of the env's arrays: the observations below
        # see the targets respawned after the rewards
        inputs = observe.term_inputs(self, frame, everyone, dist)
        rewards, term_values = self._rewards(inputs)
        fell, truncated, dones = terminations.terminations(
            frame,
            self._fall_height,
            self._fall_up_z,
            self.episode_step,
            self.episode_steps_limit,
            diverged,
        )
        if any_diverged:
            terminations.zero_rewards(rewards, term_values, diverged)
        # every target that ends this step, by an outcome or with its episode
        any_outcome = outcomes.any
        ended = any_outcome | dones
        counts = terminations.count_step(outcomes, ended, fell, diverged, self.counters)
        if self.curriculum is not None:
            self.curriculum.record(outcomes.validated[ended], n, counts.falls)

        # what the next step starts from; targets reached in envs that go on are respawned
        self.ee_pos_body = frame.ee.copy()
        self.prev_dist = dist
        self.feet_prev = frame.feet_world.copy()
        self.gait_phase = (self.gait_phase + self.dt * self.task.gait_frequency) % 1.0
        respawn = np.flatnonzero(any_outcome & ~dones)
        if respawn.size:
            resets.spawn_targets(self, respawn, frame.ee[respawn])

        # observations of the post-step state; for done envs these are the terminal ones
        for br in BRANCHES:
            self._observe(inputs, br, self._obs[br])
        self.report = StepReport(
            term_matrices=term_values,
            term_keys=self._reward_keys,
            fell=fell,
            truncated=truncated,
            diverged=diverged,
            terminal_obs=self._terminal_obs,
            counts=counts,
        )
        done_ids = np.flatnonzero(dones)
        infos = observe.terminal_infos(self._obs, self._terminal_obs, done_ids, truncated, diverged)
        if done_ids.size:
            # ee_pos_body keeps where the hand ended the step, also for the envs reset here
            observe.observe_rows(self, done_ids, resets.reset_envs(self, done_ids))
        obs = {br: self._obs[br].copy() for br in BRANCHES}
        return obs, rewards.astype(np.float32), dones, infos  # type: ignore[return-value]

    def place_target_markers(self) -> None:
        """Move each env's mocap marker to its target, for rendering (``resets``'s function)."""
        resets.place_target_markers(self)
