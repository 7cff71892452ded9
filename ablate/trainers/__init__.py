"""Foreign trainers: one module per trainer, each exporting ``ADAPTER`` (``base.Adapter``).

``ADAPTER_MODULES`` lists them in detection order, most specific first; a module is
imported only when its kind is asked for, so that reading one trainer's dump never
imports another's reader.

The modules (docs/trainers/README.md):
- ``base``: ``ForeignDump``, ``IgnoredField``, the ``Adapter`` protocol;
- ``dump_yaml``: a dump's YAML with exactly the Python tags its trainer writes;
- ``common``: file digests, ``find_seed``, ``require_mapping`` (what adapters share);
- ``record``: the foreign record (hashed, written atomically, verified on read);
- ``diff``: the refusing field-by-field diff of two runs of one kind;
- ``lookup``: ``load_run`` (an ablate or a foreign record from a command's argument);
- ``show``: ``ablate show``'s text; ``study``: ``ablate import``; ``metrics``: TensorBoard
  and JSON values; ``study_report``: ``ablate report`` of an imported study;
  ``study_lock``: its lock and drift check;
- one module per adapter: ``hydra``, ``wandb``, ``plain`` (and the others the registry names).
"""

from __future__ import annotations

import importlib
from pathlib import Path

from ablate.errors import UserError
from ablate.trainers.base import Adapter, ForeignDump, IgnoredField

__all__ = ["ADAPTER_MODULES", "Adapter", "ForeignDump", "IgnoredField", "adapter", "detect_kind"]

#: kind -> module; detection tries them in this order (``plain`` last: it takes any
#: YAML/JSON file, never a directory).
ADAPTER_MODULES: dict[str, str] = {
    "rl_zoo3": "ablate.trainers.rl_zoo3",
    # both read params/{env,agent}.yaml; each detects only its own (Isaac Lab's sim
    # config names a device, or it pickles params/*.pkl)
    "isaaclab": "ablate.trainers.isaaclab",
    "mjlab": "ablate.trainers.mjlab",
    "hydra": "ablate.trainers.hydra",
    "wandb": "ablate.trainers.wandb",
    "plain": "ablate.trainers.plain",
}


def adapter(kind: str) -> Adapter:
    """The adapter of ``kind``; a UserError naming the kinds there are otherwise."""
    module = ADAPTER_MODULES.get(kind)
    if module is None:
        raise UserError(
            f"unknown trainer kind {kind!r}; allowed: {', '.join(ADAPTER_MODULES) or 'none'}",
            field="kind",
        )
    found: Adapter = importlib.import_module(module).ADAPTER
    return found


def detect_kind(run_dir: Path) -> str | None:
    """The first kind whose adapter recognises ``run_dir`` by its file names, or None."""
    for kind in ADAPTER_MODULES:
        if adapter(kind).detect(run_dir):
            return kind
    return None
