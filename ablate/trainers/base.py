"""What every foreign-trainer adapter gives: a run directory read into a ``ForeignDump``.

A foreign run is one that ablate did not train: a run directory of mjlab / Isaac Lab,
rl-zoo3, a Hydra app, W&B, or any trainer that leaves a plain YAML/JSON config. An adapter
reads what that trainer dumped (never executing or unpickling anything) into a canonical
tree of JSON values; the foreign record (``ablate.trainers.record``) hashes that tree
exactly as ablate hashes its own records.

stdlib only: no torch, no trainer package is imported to read a dump.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol


@dataclass(frozen=True)
class IgnoredField:
    """A dotted config path (and everything under it) that is a location or label, not configuration."""

    path: str
    reason: str


@dataclass(frozen=True)
class ForeignDump:
    """One foreign run directory as read by its adapter.

    ``config``: the trainer's dumped configuration as a tree of JSON values (dicts with str
    keys, lists, str, int, float, bool, None), every value the dump has, defaults included.
    ``derived``: values completed from elsewhere than the config dump (rl-zoo3: the saved
    model's own parameter set), shown and hashed as ``derived``.
    ``seed_path``: the dotted path of the run's seed in ``config`` (None: the adapter knows
    none); the value there may be None (the trainer set no seed).
    ``ignored``: paths diff shows as ignored, each with its reason, never silently.
    ``provenance``: git commit / diff files, package versions where dumped, and
    ``dump_sha256`` {relative path: sha256} of every file read.
    """

    kind: str
    config: dict[str, Any]
    derived: dict[str, Any] = field(default_factory=dict)
    seed_path: str | None = None
    ignored: tuple[IgnoredField, ...] = ()
    provenance: dict[str, Any] = field(default_factory=dict)


class Adapter(Protocol):
    """One trainer's reader. ``detect`` is cheap (file names only); ``read`` raises UserError."""

    kind: str

    def detect(self, run_dir: Path) -> bool: ...

    def read(self, run_dir: Path) -> ForeignDump: ...
