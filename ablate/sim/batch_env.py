"""The loco-manipulation task as a batch of simulations over ``mujoco.batch`` (torch-free).

One model, ``n_envs`` simulations on a thread pool; a control step is one
``Batch.step(nstep=decimation)`` and everything else (support, reaching,
observations, rewards, terminations, resets) is numpy over all envs at once.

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
from gymnasium import spaces

from ablate.errors import UserError
from ablate.sim.compiled_controls import write_controls
from ablate.sim.compiled_inputs import feet_quantities
from ablate.sim.compiled_observations import CompiledObservations
from ablate.sim.compiled_rewards import CompiledRewards
from ablate.sim.curriculum import Curriculum
from ablate.sim.frame import Bindings, Frame, gather, to_world
from ablate.sim.linalg import norm
from ablate.sim.model import SimModel, build_model
from ablate.sim.reaching import TaskLevel, reach_outcomes, sample_palm_dirs, sample_targets
from ablate.sim.step_report import COUNTERS, StepCounts, StepReport
from ablate.sim.support import PelvisSupport
from ablate.sim.terms import TermInputs
from ablate.spec.schema import BRANCHES, RunConfig
from ablate.spec.terms import check_term_names

# A persistent batch keeps one MjData per env, so that the stage computed after each step
# (positions and velocities, for the observations) is where the next step starts, free;
# it is used while that memory stays under this bound, which it does for the humanoid
# at any n_envs here (34 kB each) and for the G1 (855 kB each) up to ~600 envs.
PERSISTENT_MEMORY_BYTES = 512 * 2**20

# the stages each step computes at its new state (positions and velocities: what the
# observations read); a persistent batch's next step continues from them
STEP_STAGE = int(mujoco.mjtStage.mjSTAGE_VEL)


# SB3's VecEnvStepReturn: obs (branch -> (n, d) float32), rewards (n, 2) float32, dones (n,),
# infos (one dict per env: terminal_observation, TimeLimit.truncated, diverged where done)
StepReturn = tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, list[dict[str, Any]]]


class LocoManipBatchEnv:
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

        derived = config.derived
        self.obs_terms = {br: tuple(getattr(derived, br).obs_terms) for br in BRANCHES}
        self.obs_dims = {br: getattr(derived, br).obs for br in BRANCHES}
        self._observe = CompiledObservations(self.obs_terms, config.observations.clip)
        self.action_dims = {br: getattr(derived, br).action for br in BRANCHES}
        self.applied_dims = {br: getattr(derived, br).action_applied for br in BRANCHES}
        for br in BRANCHES:
            if self.applied_dims[br] != len(self.sim.joints[br]):
                raise UserError(
                    f"{self.applied_dims[br]} applied actions for {len(self.sim.joints[br])} joints",
                    field=f"derived.{br}.action_applied",
                )
        self.n_actions = self.action_dims["loco"] + self.action_dims["arm"]
        clip = config.observations.clip
        observation_space = spaces.Dict(
            {br: spaces.Box(-clip, clip, (self.obs_dims[br],), np.float32) for br in BRANCHES}
        )
        a_clip = config.control.action_clip
        action_space = spaces.Box(-a_clip, a_clip, (self.n_actions,), np.float32)
        self.num_envs = n_envs
        self.observation_space = observation_space
        self.action_space = action_space

        self._levels: dict[int, TaskLevel] = {}
        if protocol_mode is None:
            assert config.curriculum.levels is not None
            self.curriculum = Curriculum(
                config.curriculum.levels,
                config.curriculum.start_level,
                config.curriculum.window,
                fall_window=config.curriculum.fall_window,
            )
            self._protocol_level: TaskLevel | None = None
            self.seed_value = seed
        else:
            if protocol_mode not in ("standing", "walking"):
                raise ValueError(
                    f"protocol_mode must be 'standing' or 'walking', got {protocol_mode!r}"
                )
            self.curriculum = None  # type: ignore[assignment]
            self._protocol_level = TaskLevel.from_protocol(
                config.evaluation, protocol_mode, config.task
            )
            self.seed_value = config.evaluation.seed
        self.reseed(self.seed_value)

        self.support = PelvisSupport(config.support, self.sim.total_mass, self.sim.nominal_height)
        self.dt = float(derived.policy_dt)
        self.decimation = int(config.control.decimation or 1)
        self.episode_steps_limit = int(derived.episode_steps)
        # training only: the protocol measures the undisturbed robot
        self.push_every = None if protocol_mode else derived.push_interval_steps
        self.action_scale = float(config.control.action_scale or 1.0)
        self.weights = {br: dict(getattr(config.rewards, br)) for br in BRANCHES}
        self.reward_scale = self.dt if config.rewards.scale_by_dt else 1.0
        # the fall rule's thresholds: base height, and the body z axis's world z (cos of tilt)
        self._fall_height = self.task.fall_height_fraction * self.sim.nominal_height
        self._fall_up_z = float(np.cos(self.task.fall_tilt))
        # per branch, in the record's order: the report's keys, and the terms themselves
        self._reward_keys: dict[str, tuple[str, ...]] = {
            br: tuple(f"{br}/{name}" for name in self.weights[br]) for br in BRANCHES
        }
        self._rewards = CompiledRewards(self.weights, self.reward_scale)
        free = self.sim.model.body_jntadr[self.sim.base_body]
        self.free_qadr = int(self.sim.model.jnt_qposadr[free])
        self.free_dadr = int(self.sim.model.jnt_dofadr[free])
        self.nominal_ctrl = np.zeros(self.sim.model.nu)
        for g in ("loco", "arm", "held"):
            self.nominal_ctrl[self.sim.actuators[g]] = self.sim.nominal_joint_pos[g]
        self.joint_qadr = np.concatenate([self.sim.qpos_adr[g] for g in ("loco", "arm", "held")])

        n = n_envs
        self.commands = np.zeros((n, 3))
        self.gait_phase = np.zeros(n)
        self.episode_step = np.zeros(n, dtype=np.int64)
        self.actions = {br: np.zeros((n, self.action_dims[br])) for br in BRANCHES}
        self.prev_actions = {br: np.zeros((n, self.action_dims[br])) for br in BRANCHES}
        self.prev2_actions = {br: np.zeros((n, self.action_dims[br])) for br in BRANCHES}
        self.target_body = np.zeros((n, 3))
        self.palm_cmd = np.zeros((n, 3))
        self.ee_at_spawn = np.zeros((n, 3))
        self.steps_since_spawn = np.zeros(n, dtype=np.int64)
        self.prev_dist = np.zeros(n)
        self.feet_prev = np.zeros((n, 2, 3))
        self.ee_pos_body = np.zeros((n, 3))
        self.last_applied_actions = np.zeros(
            (n, self.applied_dims["loco"] + self.applied_dims["arm"])
        )
        self._terminal_obs: dict[str, np.ndarray] = {
            br: np.zeros((n, self.obs_dims[br]), np.float32) for br in BRANCHES
        }
        self.report = StepReport(
            fell=np.zeros(n, dtype=bool),
            truncated=np.zeros(n, dtype=bool),
            diverged=np.zeros(n, dtype=bool),
            terminal_obs=self._terminal_obs,
        )
        self.counters = dict.fromkeys(COUNTERS, 0)
        self._obs = {br: np.zeros((n, self.obs_dims[br]), np.float32) for br in BRANCHES}
        # when a list, each physics call appends the (n, nstate) state it starts from (benchmarks)
        self.physics_log: list[np.ndarray] | None = None

        self.batch.reset()
        self.b.qpos[:] = self.sim.init_qpos
        self.b.ctrl[:] = self.nominal_ctrl
        self.batch.forward(stage=STEP_STAGE)
        self._init_state = self.batch.state[0].copy()
        self.feet_z0 = self.b.xpos[0, self.sim.foot_bodies, 2].copy()
        loco_joints = list(self.sim.joints["loco"])
        self.hip_index = np.array(
            [loco_joints.index(j) for j in config.robot.hip_joints or ()], dtype=np.int64
        )
        self._warnings = self._warning_counts()

    @staticmethod
    def n_actions_of(config: RunConfig) -> int:
        """Actor outputs of both branches, extras included: the action vector's width."""
        return int(config.derived.loco.action + config.derived.arm.action)

    # ------------------------------------------------------------------ the task level

    @property
    def task_level(self) -> TaskLevel:
        if self._protocol_level is not None:
            return self._protocol_level
        index = self.curriculum.level
        if index not in self._levels:
            self._levels[index] = TaskLevel.from_level(
                self.curriculum.levels[index],
                self.config.task,
                self.config.derived.target_min_distance[index],
            )
        return self._levels[index]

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
        # targets a policy happened to finish
        # (a SeedSequence's k-th child is the same whatever is spawned after it, so the push
        # stream, added last, left the other three as they were)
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
        frame = self._reset_envs(everyone)
        if self.curriculum is not None and self.task.stagger_episodes:
            # without this every env times out on the same step, and each iteration that holds
            # it sees the whole batch respawn at once (a dip in reward and reaches)
            self.episode_step[:] = self._rng_init.integers(
                0, self.episode_steps_limit, everyone.size
            )
        self.ee_pos_body[:] = frame.ee
        self._obs_rows(everyone, frame)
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
        actions = np.asarray(actions)
        expected = (self.num_envs, self.n_actions)
        if actions.shape != expected:
            raise ValueError(
                f"actions must have shape {expected} (loco then arm), got {actions.shape}"
            )
        if actions.dtype.kind not in "iufc":  # np.number
            raise ValueError(f"actions must be numeric, got {actions.dtype}")
        actions = actions.astype(np.float64)
        # a finite sum proves every action finite; only a non-finite one (or an overflow)
        # needs the per-env look
        if not np.isfinite(np.add.reduce(actions, axis=None)):
            bad = ~np.isfinite(actions).all(axis=1)
            if not bad.any():
                return actions
            envs = np.flatnonzero(bad)
            shown = ", ".join(map(str, envs[:10])) + (", ..." if len(envs) > 10 else "")
            raise ValueError(f"non-finite (NaN or inf) actions in envs {shown}")
        return actions

    def _apply_actions(self, actions: np.ndarray) -> None:
        clipped = np.empty_like(actions)
        applied = np.empty((self.num_envs, self.applied_dims["loco"] + self.applied_dims["arm"]))
        write_controls(
            actions,
            float(self.config.control.action_clip),
            self.action_dims["loco"],
            self.applied_dims["loco"],
            self.applied_dims["arm"],
            bool(self.config.actions.loco.zeroed),  # a zeroed branch's joints stay at nominal
            bool(self.config.actions.arm.zeroed),
            self.sim.actuators["loco"],
            self.sim.actuators["arm"],
            self.sim.nominal_joint_pos["loco"],
            self.sim.nominal_joint_pos["arm"],
            self.action_scale,
            self.b.ctrl,
            clipped,
            applied,
        )
        split = self.action_dims["loco"]
        blocks = {"loco": clipped[:, :split], "arm": clipped[:, split:]}
        for br in BRANCHES:
            self.prev2_actions[br], self.prev_actions[br] = self.prev_actions[br], self.actions[br]
            self.actions[br] = blocks[br]
        self.last_applied_actions = applied

    def _apply_support(self, strength: float) -> None:
        xfrc = self.b.xfrc_applied
        if strength <= 0.0:
            xfrc[:, self.sim.base_body] = 0.0
            return
        qpos, qvel = self.b.qpos, self.b.qvel
        rot = self.b.xmat[:, self.sim.base_body].reshape(-1, 3, 3)
        self.support.wrench_into(
            strength,
            qpos[:, self.free_qadr + 2],
            qvel[:, self.free_dadr + 2],
            rot,
            qvel[:, self.free_dadr + 3 : self.free_dadr + 6],
            xfrc[:, self.sim.base_body],
        )

    def _push(self) -> None:
        """Kick the base of every env whose episode reaches a multiple of ``push_every`` steps
        with this step: U(-v, v) added to its world x and y velocities."""
        assert self.push_every is not None
        due = np.flatnonzero((self.episode_step + 1) % self.push_every == 0)
        if due.size:
            v = self.task.push_velocity
            kick = self._rng_push.uniform(-v, v, (due.size, 2))
            self.b.qvel[due, self.free_dadr : self.free_dadr + 2] += kick

    def _warning_counts(self) -> np.ndarray:
        return self.batch.warning[:, :, 1].sum(axis=1)

    def _physics(self) -> np.ndarray:
        """Advance every env one control step; (n,) bool of those that diverged."""
        failed = np.zeros(self.num_envs, dtype=bool)
        if self.physics_log is not None:
            self.physics_log.append(self.batch.state.copy())
        try:
            self.batch.step(nstep=self.decimation, stage=STEP_STAGE)
        except mujoco.batch.SimulationError as err:
            failed[err.ids] = True
        warnings = self._warning_counts()
        diverged = failed | (warnings > self._warnings)
        self._warnings = warnings
        qpos, qvel = self.b.qpos, self.b.qvel
        # a finite sum proves the whole state finite; only otherwise look env by env
        if not np.isfinite(np.add.reduce(qpos, axis=None) + np.add.reduce(qvel, axis=None)):
            diverged |= ~np.isfinite(qpos).all(axis=1) | ~np.isfinite(qvel).all(axis=1)
        return diverged

    def _inputs(self, frame: Frame, rows: np.ndarray | slice, dist: np.ndarray) -> TermInputs:
        contact, speed, lift = feet_quantities(
            frame.feet_world, self.feet_prev[rows], self.feet_z0, self.task.contact_margin, self.dt
        )
        level = self.task_level
        return TermInputs(
            frame=frame,
            level=level,
            commands=self.commands[rows],
            gait_phase=self.gait_phase[rows],
            actions={br: self.actions[br][rows] for br in BRANCHES},
            prev_actions={br: self.prev_actions[br][rows] for br in BRANCHES},
            prev2_actions={br: self.prev2_actions[br][rows] for br in BRANCHES},
            target=self.target_body[rows],
            palm_cmd=self.palm_cmd[rows],
            steps_since_spawn=self.steps_since_spawn[rows],
            dist=dist,
            prev_dist=self.prev_dist[rows],
            foot_contact=contact,
            foot_speed=speed,
            foot_lift=lift,
            hip_index=self.hip_index,
            contact_margin=self.task.contact_margin,
            nominal_height=self.sim.nominal_height,
            workspace_radius=level.target.workspace_radius,
            kernels=self.task.reward_kernels,
            standing_command=self.task.standing_command,
            policy_dt=self.dt,
        )

    def _step(self, actions: np.ndarray) -> StepReturn:
        n = self.num_envs
        level = self.task_level
        self._apply_actions(actions)
        self._apply_support(level.support)
        if self.push_every is not None:
            self._push()
        diverged = self._physics()
        any_diverged = bool(diverged.any())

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
            # a diverged simulation's hand is wherever MuJoCo's reset left it: no outcome
            for name in ("validated", "position_only", "timeout"):
                getattr(outcomes, name)[diverged] = False
        # rows=everyone makes the inputs views of the env's arrays: the observations below
        # see the targets respawned after the rewards
        inputs = self._inputs(frame, everyone, dist)

        rewards, term_values = self._rewards(inputs)

        up_z = -frame.gravity[:, 2]
        fell = (frame.height < self._fall_height) | (up_z < self._fall_up_z)
        fell &= ~diverged
        truncated = (self.episode_step >= self.episode_steps_limit) & ~fell & ~diverged
        dones = fell | truncated | diverged
        if any_diverged:
            rewards[diverged] = 0.0
            for values in term_values.values():
                values[:, diverged] = 0.0

        # every target that ends this step, by an outcome or with its episode
        any_outcome = outcomes.any
        ended = any_outcome | dones
        counts = StepCounts(
            targets=int(np.count_nonzero(ended)),
            validated=int(np.count_nonzero(outcomes.validated)),
            position_only=int(np.count_nonzero(outcomes.position_only)),
            timeouts=int(np.count_nonzero(outcomes.timeout)),
            falls=int(np.count_nonzero(fell)),
            diverged=int(np.count_nonzero(diverged)),
            env_steps=n,
        )
        for name in COUNTERS:
            self.counters[name] += getattr(counts, name)
        if self.curriculum is not None:
            self.curriculum.record(outcomes.validated[ended], n, counts.falls)

        self.ee_pos_body = frame.ee.copy()
        self.prev_dist = dist
        self.feet_prev = frame.feet_world.copy()
        self.gait_phase = (self.gait_phase + self.dt * self.task.gait_frequency) % 1.0

        respawn = np.flatnonzero(any_outcome & ~dones)
        if respawn.size:
            self._spawn_targets(respawn, frame.ee[respawn])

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
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        done_ids = np.flatnonzero(dones)
        if done_ids.size:
            for br in BRANCHES:
                terminal = np.nan_to_num(self._obs[br][done_ids], nan=0.0, posinf=0.0, neginf=0.0)
                self._terminal_obs[br][done_ids] = terminal
            for i in done_ids:
                infos[i] = {
                    "terminal_observation": {
                        br: self._terminal_obs[br][i].copy() for br in BRANCHES
                    },
                    "TimeLimit.truncated": bool(truncated[i]),
                }
                if diverged[i]:
                    infos[i]["diverged"] = True
            # ee_pos_body keeps where the hand ended the step, also for the envs reset here
            self._obs_rows(done_ids, self._reset_envs(done_ids))
        obs = {br: self._obs[br].copy() for br in BRANCHES}
        return obs, rewards.astype(np.float32), dones, infos  # type: ignore[return-value]

    def place_target_markers(self) -> None:
        """Move each env's mocap marker to its target, in the world, for rendering a batch state.

        Not part of the step: the marker has no physics, but a write to ``mocap_pos`` makes
        the persistent batch's next step recompute the position and velocity stages that it
        otherwise continues from (~8% of the G1's physics per step); the evaluation's renderer
        places its own marker in its copy of the data.
        """
        rot = self.b.xmat[:, self.sim.base_body].reshape(-1, 3, 3)
        shoulder = self.b.xpos[:, self.sim.shoulder_body]
        self.b.mocap_pos[:, self.sim.target_mocap] = shoulder + to_world(rot, self.target_body)

    # ------------------------------------------------------------------ resets

    def _spawn_targets(self, ids: np.ndarray, ee: np.ndarray) -> None:
        level = self.task_level
        target = sample_targets(self._rng_target, ee, level.target, level.azimuth)
        self.target_body[ids] = target
        self.palm_cmd[ids] = sample_palm_dirs(self._rng_target, ids.size, level)
        self.ee_at_spawn[ids] = ee
        self.steps_since_spawn[ids] = 0
        self.prev_dist[ids] = norm(ee - target, axis=1)

    def _reset_envs(self, ids: np.ndarray) -> Frame:
        """Put ``ids`` back at the nominal standing state with fresh commands and targets."""
        m = ids.size
        state = np.broadcast_to(self._init_state, (m, self._init_state.size)).copy()
        self.batch.state[ids] = state
        noise_rad = self.task.init_joint_noise
        noise = self._rng_init.uniform(-noise_rad, noise_rad, (m, self.joint_qadr.size))
        qpos = self.b.qpos[ids]
        qpos[:, self.joint_qadr] += noise
        self.b.qpos[ids] = qpos
        self.batch.forward(ids.astype(np.int32), stage=STEP_STAGE)
        self._warnings[ids] = self._warning_counts()[ids]

        level = self.task_level
        r = level.commands
        lo = np.array([r.vx[0], r.vy[0], r.vyaw[0]])
        hi = np.array([r.vx[1], r.vy[1], r.vyaw[1]])
        self.commands[ids] = lo + (hi - lo) * self._rng_command.uniform(size=(m, 3))
        self.gait_phase[ids] = self._rng_command.uniform(size=m)
        self.episode_step[ids] = 0
        for br in BRANCHES:
            self.actions[br][ids] = 0.0
            self.prev_actions[br][ids] = 0.0
            self.prev2_actions[br][ids] = 0.0
        frame = gather(self.sim, self.b, ids, self.free_qadr, self.free_dadr)
        self.feet_prev[ids] = frame.feet_world
        self._spawn_targets(ids, frame.ee)
        return frame

    def _obs_rows(self, ids: np.ndarray, frame: Frame) -> None:
        """Observations of ``ids`` from their (post-reset) ``frame``."""
        dist = norm(frame.ee - self.target_body[ids], axis=1)
        inputs = self._inputs(frame, ids, dist)
        for br in BRANCHES:
            out = np.empty((ids.size, self.obs_dims[br]), np.float32)
            self._observe(inputs, br, out)
            self._obs[br][ids] = out
