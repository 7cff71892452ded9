"""One branch, one critic: the first rollout and update equal stable-baselines3's PPO.

Both start under ablate's seeding rule: SB3 draws its policy's weights from the global
RNG in construction order, ablate draws each module from a stream of the seed and the
module's name (so that a module's start never depends on the others built beside it).
``_seed_peer_by_name`` re-initialises SB3's own modules by that rule (same names, same
gains, same action-sampling stream), so the test compares SB3's rollout and update
arithmetic, bit for bit, from one and the same start.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from ablate.learn.config import LearnerConfig
from ablate.learn.peer import SingleBranchVecEnv
from ablate.learn.runner import Runner
from ablate.learn.seeding import ROLLOUT_STREAM, init_module, module_seed
from ablate.spec import schema
from ablate.spec.structure import INIT_GAINS

N_ENVS, N_STEPS, BATCH, EPOCHS, HIDDEN, SEED = 2, 32, 16, 2, (32, 32), 3


ENVS = {
    "humanoid": lambda: gym.make("Humanoid-v5"),
    # truncated every 7 steps: exercises the timeout bootstrap inside one rollout
    "pendulum_short": lambda: gym.make("Pendulum-v1", max_episode_steps=7),
}


def _vec_env(name: str) -> DummyVecEnv:
    return DummyVecEnv([ENVS[name] for _ in range(N_ENVS)])


def _peer(name: str) -> PPO:
    return PPO(
        "MlpPolicy",
        _vec_env(name),
        learning_rate=3e-4,
        n_steps=N_STEPS,
        batch_size=BATCH,
        n_epochs=EPOCHS,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        clip_range_vf=0.2,
        normalize_advantage=True,
        ent_coef=0.01,
        vf_coef=0.5,
        max_grad_norm=0.5,
        policy_kwargs={"net_arch": {"pi": list(HIDDEN), "vf": list(HIDDEN)}},
        seed=SEED,
        device="cpu",
    )


def _seed_peer_by_name(peer: PPO) -> None:
    p = peer.policy
    gains = INIT_GAINS
    init_module(
        "actor.loco",
        [(p.mlp_extractor.policy_net, gains["trunk"]), (p.action_net, gains["actor_head"])],
        SEED,
    )
    init_module("critic.trunk.loco", [(p.mlp_extractor.value_net, gains["trunk"])], SEED)
    init_module("critic.head.loco", [(p.value_net, gains["value_head"])], SEED)
    th.manual_seed(module_seed(SEED, ROLLOUT_STREAM))


def _ours(name: str, ratio: str, timeouts: str = "bootstrap") -> Runner:
    """Our runner on the same env as one branch, configured by schema sections as SB3's PPO."""
    env = SingleBranchVecEnv(_vec_env(name))
    net = schema.NetworkSpec(hidden=HIDDEN, activation="tanh")
    config = LearnerConfig(
        branches=("loco",),
        obs_dims={"loco": env.observation_space["loco"].shape[0]},
        action_dims={"loco": env.action_space.shape[0]},
        actor=schema.ActorSpec(network=net, std=schema.LogStdSpec(mode="learned", init=1.0)),
        critic=schema.CriticSpec(topology="per_branch", network=net),
        optimizer=schema.OptimizerSpec(
            name="adam",
            split="shared",
            learning_rate=3e-4,
            weight_decay=0.0,
            schedule="constant",
            eps=1e-5,
        ),
        ppo=schema.PPOSpec.model_validate(
            {
                "value_clip": 0.2,
                "max_grad_norm": 0.5,
                "epochs": EPOCHS,
                "minibatch_size": BATCH,
                "ratio": ratio,
                "advantage_normalization": "per_minibatch",
                "timeouts": timeouts,
            }
        ),
        rollout_steps=N_STEPS,
        iterations=1,
    )
    runner = Runner(env, config, seed=SEED)
    runner.reset()
    return runner


@pytest.mark.parametrize(
    ("env_name", "ratio"),
    [("humanoid", "per_branch"), ("humanoid", "joint"), ("pendulum_short", "per_branch")],
)
def test_first_rollout_and_update_match_sb3(env_name: str, ratio: str) -> None:
    th.set_num_threads(1)
    peer = _peer(env_name)
    _seed_peer_by_name(peer)
    peer_init = [p.detach().clone() for p in peer.policy.parameters()]
    peer.learn(total_timesteps=N_STEPS * N_ENVS)

    ours = _ours(env_name, ratio)
    policy = ours.algorithm.policy
    ours_init = [p.detach().clone() for p in policy.parameters()]
    result = ours.iteration(0)
    assert result.update.finite

    assert [p.shape for p in ours_init] == [p.shape for p in peer_init]
    for a, b in zip(ours_init, peer_init, strict=True):
        assert th.equal(a, b)
    # the update cleared the buffer for the next rollout; its arrays still hold this one
    returns = ours.algorithm.buffer.returns[..., 0].swapaxes(0, 1).reshape(-1)  # env-major
    np.testing.assert_array_equal(returns, peer.rollout_buffer.returns.reshape(-1))
    moved = 0
    for a, b, a0 in zip(policy.parameters(), peer.policy.parameters(), ours_init, strict=True):
        assert th.equal(a, b)  # bit-identical, not merely close
        moved += int(not th.equal(a, a0))
    assert moved == len(ours_init)  # the update changed every tensor, so equality is not vacuous


def test_terminal_timeouts_differ_from_bootstrap_exactly_at_truncations() -> None:
    th.set_num_threads(1)
    returns, rewards = {}, {}
    for mode in ("bootstrap", "terminal"):
        runner = _ours("pendulum_short", "per_branch", timeouts=mode)
        runner.collect_rollout()
        rewards[mode] = runner.algorithm.buffer.rewards[..., 0].copy()
        returns[mode] = runner.algorithm.buffer.returns[..., 0].copy()
    truncated = np.zeros((N_STEPS, N_ENVS), dtype=bool)
    truncated[6::7] = True  # steps 7, 14, ... end an episode by the time limit
    assert (rewards["bootstrap"][truncated] != rewards["terminal"][truncated]).all()
    assert (rewards["bootstrap"][~truncated] == rewards["terminal"][~truncated]).all()
    assert not np.array_equal(returns["bootstrap"], returns["terminal"])
