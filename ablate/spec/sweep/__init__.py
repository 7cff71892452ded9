"""Sweeps: one base spec, exactly one varied field, several seeds -> a plan of run records.

Three jobs, a module each: :mod:`.load` reads and validates a sweep file (``load_sweep``
-> ``Sweep``), :mod:`.plan` resolves its values x seeds (``plan_sweep`` -> ``Plan``), and
:mod:`.materialize` writes the plan's run directories (``materialize``).
"""

from ablate.spec.loading import dotted, sweep_file_for
from ablate.spec.overrides import parse_set
from ablate.spec.sweep.load import (
    NO_BUDGET,
    Sweep,
    SweepFile,
    load_sweep,
    named_sweep,
)
from ablate.spec.sweep.materialize import materialize
from ablate.spec.sweep.plan import Plan, PlannedRun, plan_sweep, unresolved_specs

__all__ = [
    "SweepFile",
    "Sweep",
    "PlannedRun",
    "Plan",
    "load_sweep",
    "named_sweep",
    "sweep_file_for",
    "plan_sweep",
    "materialize",
    "unresolved_specs",
    "parse_set",
    "dotted",
    "NO_BUDGET",
]
