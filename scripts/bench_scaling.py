"""Env steps/s of the task at several batch sizes and thread counts, interleaved.

    python scripts/bench_scaling.py [--robot unitree_g1_23dof] [--n-envs 16 64 256 1024]
        [--threads 1 2] [--steps 10] [--rounds 6]

Every (n_envs, threads) env is built first; each round then steps each of them ``steps``
control steps with uniform random actions in turn, so that a loaded machine's bursts fall
on all of them alike. Rates are env steps over total time, first round (warm-up) excluded.
The docs/task.md scaling table is this script's output.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ablate.sim.batch_env import LocoManipBatchEnv  # noqa: E402
from ablate.spec.resolve import resolve  # noqa: E402
from ablate.spec.schema import RunSpec  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="unitree_g1_23dof")
    parser.add_argument("--mjcf", default=None)
    parser.add_argument("--contacts", default=None)
    parser.add_argument("--n-envs", type=int, nargs="+", default=[16, 64, 256, 1024])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args()
    envs = {}
    for n in args.n_envs:
        spec = RunSpec.model_validate(
            {
                "robot": {"name": args.robot, "mjcf": args.mjcf, "contacts": args.contacts},
                "seed": 0,
                "budget": {"n_envs": n},
                "ppo": {"minibatch_size": min(4096, n * 24)},
            }
        )
        config = resolve(spec)
        for t in args.threads:
            env = LocoManipBatchEnv(config, seed=0, n_envs=n, n_threads=t)
            env.reset()
            envs[(n, t)] = env
    rng = np.random.default_rng(0)
    total = dict.fromkeys(envs, 0.0)
    for r in range(args.rounds + 1):
        for key, env in envs.items():
            actions = rng.uniform(-1.0, 1.0, (args.steps, key[0], env.n_actions))
            start = time.perf_counter()
            for k in range(args.steps):
                env.step(actions[k])
            if r:
                total[key] += time.perf_counter() - start
    print(f"robot {args.robot}, contacts {config.robot.contacts}, mjcf {config.robot.mjcf}")
    print("| n_envs | " + " | ".join(f"{t} thread{'s' * (t > 1)}" for t in args.threads) + " |")
    print("|---|" + "---|" * len(args.threads))
    for n in args.n_envs:
        rates = [n * args.steps * args.rounds / total[(n, t)] for t in args.threads]
        print(f"| {n} | " + " | ".join(f"{x:,.0f}" for x in rates) + " |")


if __name__ == "__main__":
    main()
