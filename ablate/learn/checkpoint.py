"""Checkpoints: the policy's state dict as safetensors, with no timestamps inside.

Metadata holds only what training determines (iteration, env steps, config hash),
so equal training gives equal bytes.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch as th
from safetensors.torch import load_file, save

from ablate.io import atomic_write_bytes, sha256_file

__all__ = ["save_checkpoint", "load_checkpoint", "sha256_file", "branch_keys"]


def save_checkpoint(
    path: Path, state: dict[str, th.Tensor], *, iteration: int, env_steps: int, config_hash: str
) -> None:
    tensors = {k: v.detach().cpu().contiguous() for k, v in state.items()}
    info = {"iteration": iteration, "env_steps": env_steps, "config_hash": config_hash}
    # one metadata key: safetensors does not keep the order of several, so bytes would vary
    meta = {"ablate": json.dumps(info, sort_keys=True)}
    atomic_write_bytes(Path(path), save(tensors, metadata=meta))


def load_checkpoint(path: Path) -> dict[str, th.Tensor]:
    return load_file(str(path))


def branch_keys(state: dict[str, th.Tensor], branch: str) -> dict[str, th.Tensor]:
    """The actor of ``branch`` in a policy state dict: trunk, head and log-std."""
    prefixes = (f"actor_trunks.{branch}.", f"actor_heads.{branch}.")
    return {k: v for k, v in state.items() if k.startswith(prefixes) or k == f"log_std_{branch}"}
