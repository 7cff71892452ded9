"""Real runs of foreign trainers for the tests: a small Hydra app, W&B offline runs.

Nothing here is a hand-written dump: every run directory is written by Hydra or W&B
itself, in a subprocess, as a user's script would write it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

# A Hydra app with a tiny real training loop: gradient descent on a noisy quadratic,
# seeded; it logs Train/mean_reward to TensorBoard with the tensorboard package's own
# event writer and writes eval.json at the end.
HYDRA_APP = """
import json
import random
from dataclasses import dataclass, field

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig


@dataclass
class Optim:
    lr: float = 0.1
    momentum: float = 0.0


@dataclass
class Train:
    seed: int | None = 1
    steps: int = 20
    noise: float = 0.3
    optim: Optim = field(default_factory=Optim)
    log_dir: str = "${hydra:runtime.output_dir}"


ConfigStore.instance().store(name="train", node=Train)


@hydra.main(version_base=None, config_name="train")
def main(cfg: Train) -> None:
    from tensorboard.compat.proto import event_pb2, summary_pb2
    from tensorboard.summary.writer.event_file_writer import EventFileWriter

    out = HydraConfig.get().runtime.output_dir
    rng = random.Random(cfg.seed)
    writer = EventFileWriter(out)
    x, velocity, reward = 3.0, 0.0, 0.0
    for step in range(cfg.steps):
        grad = 2 * x + rng.gauss(0.0, cfg.noise)
        velocity = cfg.optim.momentum * velocity - cfg.optim.lr * grad
        x += velocity
        reward = -x * x
        value = summary_pb2.Summary.Value(tag="Train/mean_reward", simple_value=reward)
        writer.add_event(
            event_pb2.Event(wall_time=0.0, step=step, summary=summary_pb2.Summary(value=[value]))
        )
    writer.close()
    with open(f"{out}/eval.json", "w") as f:
        json.dump({"final": {"reward": reward}, "steps": cfg.steps}, f)


if __name__ == "__main__":
    main()
"""

# A script that logs to W&B in offline mode (the run dir is <dir>/wandb/offline-run-*).
WANDB_SCRIPT = """
import json
import sys

import wandb

config = json.loads(sys.argv[2])
run = wandb.init(mode="offline", project="ablate-test", dir=sys.argv[1], config=config)
for step in range(3):
    run.log({"loss": 1.0 / (step + 1)})
run.finish()
"""


def write_hydra_app(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    app = folder / "train_app.py"
    app.write_text(HYDRA_APP)
    return app


def run_hydra(app: Path, out: Path, *overrides: str, multirun: bool = False) -> Path:
    """Run the app (``multirun``: one process, every job of the sweep); returns the run dir
    (``multirun``: the sweep dir, jobs under 0, 1, ...)."""
    where = f"hydra.sweep.dir={out}" if multirun else f"hydra.run.dir={out}"
    cmd = [sys.executable, str(app), *(["-m"] if multirun else []), *overrides, where]
    done = subprocess.run(cmd, cwd=app.parent, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return out


def run_wandb_offline(folder: Path, config_json: str) -> Path:
    """One W&B offline run of ``config_json``; returns its run directory."""
    folder.mkdir(parents=True, exist_ok=True)
    script = folder.parent / "log_wandb.py"
    script.write_text(WANDB_SCRIPT)
    env = {**os.environ, "WANDB_SILENT": "true", "WANDB_MODE": "offline"}
    done = subprocess.run(
        [sys.executable, str(script), str(folder), config_json],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    runs = sorted((folder / "wandb").glob("offline-run-*"))
    assert len(runs) == 1, runs
    return runs[0]
