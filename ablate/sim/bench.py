"""``ablate bench env``: the task env against its physics limit and a gymnasium peer.

All three are measured in one process, interleaved in short rounds, so that their
ratios hold on a loaded machine even where the absolute numbers do not.

- env: ``LocoManipBatchEnv.step`` with uniform random actions (physics, support,
  observations, rewards, resets);
- physics only: the env's recorded controls, support wrenches and initial states
  replayed through the same ``mujoco.batch.Batch``, one ``step(nstep=decimation)``
  per control step and nothing else;
- peer: gymnasium's ``Humanoid-v5`` under stable-baselines3's ``DummyVecEnv``, the
  same number of envs, random actions.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ablate.spec.schema import RunConfig


@dataclass(frozen=True)
class EnvBench:
    robot: str
    contacts: str  # robot.contacts of the benchmarked record
    contact_geoms: int  # derived.contacts.contact_geoms: robot geoms that can collide
    mjcf_sha256: str  # which model: the bundled mesh-free G1 or a given MJCF
    n_envs: int
    n_threads: int
    steps: int
    rounds: int
    env_steps_per_s: float
    physics_only_steps_per_s: float
    peer_steps_per_s: float

    @property
    def env_over_physics(self) -> float:
        return self.env_steps_per_s / self.physics_only_steps_per_s

    @property
    def env_over_peer(self) -> float:
        return self.env_steps_per_s / self.peer_steps_per_s

    def as_dict(self) -> dict[str, float | int | str]:
        out: dict[str, float | int | str] = asdict(self)
        out["env_over_physics"] = self.env_over_physics
        out["env_over_peer"] = self.env_over_peer
        return out


def _time_env(env, actions: np.ndarray) -> float:
    """Seconds for ``env.step`` over ``actions`` (steps, n, a), logging each physics call's start state."""
    env.physics_log = []
    start = time.perf_counter()
    for k in range(actions.shape[0]):
        env.step(actions[k])
    return time.perf_counter() - start


def _time_physics(env, states: list[np.ndarray]) -> float:
    """Seconds to replay the logged states through the env's batch: physics and nothing else.

    Each logged state holds that step's controls and support wrench; the env's own state
    is restored afterwards so that it continues where it was.
    """
    batch, decimation, state = env.batch, env.decimation, env.batch.state
    saved = state.copy()
    start = time.perf_counter()
    for row in states:
        state[:] = row
        batch.step(nstep=decimation)
    elapsed = time.perf_counter() - start
    state[:] = saved
    batch.forward(stage=int(mujoco_stage_vel()))
    return elapsed


def mujoco_stage_vel() -> int:
    import mujoco

    return int(mujoco.mjtStage.mjSTAGE_VEL)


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


def bench_env(
    config: RunConfig,
    *,
    n_envs: int = 64,
    steps: int = 20,
    rounds: int = 25,
    n_threads: int | None = None,
    seed: int = 0,
) -> EnvBench:
    """Env, physics-only and peer throughput in env steps/s, finely interleaved.

    Each of ``rounds`` rounds times ``steps`` control steps of the env, then the replay of
    exactly those steps' physics, then ``steps`` steps of the peer; each rate is its total
    steps over its total time. Rounds of a fraction of a second spread a loaded machine's
    bursts over all three alike, so the ratios hold where the absolute numbers do not.
    """
    from ablate.sim.batch_env import LocoManipBatchEnv

    env = LocoManipBatchEnv(config, seed=seed, n_envs=n_envs, n_threads=n_threads)
    env.reset()
    peer = _make_peer(n_envs, seed)
    rng = np.random.default_rng(seed)
    peer_low, peer_high = peer.action_space.low, peer.action_space.high

    def env_actions() -> np.ndarray:
        return rng.uniform(-1.0, 1.0, (steps, n_envs, env.n_actions))

    def peer_actions() -> np.ndarray:
        return rng.uniform(peer_low, peer_high, (steps, n_envs, peer_low.size)).astype(np.float32)

    # warm up caches and lazily bound fields
    _time_env(env, env_actions())
    _time_physics(env, env.physics_log or [])
    _time_peer(peer, peer_actions())
    total = {"env": 0.0, "physics": 0.0, "peer": 0.0}
    for _ in range(rounds):
        total["env"] += _time_env(env, env_actions())
        assert env.physics_log is not None
        total["physics"] += _time_physics(env, env.physics_log)
        env.physics_log = None
        total["peer"] += _time_peer(peer, peer_actions())
    peer.close()
    per_s = {k: n_envs * steps * rounds / v for k, v in total.items()}
    return EnvBench(
        robot=config.robot.name,
        contacts=str(config.robot.contacts),
        contact_geoms=config.derived.contacts.contact_geoms,
        mjcf_sha256=str(config.robot.mjcf_sha256),
        n_envs=n_envs,
        n_threads=env.batch.nthread,
        steps=steps,
        rounds=rounds,
        env_steps_per_s=per_s["env"],
        physics_only_steps_per_s=per_s["physics"],
        peer_steps_per_s=per_s["peer"],
    )
