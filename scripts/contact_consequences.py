"""What each contact model (``robot.contacts``) changes in the task: the measurements behind
docs/task.md's choice of defaults.

    python scripts/contact_consequences.py [--robot humanoid|unitree_g1_23dof] [--mjcf PATH]

Per mode, on the task env (``LocoManipBatchEnv``), seeds fixed:

- unsupported stand: support 0, zero actions, 16 envs, 5 s: falls, and the mean step of the
  first fall;
- random actions: the first level's support, uniform actions in [-1, 1], 16 envs, 400 steps:
  falls, the fraction of env steps with each foot in contact (the task's definition), and
  MuJoCo contacts per env step (all, and those of non-foot robot geoms);
- arm into the torso: support 1, legs at zero, 16 envs each holding a random constant arm
  action in [-6, 6] (joint targets across their whole range) for 100 steps: the deepest
  penetration of the arm's geoms into the torso's, measured with mj_geomDistance on the
  model's collision geometry whatever the mode lets collide, and the fraction of envs
  whose arm goes deeper than 1 cm.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ablate.sim.batch_env import LocoManipBatchEnv  # noqa: E402
from ablate.spec.contacts import CONTACT_MODES  # noqa: E402
from ablate.spec.resolve import resolve  # noqa: E402
from ablate.spec.schema import RunSpec  # noqa: E402

ARM_BODIES = {
    "humanoid": ("right_lower_arm",),
    "unitree_g1_23dof": ("right_elbow_link", "right_wrist_roll_rubber_hand"),
}
TORSO_BODIES = {
    "humanoid": ("torso", "lwaist", "pelvis"),
    "unitree_g1_23dof": ("torso_link", "pelvis"),
}


def _config(robot: str, mode: str, mjcf: str | None, **extra):
    data = {
        "robot": {"name": robot, "mjcf": mjcf, "contacts": mode},
        "seed": 0,
        "budget": {"n_envs": 16},
        "ppo": {"minibatch_size": 64},
        "task": {"stagger_episodes": False},
        **extra,
    }
    return resolve(RunSpec.model_validate(data))


def _level(support: float):
    return {"schedule": "custom", "levels": [{"success_rate": None, "support": support}]}


def unsupported_stand(robot: str, mode: str, mjcf: str | None) -> dict:
    env = LocoManipBatchEnv(
        _config(robot, mode, mjcf, curriculum=_level(0.0)), seed=0, n_envs=16, n_threads=1
    )
    env.reset()
    first = np.full(16, -1)
    for k in range(int(5.0 / env.dt)):
        _, _, done, _ = env.step(np.zeros((16, env.n_actions)))
        first[(first < 0) & done] = k
    return {"falls": env.counters["falls"], "mean_first_fall_step": float(first[first >= 0].mean())}


def random_actions(robot: str, mode: str, mjcf: str | None) -> dict:
    env = LocoManipBatchEnv(_config(robot, mode, mjcf), seed=0, n_envs=16, n_threads=1)
    env.reset()
    rng = np.random.default_rng(0)
    m = env.sim.model
    feet = set(int(f) for f in env.sim.foot_bodies)
    contact_steps, ncon, nonfoot = 0.0, 0, 0
    steps = 400
    for _ in range(steps):
        env.step(rng.uniform(-1.0, 1.0, (16, env.n_actions)))
        z = env.b.xpos[:, env.sim.foot_bodies, 2]
        contact_steps += float((z < env.feet_z0 + env.task.contact_margin).mean())
        for i in range(0, 16, 4):  # a sample of envs: get_data materializes one
            d = env.batch.get_data(i)
            ncon += d.ncon
            for c in d.contact[: d.ncon]:
                bodies = {int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])} - {0}
                if bodies and not bodies & feet:
                    nonfoot += 1
    return {
        "falls": env.counters["falls"],
        "foot_contact_fraction": contact_steps / steps,
        "contacts_per_env_step": ncon / (steps * 4),
        "nonfoot_contacts_per_env_step": nonfoot / (steps * 4),
    }


def _geoms_of(m: mujoco.MjModel, bodies: tuple[str, ...], full: np.ndarray) -> list[int]:
    ids = {m.body(b).id for b in bodies}
    return [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in ids and full[g]]


def arm_into_torso(robot: str, mode: str, mjcf: str | None) -> dict:
    # which geoms collide in full mode: the arm's and torso's collision geometry
    full_model = LocoManipBatchEnv(_config(robot, "full", mjcf), seed=0, n_envs=1).sim.model
    collides = (full_model.geom_contype != 0) | (full_model.geom_conaffinity != 0)
    env = LocoManipBatchEnv(
        _config(robot, mode, mjcf, curriculum=_level(1.0)), seed=0, n_envs=16, n_threads=1
    )
    m = env.sim.model
    arm = _geoms_of(m, ARM_BODIES[robot], collides)
    torso = _geoms_of(m, TORSO_BODIES[robot], collides)
    env.reset()
    rng = np.random.default_rng(1)
    action = np.zeros((16, env.n_actions))
    a0 = env.action_dims["loco"]
    action[:, a0 : a0 + env.applied_dims["arm"]] = rng.uniform(-6, 6, (16, env.applied_dims["arm"]))
    deepest = np.zeros(16)
    fromto = np.zeros(6)
    for _ in range(100):
        env.step(action)
        for i in range(16):
            d = env.batch.get_data(i)
            for a in arm:
                for t in torso:
                    dist = mujoco.mj_geomDistance(m, d, a, t, 0.05, fromto)
                    deepest[i] = min(deepest[i], dist)
    return {
        "deepest_penetration_m": float(-deepest.min()),
        "envs_deeper_than_1cm": float((deepest < -0.01).mean()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="unitree_g1_23dof")
    parser.add_argument("--mjcf", default=None)
    args = parser.parse_args()
    out = {}
    for mode in CONTACT_MODES:
        out[mode] = {
            "unsupported_stand": unsupported_stand(args.robot, mode, args.mjcf),
            "random_actions": random_actions(args.robot, mode, args.mjcf),
            "arm_into_torso": arm_into_torso(args.robot, mode, args.mjcf),
        }
        print(mode, json.dumps(out[mode]), flush=True)


if __name__ == "__main__":
    main()
