"""What the G1's physics fields (``control.timestep``, ``decimation``, ``solver``,
``iterations``, ``ls_iterations``, ``cone``) change: the measurements behind docs/task.md's
choice of the G1's defaults ("Physics").

    python scripts/physics_consequences.py [--mjcf PATH] [--rounds K] [--n-threads T]

Per candidate (each keeps the 50 Hz control: timestep x decimation = 0.02 s), on the task
env (``LocoManipBatchEnv``), the G1 on the bundled model, ``feet_only``, seeds fixed:

- speed: env and physics-only env steps/s, 64 envs, all candidates interleaved in rounds
  of 20 control steps (as ``ablate bench env`` times one);
- unsupported stand at the locomotion parent's gains (sweeps/parents/loco_g1.yaml:
  control.kp.loco 300): the protocol's standing mode (support 0, seed 42, 1 env,
  3,000 steps) with zero actions, falls; and the same with 16 envs;
- supported stand: support 1, zero actions, 16 envs, 5 s, in every contact mode: falls;
- random actions: the first level of the default curriculum, uniform actions in [-1, 1],
  16 envs, 500 steps: falls, divergences, non-finite states, and the mean base height;
- drift: base height after 5 s of the supported stand, and the largest joint-angle gap to
  the reference (today's physics) over it, so "what it changes" has a number.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ablate.sim.batch_env import LocoManipBatchEnv  # noqa: E402
from ablate.sim.bench import time_env_and_physics  # noqa: E402
from ablate.spec.contacts import CONTACT_MODES  # noqa: E402
from ablate.spec.resolve import resolve  # noqa: E402
from ablate.spec.schema import RunSpec  # noqa: E402

BUNDLED = str(
    Path(__file__).resolve().parents[1] / "ablate/robots/unitree_g1_23dof/g1_23dof_nomesh.xml"
)
PARENT_KP = {"loco": 300.0, "arm": 40.0, "held": 40.0}
# Unitree's motors' reflected rotor inertia, kg m^2 (rotor inertias and gear stages from
# Unitree, as mjlab's G1 model lists them): 5020 arms/wrist, 7520-14 hip pitch/yaw and waist,
# 7520-22 hip roll and knee, two 5020 in parallel for each ankle joint
A5020, A7520_14, A7520_22 = 0.003609725, 0.01017752, 0.025101925
ROTOR_ARMATURE = {
    **{
        f"{s}_{j}_joint": A5020
        for s in ("left", "right")
        for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_roll")
    },
    **{f"{s}_{j}_joint": A7520_14 for s in ("left", "right") for j in ("hip_pitch", "hip_yaw")},
    "waist_yaw_joint": A7520_14,
    **{f"{s}_{j}_joint": A7520_22 for s in ("left", "right") for j in ("hip_roll", "knee")},
    **{
        f"{s}_{j}_joint": 2 * A5020
        for s in ("left", "right")
        for j in ("ankle_pitch", "ankle_roll")
    },
}
NO_ARMATURE = dict.fromkeys(ROTOR_ARMATURE, 0.0)


def _c(dt: float, dec: int, it: int, ls: int, armature: bool, cone: str = "pyramidal") -> dict:
    return {
        "control": {
            "timestep": dt,
            "decimation": dec,
            "iterations": it,
            "ls_iterations": ls,
            "solver": "newton",
            "cone": cone,
        },
        "armature": ROTOR_ARMATURE if armature else NO_ARMATURE,
    }


# name -> physics; the first is the reference (today: the MJCF's own options at 2 ms)
CANDIDATES: dict[str, dict] = {
    "2ms x10, newton 100/50, no armature": _c(0.002, 10, 100, 50, False),
    "2ms x10, newton 100/50, rotor armature": _c(0.002, 10, 100, 50, True),
    "5ms x4, newton 10/20, no armature": _c(0.005, 4, 10, 20, False),
    "5ms x4, newton 100/50, rotor armature": _c(0.005, 4, 100, 50, True),
    "5ms x4, newton 10/20, rotor armature": _c(0.005, 4, 10, 20, True),
    "5ms x4, newton 4/8, rotor armature": _c(0.005, 4, 4, 8, True),
    "5ms x4, newton 10/20 elliptic, rotor armature": _c(0.005, 4, 10, 20, True, "elliptic"),
    "4ms x5, newton 10/20, rotor armature": _c(0.004, 5, 10, 20, True),
    "10ms x2, newton 10/20, rotor armature": _c(0.01, 2, 10, 20, True),
}


def _config(physics: dict, mjcf: str, mode: str = "feet_only", **extra):
    data = {
        "robot": {
            "name": "unitree_g1_23dof",
            "mjcf": mjcf,
            "contacts": mode,
            "armature": physics["armature"],
        },
        "control": {**physics["control"], **extra.pop("control", {})},
        "seed": 0,
        "budget": {"n_envs": 16},
        "ppo": {"minibatch_size": 64},
        "task": {"stagger_episodes": False},
        **extra,
    }
    return resolve(RunSpec.model_validate(data))


def _level(support: float):
    return {"schedule": "custom", "levels": [{"success_rate": None, "support": support}]}


def speed(mjcf: str, rounds: int, n_threads: int) -> dict[str, dict]:
    envs = {}
    for name, control in CANDIDATES.items():
        env = LocoManipBatchEnv(_config(control, mjcf), seed=0, n_envs=64, n_threads=n_threads)
        env.reset()
        envs[name] = env
    rng = np.random.default_rng(0)
    total = {name: [0.0, 0.0] for name in envs}
    for r in range(rounds + 1):
        for name, env in envs.items():
            t_env, t_phys = time_env_and_physics(env, rng.uniform(-1, 1, (20, 64, env.n_actions)))
            if r:  # the first round warms up
                total[name][0] += t_env
                total[name][1] += t_phys
    n = 64 * 20 * rounds
    return {k: {"env": n / v[0], "physics": n / v[1]} for k, v in total.items()}


def protocol_stand(control: dict, mjcf: str, n_envs: int) -> int:
    config = _config(control, mjcf, control={"kp": PARENT_KP}, actions={"arm": {"zeroed": True}})
    env = LocoManipBatchEnv(
        config, seed=config.evaluation.seed, protocol_mode="standing", n_envs=n_envs
    )
    env.reset()
    env.reset_counters()
    zeros = np.zeros((n_envs, env.n_actions))
    for _ in range(config.evaluation.steps_per_mode):
        env.step(zeros)
    return int(env.counters["falls"])


def supported_stand(control: dict, mjcf: str, mode: str) -> dict:
    env = LocoManipBatchEnv(
        _config(control, mjcf, mode, curriculum=_level(1.0)), seed=0, n_envs=16, n_threads=1
    )
    env.reset()
    heights, joints = [], []
    for _ in range(int(round(5.0 / env.dt))):
        env.step(np.zeros((16, env.n_actions)))
        heights.append(env.b.xpos[:, env.sim.base_body, 2].copy())
        joints.append(env.b.qpos[:, env.joint_qadr].copy())
    return {
        "falls": int(env.counters["falls"]),
        "diverged": int(env.counters["diverged"]),
        "heights": np.array(heights),
        "joints": np.array(joints),
    }


def random_actions(control: dict, mjcf: str) -> dict:
    env = LocoManipBatchEnv(_config(control, mjcf), seed=0, n_envs=16, n_threads=1)
    env.reset()
    rng = np.random.default_rng(0)
    finite, h = True, 0.0
    for _ in range(500):
        env.step(rng.uniform(-1.0, 1.0, (16, env.n_actions)))
        finite &= bool(np.isfinite(env.batch.state).all())
        h += float(env.b.xpos[:, env.sim.base_body, 2].mean())
    return {
        "falls": int(env.counters["falls"]),
        "diverged": int(env.counters["diverged"]),
        "finite": finite,
        "mean_base_height": h / 500,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mjcf", default=BUNDLED)
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--n-threads", type=int, default=2)
    parser.add_argument("--skip-speed", action="store_true")
    args = parser.parse_args()
    if not args.skip_speed:
        t0 = time.time()
        for name, v in speed(args.mjcf, args.rounds, args.n_threads).items():
            print("speed", json.dumps({"candidate": name, **v}), flush=True)
        print(f"# speed took {time.time() - t0:.0f} s", flush=True)
    ref = None
    for name, control in CANDIDATES.items():
        out: dict = {"candidate": name}
        out["protocol_stand_falls_1env"] = protocol_stand(control, args.mjcf, 1)
        out["protocol_stand_falls_16env"] = protocol_stand(control, args.mjcf, 16)
        for mode in CONTACT_MODES:
            s = supported_stand(control, args.mjcf, mode)
            out[f"supported_{mode}"] = {"falls": s["falls"], "diverged": s["diverged"]}
            if mode == "feet_only":
                if ref is None:
                    ref = s
                out["supported_final_height"] = float(s["heights"][-1].mean())
                out["supported_height_gap_to_ref_max"] = float(
                    np.abs(s["heights"] - ref["heights"]).max()
                )
                out["supported_joint_gap_to_ref_max_rad"] = float(
                    np.abs(s["joints"] - ref["joints"]).max()
                )
        out["random"] = random_actions(control, args.mjcf)
        print("effects", json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
