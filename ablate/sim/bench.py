"""``ablate bench env``: the task env against its physics limit and a gymnasium peer.

All three are measured in one process, interleaved in short rounds, so that their
ratios hold on a loaded machine even where the absolute numbers do not.

- env: ``LocoManipBatchEnv.step`` with uniform random actions (physics, support,
  observations, rewards, resets);
- physics only: the env's recorded controls, support wrenches and initial states
  replayed through the same ``mujoco.batch.Batch`` with the env's own call, one
  ``step(nstep=decimation, stage=STEP_STAGE)`` per control step (the same bound fields
  copied out, the same stages at the new state, continued from in a persistent batch) and
  nothing else;
- peer: gymnasium's ``Humanoid-v5`` under stable-baselines3's ``DummyVecEnv``, the
  same number of envs, random actions;
- baseline (``baseline=``, optional): the env of another record, timed like the env, so
  that a before/after ratio is measured in the same run (``mjcf_physics``: the same robot
  under its MJCF's own physics, what the robot preset's physics fields replace).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ablate.spec.schema import RunConfig, RunSpec


def compiled_signatures() -> int:
    """How many type signatures the step's compiled functions hold in this process.

    A pass compiles (or loads from numba's on-disk cache) once per new combination of its
    arguments' types and layouts, e.g. the first reset of a single env; a benchmark round
    that saw this number grow timed a compilation, not the step. It lives here, with its
    one user, so that the compiled modules never import back the module they import.
    """
    import numba.core.registry

    from ablate.sim import (
        compiled_controls,
        compiled_inputs,
        compiled_observations,
        compiled_reaching,
        compiled_rewards,
        compiled_sums,
    )

    modules = (
        compiled_controls,
        compiled_inputs,
        compiled_observations,
        compiled_reaching,
        compiled_rewards,
        compiled_sums,
    )
    return sum(
        len(f.signatures)
        for module in modules
        for f in vars(module).values()
        if isinstance(f, numba.core.registry.CPUDispatcher)
    )


@dataclass(frozen=True)
class EnvBench:
    robot: str
    contacts: str  # robot.contacts of the benchmarked record
    contact_geoms: int  # derived.contacts.contact_geoms: robot geoms that can collide
    mjcf_sha256: str  # which model: the bundled mesh-free G1 or a given MJCF
    physics: str  # control.timestep x decimation, solver iterations / ls_iterations, cone
    n_envs: int
    n_threads: int
    steps: int
    rounds: int
    env_steps_per_s: float
    physics_only_steps_per_s: float
    peer_steps_per_s: float
    # the baseline record's env, timed in the same rounds; None without a baseline
    baseline_physics: str | None = None
    baseline_env_steps_per_s: float | None = None
    baseline_physics_only_steps_per_s: float | None = None

    @property
    def env_over_physics(self) -> float:
        return self.env_steps_per_s / self.physics_only_steps_per_s

    @property
    def env_over_peer(self) -> float:
        return self.env_steps_per_s / self.peer_steps_per_s

    @property
    def env_over_baseline(self) -> float | None:
        if self.baseline_env_steps_per_s is None:
            return None
        return self.env_steps_per_s / self.baseline_env_steps_per_s

    def as_dict(self) -> dict[str, float | int | str | None]:
        out: dict[str, float | int | str | None] = asdict(self)
        out["env_over_physics"] = self.env_over_physics
        out["env_over_peer"] = self.env_over_peer
        if self.baseline_env_steps_per_s is None:
            for key in (
                "baseline_physics",
                "baseline_env_steps_per_s",
                "baseline_physics_only_steps_per_s",
            ):
                del out[key]
        else:
            out["env_over_baseline"] = self.env_over_baseline
        return out


def physics_of(config: RunConfig) -> str:
    """``"5ms x4, newton 10/20, pyramidal"``: the record's physics fields in one line."""
    c = config.control
    assert c.timestep is not None
    return (
        f"{c.timestep * 1000:g}ms x{c.decimation}, {c.solver} {c.iterations}/{c.ls_iterations}, "
        f"{c.cone}"
    )


def mjcf_physics(spec: RunSpec) -> RunSpec:
    """``spec`` under its MJCF's own physics: the MJCF's ``<option>`` (timestep, solver,
    iterations, ls_iterations, cone) and joint armature, at the decimation that keeps the
    policy dt, i.e. what the robot preset's physics fields replace (for the G1: 2 ms x 10,
    Newton 100 / 50, no armature)."""
    from ablate.spec.resolve import read_mjcf, resolve

    config = resolve(spec)
    assert config.robot.mjcf is not None
    mjcf = read_mjcf(Path(config.robot.mjcf))
    joints = tuple(config.robot.armature or {})
    data = spec.model_dump()
    data["control"].update(
        timestep=mjcf.timestep,
        decimation=max(1, round(config.derived.policy_dt / mjcf.timestep)),
        solver=mjcf.solver,
        iterations=mjcf.iterations,
        ls_iterations=mjcf.ls_iterations,
        cone=mjcf.cone,
    )
    data["robot"]["armature"] = {j: mjcf.armature[j] for j in joints}
    return RunSpec.model_validate(data)


def _time_env(env, actions: np.ndarray) -> float:
    """Seconds for ``env.step`` over ``actions`` (steps, n, a), logging each physics call's start state."""
    env.physics_log = []
    start = time.perf_counter()
    for k in range(actions.shape[0]):
        env.step(actions[k])
    return time.perf_counter() - start


def _time_physics(env, states: list[np.ndarray]) -> float:
    """Seconds to replay the logged states through the env's batch: physics and nothing else.

    Each logged state holds that step's controls and support wrench; each call is the env's
    (``ablate.sim.step.physics.advance``). Rows that a step left unchanged but for those inputs
    continue from the stages of the last call, as in the env; a row the env reset in between
    does not (in the env its reset paid that pass). The env's own state is restored
    afterwards so that it continues where it was.
    """
    from ablate.sim.step.physics import STEP_STAGE

    batch, decimation, state = env.batch, env.decimation, env.batch.state
    saved = state.copy()
    start = time.perf_counter()
    for row in states:
        state[:] = row
        batch.step(nstep=decimation, stage=STEP_STAGE)
    elapsed = time.perf_counter() - start
    state[:] = saved
    batch.forward(stage=STEP_STAGE)
    return elapsed


def time_env_and_physics(env, actions: np.ndarray) -> tuple[float, float]:
    """(env seconds, physics-only seconds) of one round: ``env.step`` over ``actions``
    (steps, n, a), then the replay of exactly those steps' physics (``_time_physics``)."""
    t_env = _time_env(env, actions)
    assert env.physics_log is not None
    t_physics = _time_physics(env, env.physics_log)
    env.physics_log = None
    return t_env, t_physics


def _make_peer(n_envs: int, seed: int):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: gym.make("Humanoid-v5") for _ in range(n_envs)])
    venv.seed(seed)
    venv.reset()
    return venv


