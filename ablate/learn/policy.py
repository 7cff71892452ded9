"""Loading a trained policy for evaluation: deterministic ``obs dict -> actions``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch as th

from ablate.io import RunDir
from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.checkpoint import load_checkpoint
from ablate.learn.config import learner_config_from_run
from ablate.spec.record import read_record


class Policy:
    """Each actor's mean action. ``policy(obs)``: obs {"loco": (n, d_loco), "arm": (n, d_arm)}
    -> actions (n, a_loco + a_arm) float32, loco first, unapplied extras included."""

    def __init__(self, module: MultiBranchActorCritic) -> None:
        self.module = module.eval()
        self.branches = module.branches
        self.action_dim = sum(module.config.action_dims.values())

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        with th.no_grad():
            tensors = {b: th.as_tensor(np.asarray(obs[b], dtype=np.float32)) for b in self.branches}
            return self.module.act(tensors).numpy()


def load_policy(run_dir: Path, checkpoint: str = "final.safetensors") -> Policy:
    """The policy of a trained run (its ``checkpoints/<checkpoint>``), built from its record."""
    run = RunDir(Path(run_dir))
    record = read_record(run.record)
    # the seed only draws weights that the checkpoint then replaces
    module = MultiBranchActorCritic(learner_config_from_run(record.config), seed=0)
    module.load_state_dict(load_checkpoint(run.checkpoints / checkpoint))
    return Policy(module)
