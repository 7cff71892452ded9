"""Initial weights by name: each module from its own generator, seeded by the run seed and its name.

Construction order then no longer decides a module's start: two learners that share a
module (the actors of a critic ablation) build it byte-identical at the same seed,
whatever else they build. The action-sampling stream is seeded the same way
(``ROLLOUT_STREAM``), so it does not depend on how many weights were drawn before it.
:func:`initial_weights` is what a run's ``init_weights.json`` records.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping, Sequence
from functools import partial

import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

ROLLOUT_STREAM = "rollout"


def module_seed(seed: int, name: str) -> int:
    """A 63-bit seed from the run seed and a module (or stream) name; stable across runs and hosts."""
    digest = hashlib.sha256(f"{seed}/{name}".encode()).digest()
    return int.from_bytes(digest[:8], "little") & (2**63 - 1)


def init_module(name: str, parts: Sequence[tuple[nn.Module, float]], seed: int) -> None:
    """SB3's orthogonal init (gain per part, biases 0) of one named module, from its own stream.

    The global torch RNG is left as it was (``fork_rng``), so nothing built later sees a
    different state because this module exists.
    """
    with th.random.fork_rng(devices=[]):
        th.manual_seed(module_seed(seed, name))
        for module, gain in parts:
            module.apply(partial(ActorCriticPolicy.init_weights, gain=gain))


def tensors_digest(tensors: Iterable[th.Tensor]) -> str:
    """sha256 over dtype, shape and bytes of each tensor, in order."""
    h = hashlib.sha256()
    for t in tensors:
        t = t.detach().cpu().contiguous()
        h.update(f"{t.dtype}{tuple(t.shape)}".encode())
        h.update(t.numpy().tobytes())
    return h.hexdigest()


def module_digests(modules: Mapping[str, Sequence[th.Tensor]]) -> dict[str, str]:
    """Module name -> sha256 of its tensors."""
    return {name: tensors_digest(tensors) for name, tensors in modules.items()}


def initial_weights(modules: Mapping[str, Sequence[th.Tensor]], seed: int) -> dict[str, object]:
    """The content of ``init_weights.json``: ``{"seed", "modules": {name: sha256}}``."""
    return {"seed": seed, "modules": module_digests(modules)}
