"""Whether a planned sweep can mean anything: checked before any record is written.

A sweep compares arms: the runs of one varied value against another's at the same seeds.
The comparison means nothing when two arms are one configuration (an arm compared with
itself), when two arms share run ids (one arm's runs overwrite the other's), or when a
run's label (its varied value and run id, outside the hash) does not follow from its
hashed config (launch and every reader refuse such a record). :func:`check_design`
refuses each with one line naming the values; it reads the plan only, in O(runs).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from ablate.errors import UserError
from ablate.spec.overrides import canonical, leaf


def check_design(
    *,
    file: str,
    varied: str,
    values: Sequence[Any],
    runs: Sequence[tuple[int, int, str, str]],
    labels: Sequence[Any],
    configs: Sequence[dict[str, Any]],
) -> None:
    """Refuse a design whose arms cannot be told apart.

    ``values``: the varied values as written (value index -> value). ``runs``: one
    (value index, seed, run id, config hash) per planned run. ``labels``: per value index,
    its runs' varied value (the spec's leaf); ``configs``: per value index, its resolved
    config's JSON (a seed's copy differs in the seed only, so one stands for all).
    """
    field = f"vary.{varied}"
    by_id: dict[str, int] = {}
    for vi, _seed, run_id, _hash in runs:
        other = by_id.setdefault(run_id, vi)
        if other != vi:
            raise UserError(
                f"values [{other}] {_shown(values[other])} and [{vi}] {_shown(values[vi])} give "
                f"the same run id {run_id} (a run id keeps a value's letters, digits and dots): "
                "one arm's runs would overwrite the other's; give values that differ in those "
                "characters",
                file=file,
                field=field,
            )
    by_hash: dict[tuple[int, str], int] = {}
    for vi, seed, _run_id, config_hash in runs:
        other = by_hash.setdefault((seed, config_hash), vi)
        if other != vi:
            raise UserError(
                f"values [{other}] {_shown(values[other])} and [{vi}] {_shown(values[vi])} "
                f"resolve to the same configuration (config hash {config_hash[:12]} at seed "
                f"{seed}): an arm would be compared with itself; vary a field whose values "
                "change what is trained",
                file=file,
                field=field,
            )
    for vi, (label, config) in enumerate(zip(labels, configs, strict=True)):
        try:
            resolved = leaf(config, varied)
        except (KeyError, IndexError, TypeError):
            raise UserError(
                "is no field of the resolved config, so a run's label cannot follow from it; "
                "vary a field of the run spec",
                file=file,
                field=field,
            ) from None
        if canonical(resolved) != canonical(label):
            raise UserError(
                f"value [{vi}] {_shown(values[vi])} resolves to {_shown(resolved)} in the resolved "
                "config, so its runs' labels would not follow from their configs (every reader "
                "refuses such a record); give the value as it resolves",
                file=file,
                field=field,
            )


def _shown(value: Any) -> str:
    """A value as YAML and JSON both write it (``null``, ``"a b.xml"``, ``[1, 2]``)."""
    return json.dumps(value, ensure_ascii=False, default=str)
