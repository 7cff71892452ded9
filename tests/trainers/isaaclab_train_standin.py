"""A stand-in for Isaac Lab's rsl_rl train script (run in mjlab's venv): its command line,
its log directory, its dump; no training.

It parses the arguments as scripts/reinforcement_learning/rsl_rl/train.py and cli_args.py
do (argparse ``parse_known_args``; what is left goes to Hydra as ``key=value``), places the
run where that script does (``abspath(join("logs", "rsl_rl", experiment_name))`` of the
working directory, then ``<timestamp>[_run_name]``), writes params/ with
``write_isaaclab_layout.write_run`` (mjlab's real config of the task, dumped as Isaac Lab
dumps), and logs ``Train/mean_reward`` as a TensorBoard scalar. It applies reward weights
(``env.rewards.R.weight=W``) and ``agent.PATH=V`` as Isaac Lab 3.x does (a field that does
not exist is added, with its warning) and exits 2 on any other override, so that none is
silently dropped.

    python isaaclab_train_standin.py --task T --seed S --headless [env.rewards.R.weight=W ...]
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import sys
from datetime import datetime
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from write_isaaclab_layout import write_run  # noqa: E402

WEIGHT = re.compile(r"^env\.rewards\.([A-Za-z0-9_]+)\.weight=(.+)$")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--task", type=str, default=None)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--num_envs", type=int, default=None)
    parser.add_argument("--max_iterations", type=int, default=None)
    parser.add_argument("--experiment_name", type=str, default="cartpole")
    parser.add_argument("--run_name", type=str, default=None)
    parser.add_argument("--logger", type=str, default=None)
    parser.add_argument("--headless", action="store_true", default=False)
    args, hydra_args = parser.parse_known_args()
    weights, agent = [], {}
    for arg in hydra_args:
        match = WEIGHT.match(arg)
        if arg.startswith("agent.") and "=" in arg:
            path, value = arg[len("agent.") :].split("=", 1)
            agent[path] = ast.literal_eval(value)  # Isaac Lab's _parse_val for numbers
            continue
        if match is None:
            print(f"stand-in: cannot apply {arg!r}", file=sys.stderr)
            sys.exit(2)
        weights.append(f"{match.group(1)}={float(match.group(2))}")
    import mjlab.tasks  # noqa: F401  (registers the tasks)

    log_root = os.path.abspath(os.path.join("logs", "rsl_rl", args.experiment_name))
    log_dir = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    if args.run_name:
        log_dir += f"_{args.run_name}"
    run = Path(log_root) / log_dir
    write_run(args.task, run, args.seed, weights, agent)

    from tensorboard.compat.proto import event_pb2, summary_pb2
    from tensorboard.summary.writer.event_file_writer import EventFileWriter

    reward = sum(float(w.split("=")[1]) for w in weights) + args.seed / 100
    writer = EventFileWriter(str(run))
    value = summary_pb2.Summary.Value(tag="Train/mean_reward", simple_value=reward)
    writer.add_event(event_pb2.Event(step=0, summary=summary_pb2.Summary(value=[value])))
    writer.close()


if __name__ == "__main__":
    main()
