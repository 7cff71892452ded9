"""``ablate plan``: a sweep resolved into its runs, what its design can show, its wall time
here, and, with a records dir, its records materialised (state planned). Nothing is run.

Above report/ (the design) and run/ (the estimate). No torch, no ray.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ablate.spec.diff import format_value


@dataclass(frozen=True)
class Planned:
    """A plan (``spec.sweep.plan.Plan``), its design (``report.design.Feasibility``, the
    primary metrics left out and why, the sequential rule's characteristics or None), its
    estimate (None: not asked) and, with ``records``, the run dirs materialised (``new``:
    those that held no record before)."""

    sweep: Path
    plan: Any
    feasibility: Any
    left_out: dict[str, str]
    sequential: Any
    estimate: Any
    records: Path | None = None
    dirs: tuple[Path, ...] = ()
    new: tuple[Path, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """``ablate plan --json``: the plan's summary, its run dirs, design and estimate."""
        out = self.plan.summary()
        if self.records is not None:
            out["run_dirs"] = [str(d) for d in self.dirs]
        out["design"] = self.feasibility.to_json() | {"left_out": self.left_out}
        out["design"]["sequential"] = (
            self.sequential.to_json() if self.sequential is not None else None
        )
        out["estimate"] = self.estimate.to_json() if self.estimate is not None else None
        return out

    def lines(self) -> list[str]:
        """What ``ablate plan`` prints: the run matrix, the design, the estimate, what was written."""
        from ablate.report.preregistration import design_lines

        out = _matrix_lines(self.plan, self.sweep)
        out += design_lines(self.feasibility, self.left_out)
        out += self.sequential.lines() if self.sequential is not None else []
        if self.estimate is not None:
            out.append(self.estimate.text())
        if self.records is not None:
            out += self._materialised_lines(self.records)
        return out

    def _materialised_lines(self, records: Path) -> list[str]:
        from ablate.io import RunDir
        from ablate.run.progress import stage_pending

        p = self.plan
        dirs, new = self.dirs, self.new
        out = [
            f"materialised {len(dirs)} runs under {records / p.sweep.name} "
            f"({len(new)} new, {len(dirs) - len(new)} already there)"
        ]
        if p.parent is not None:
            out.append(f"parent record under {records / p.parent.rel_dir}")
            waiting = [d for d in dirs if stage_pending(RunDir(d))]
            if waiting:
                out.append(
                    f"{len(waiting)} children's records name the parent by its config hash; its "
                    "checkpoint sha256 is pending, bound when the parent has trained (`ablate "
                    "launch` trains it first); `ablate diff` compares them now"
                )
        return out


def plan_study(
    sweep: Path,
    *,
    seeds: int | None,
    budget: str | None,
    sets: list[str],
    records: Path | None,
    pilot: Path | None,
    estimate_from: Path | None,
) -> Planned:
    """Plan ``sweep`` (its design from ``pilot``'s noise where given), estimate its wall time
    from the earlier runs under ``estimate_from`` (None: no estimate), and materialise its
    records under ``records`` when given: a fault while writing (a full disk) removes what
    this plan wrote."""
    from ablate.report.preregistration import plan_design, sequential_design
    from ablate.spec.sweep import load_sweep, materialize, plan_sweep
    from ablate.study.looks import check_sequential

    if records is not None:
        from ablate.io import check_records_dir

        check_records_dir(records)
    loaded = load_sweep(sweep)
    check_sequential(loaded, seeds)
    p = plan_sweep(loaded, seeds=seeds, budget=budget, sets=sets)
    feas, left_out = plan_design(p, pilot=pilot)
    sequential = sequential_design(p.sweep.analysis, feas)
    wall = None
    if estimate_from is not None:
        from ablate import STARTED
        from ablate.run.estimate import cores, plan_estimate

        wall = plan_estimate(
            p, estimate_from, workers=cores(), planning_s=time.monotonic() - STARTED
        )
    planned = Planned(sweep, p, feas, left_out, sequential, wall)
    if records is None:
        return planned
    before = {d for d in (records / p.sweep.name).glob("*") if (d / "record.json").exists()}
    from ablate.io import undone_on_fault

    made = [records, records / p.sweep.name, *(records / p.sweep.name / r.run_id for r in p.runs)]
    if p.parent is not None:
        parent = p.parent.run_dir(records).path
        made += [parent.parent, parent]
    with undone_on_fault(*made):  # a full disk: what this plan wrote goes
        dirs = materialize(p, records)
    new = [d for d in dirs if d not in before and (d / "record.json").exists()]
    return Planned(sweep, p, feas, left_out, sequential, wall, records, tuple(dirs), tuple(new))


def _matrix_lines(p: Any, sweep: Path) -> list[str]:
    """The plan as a table: the sweep, its parent stage, what varies, one row per run, totals."""
    out = [f"sweep {p.sweep.name} ({sweep}), budget {p.budget or 'none'}"]
    if p.sets:
        out.append(f"overrides: {', '.join(p.sets)}")
    if p.parent is not None:
        pp = p.parent
        how = "frozen" if pp.frozen else "fine-tuned"
        if pp.frozen:
            how += (
                ", acting on its mean" if pp.frozen_actions == "mean" else ", sampling its actions"
            )
        if p.varied.startswith("transfer["):
            how = f"frozen or fine-tuned as {p.varied} varies"
        out.append(
            f"parent (stage 1, trained once, then reused): {pp.rel_dir}  hash {pp.config_hash[:8]}  "
            f"seed {pp.record.config.seed}  {pp.record.config.derived.total_env_steps:,} env steps  "
            f"from {pp.source}"
        )
        out.append(f"children (stage 2) start from its {pp.branch} branch, {how}")
    out.append(f"varied: {p.varied} = {' | '.join(format_value(v) for v in p.values)}")
    out.append(f"held constant: {p.held_constant} fields; seeds: {', '.join(map(str, p.seeds))}")
    width = max(len(r.run_id) for r in p.runs)
    vwidth = max(6, *(len(format_value(r.value)) for r in p.runs))
    out.append(f"{'run id':<{width}}  {'value':<{vwidth}}  seed  hash")
    for r in p.runs:
        out.append(
            f"{r.run_id:<{width}}  {format_value(r.value):<{vwidth}}  {r.seed:<4}  {r.config_hash[:8]}"
        )
    if p.parent is not None:
        steps = p.total_env_steps + p.parent.record.config.derived.total_env_steps
        out.append(f"1 parent + {len(p.runs)} runs, {steps:,} env steps in total")
    else:
        out.append(f"{len(p.runs)} runs, {p.total_env_steps:,} env steps in total")
    return out
