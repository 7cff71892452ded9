"""The post-run audit of a launched foreign run: its own dump against its plan and its pair.

- **Against the plan.** Hydra: every field of the dumped ``.hydra/config.yaml`` equals the
  planned composed config (``--cfg job`` before the run), field for field; a default the
  app changed, or an environment variable its code read, shows as a field that moved.
  rl-zoo3 and mjlab (no config before the run): every planned override and the seed are
  in the dump with the planned value. Isaac Lab (3.x) also: no override was added as a
  new attribute. It sets ``env.a.b=v`` by ``setattr`` and warns when the field does not
  exist, so a misspelled path lands in the dump beside the intended field, which keeps
  its default; the dump alone cannot tell it from a real field (both arms carry it, with
  the planned value), the run's log can: each such warning is a finding.
- **Against its paired arm** (the other arms' runs of the same seed): the refusing diff
  (``ablate.trainers.diff``) may show the varied field and the seed, nothing else; any
  other field (a package version, a default, a derived value, the trainer's git state)
  drifts both runs, unless the sweep's ``audit.ignore`` names it before the runs (listed
  in the plan and the report, as ``ablate diff --ignore``).

Each finding is one short string naming the field; a run with any is ``drifted``.
"""

from __future__ import annotations

import re
from typing import Any

from ablate.spec.paths import ABSENT, flatten
from ablate.spec.record import canonical_json
from ablate.trainers.diff import diff_foreign
from ablate.trainers.record import ForeignRecord, subtree, under
from ablate.trainers.sweep.plan import PlannedRun

__all__ = ["added_by_override", "against_pair", "against_plan", "record_path"]

#: Isaac Lab's warning (isaaclab_tasks/utils/hydra.py ``_setattr``) for an override whose
#: field does not exist; its path is the override's without ``env.`` / ``agent.``.
ISAACLAB_ADDED = re.compile(
    r"Override '([^']+)': \w+ has no field '[^']+'; it is added as a new attribute"
)


def record_path(kind: str, path: str) -> str:
    """A trainer path (an override's name) as the adapter's record names it."""
    if kind == "rl_zoo3":
        return "args.seed" if path == "seed" else f"hyperparams.{path}"
    if kind == "mjlab":
        return path.replace("-", "_")
    return path


def _show(v: Any) -> str:
    return "absent" if v is ABSENT else repr(v)


def against_plan(kind: str, planned: PlannedRun, seed_key: str, record: ForeignRecord) -> list[str]:
    """What the run's dump shows that its plan did not say."""
    found: list[str] = []
    if planned.config_unresolved is not None:
        dumped = {k: v for k, v in record.config.items() if k != "hydra"}
        plan_flat = dict(flatten(planned.config_unresolved))
        dump_flat = dict(flatten(dumped))
        for path in sorted(set(plan_flat) | set(dump_flat)):
            a, b = plan_flat.get(path, ABSENT), dump_flat.get(path, ABSENT)
            if a is ABSENT or b is ABSENT or canonical_json(a) != canonical_json(b):
                found.append(f"{path}: planned {_show(a)}, dumped {_show(b)}")
        return found
    expected = {**planned.overrides, seed_key: planned.seed}
    for path, value in expected.items():
        at = record_path(kind, path)
        got = subtree(record.config, at)
        if got is ABSENT or canonical_json(got) != canonical_json(value):
            found.append(f"{at}: planned {value!r}, dumped {_show(got)}")
    return found


def against_pair(
    record: ForeignRecord, paired: ForeignRecord, varied: str, ignore: tuple[str, ...] = ()
) -> list[str]:
    """Fields besides the varied one, the seed and the sweep's ``audit.ignore`` paths in
    which two paired runs differ."""
    result = diff_foreign(record, paired)
    return [
        f"{d.path}: {_show(d.a)} vs {_show(d.b)}"
        for d in result.differences
        if not result.is_seed(d) and d.path != varied and not any(under(d.path, p) for p in ignore)
    ]


def added_by_override(planned: PlannedRun, log_text: str) -> list[str]:
    """The overrides Isaac Lab's train script added as new attributes (its warning in the
    run's log), named as planned where one planned override ends in the warned path."""
    found: list[str] = []
    for path in dict.fromkeys(ISAACLAB_ADDED.findall(log_text)):
        named = [k for k in planned.overrides if k.split(".", 1)[-1] == path]
        at = named[0] if len(named) == 1 else path
        found.append(
            f"{at}: no such field; Isaac Lab added it as a new attribute (a misspelled "
            "override?), the field meant keeps its default"
        )
    return found
