"""``ablate launch`` of a study: its design said before anything starts, then the launch, by
looks for a sequential sweep (:func:`ablate.study.looks.launch_by_looks`), else at once.

The launch journals the design the report's statistics compute
(``LaunchOptions.design``); this module hands it that computation.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from ablate.errors import UserError


@dataclass(frozen=True)
class LaunchDesign:
    """What a sweep's design can show (``report.design.Feasibility``), the primary metrics its
    config cannot measure, and its sequential rule's characteristics (None: a fixed design)."""

    feasibility: Any
    left_out: dict[str, str]
    sequential: Any

    def lines(self) -> list[str]:
        """What ``ablate launch`` says of the design before it starts anything."""
        from ablate.report.preregistration import design_lines

        out = design_lines(self.feasibility, self.left_out)
        out += self.sequential.lines() if self.sequential is not None else []
        if self.feasibility.exploratory:
            out.append("launching anyway: the sweep's journal marks it exploratory")
        return out

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = self.feasibility.to_json() | {"left_out": self.left_out}
        out["sequential"] = self.sequential.to_json() if self.sequential is not None else None
        return out


def launch_design(options: Any) -> LaunchDesign | None:
    """The design of the sweep ``options`` (``ablate.run.launch.LaunchOptions``) launches,
    said before anything is started (its refusals come from the plan); None where the plan
    needs a robot model that is not at hand (a finished sweep needs none, and the launch says
    which it is: done, or this same error). UserError: a sweep that cannot be launched so."""
    from ablate.report.preregistration import plan_design, sequential_design
    from ablate.run.finished import MODEL_FIELDS
    from ablate.spec.sweep import load_sweep, plan_sweep
    from ablate.study.looks import check_sequential

    loaded = load_sweep(options.sweep)
    check_sequential(loaded, options.seeds)
    try:
        plan = plan_sweep(
            load_sweep(options.sweep),
            seeds=options.seeds,
            budget=options.budget,
            sets=tuple(options.sets),
        )
        feas, left_out = plan_design(plan)
    except UserError as err:
        if err.field not in MODEL_FIELDS:
            raise
        return None
    return LaunchDesign(feas, left_out, sequential_design(loaded.analysis, feas))


def launch_study(options: Any) -> Any:
    """Launch ``options.sweep`` with the design journalled: by looks where its analysis is
    sequential (a ``LooksSummary``), else every run at once (a ``LaunchSummary``)."""
    from ablate.report.preregistration import plan_feasibility
    from ablate.run.launch import launch
    from ablate.spec.sweep import load_sweep

    options = replace(options, design=plan_feasibility)
    if load_sweep(options.sweep).analysis.sequential is not None:
        from ablate.study.looks import launch_by_looks

        return launch_by_looks(options)
    return launch(options)