def _time_peer(venv, actions: np.ndarray) -> float:
    start = time.perf_counter()
    for k in range(actions.shape[0]):
        venv.step(actions[k])
    return time.perf_counter() - start


def preset_spec(
    robot: str, *, n_envs: int, mjcf: str | None = None, contacts: str | None = None
) -> RunSpec:
    """The run spec ``ablate bench env`` times: the robot preset at seed 0 with ``n_envs``
    envs (``mjcf``, ``contacts``: None for the robot's own)."""
    return RunSpec.model_validate(
        {
            "robot": {"name": robot, "mjcf": mjcf, "contacts": contacts},
            "seed": 0,
            "budget": {"n_envs": n_envs},
            "ppo": {"minibatch_size": min(4096, n_envs * 24)},
        }
    )


def bench_env(
    config: RunConfig,
    *,
    n_envs: int = 64,
    steps: int = 20,
    rounds: int = 25,
    n_threads: int | None = None,
    seed: int = 0,
    baseline: RunConfig | None = None,
) -> EnvBench:
    """Env, physics-only and peer throughput in env steps/s, finely interleaved.

    Each of ``rounds`` rounds times ``steps`` control steps of the env, ``steps`` steps of
    the peer, the replay of exactly the env's steps' physics and ``steps`` more of the peer,
    then (with a ``baseline`` record) the same for the baseline's env and its physics; each
    rate is its total steps over its total time. The env and the replay each follow the
    peer, so that both meet the caches alike. Rounds of a fraction of a second spread a loaded
    machine's bursts over all of them alike, so the ratios hold where the absolute numbers
    do not.
    """
    from ablate.sim.batch_env import LocoManipBatchEnv

    env = LocoManipBatchEnv(config, seed=seed, n_envs=n_envs, n_threads=n_threads)
    env.reset()
    base = None
    if baseline is not None:
        base = LocoManipBatchEnv(baseline, seed=seed, n_envs=n_envs, n_threads=n_threads)
        base.reset()
    peer = _make_peer(n_envs, seed)
    rng = np.random.default_rng(seed)
    peer_low, peer_high = peer.action_space.low, peer.action_space.high

    def env_actions() -> np.ndarray:
        return rng.uniform(-1.0, 1.0, (steps, n_envs, env.n_actions))

    def peer_actions() -> np.ndarray:
        return rng.uniform(peer_low, peer_high, (steps, n_envs, peer_low.size)).astype(np.float32)

    envs = {"": env} if base is None else {"": env, "baseline_": base}
    total = {"peer": 0.0}
    # Each env and each physics replay is timed right after a round of the peer, never right
    # after the other: in the order env, replay, peer the replay always met the caches warm
    # from the env's own steps of the same data while the env always met them as the peer
    # left them (the peer runs 64 MuJoCo humanoids under Python), which read as 0.82 for a
    # G1 env whose physics is 0.85 of its step when nothing else runs between (docs/task.md).
    # The first round warms up caches and lazily bound fields; a round in which a compiled
    # pass compiled (or loaded its machine code from numba's cache: a type combination first
    # met, such as the first reset of a single env) is warm-up too, and another is timed in
    # its place (at most 20 such rounds).
    timed, attempts = 0, 0
    while timed < rounds and attempts < rounds + 21:
        attempts += 1
        signatures = compiled_signatures()
        parts: dict[str, float] = {}
        for prefix, e in envs.items():
            parts[f"{prefix}env"] = _time_env(e, env_actions())
            parts["peer"] = parts.get("peer", 0.0) + _time_peer(peer, peer_actions())
            assert e.physics_log is not None
            parts[f"{prefix}physics"] = _time_physics(e, e.physics_log)
            e.physics_log = None
            parts["peer"] += _time_peer(peer, peer_actions())
        if attempts == 1 or compiled_signatures() != signatures:
            continue
        for key, seconds in parts.items():
            total[key] = total.get(key, 0.0) + seconds
        timed += 1
    if timed < rounds:
        raise RuntimeError(f"the compiled passes kept compiling: {timed} of {rounds} rounds timed")
    peer.close()
    per_s = {k: n_envs * steps * timed / v for k, v in total.items() if k != "peer"}
    # the peer ran twice per env in each timed round
    per_s["peer"] = n_envs * steps * 2 * len(envs) * timed / total["peer"]
    return EnvBench(
        robot=config.robot.name,
        contacts=str(config.robot.contacts),
        contact_geoms=config.derived.contacts.contact_geoms,
        mjcf_sha256=str(config.robot.mjcf_sha256),
        physics=physics_of(config),
        n_envs=n_envs,
        n_threads=env.batch.nthread,
        steps=steps,
        rounds=rounds,
        env_steps_per_s=per_s["env"],
        physics_only_steps_per_s=per_s["physics"],
        peer_steps_per_s=per_s["peer"],
        baseline_physics=None if baseline is None else physics_of(baseline),
        baseline_env_steps_per_s=per_s.get("baseline_env"),
        baseline_physics_only_steps_per_s=per_s.get("baseline_physics"),
    )
