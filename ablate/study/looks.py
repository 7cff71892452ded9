"""Launch a sequential study look by look: train a look's seeds, evaluate them, apply the boundary.

A sweep whose pre-registered analysis has ``sequential`` (:class:`ablate.spec.analysis.
Sequential`) is launched in looks. At look k the launch trains the seeds ``1..looks[k]`` of
both arms (what an earlier look trained is done and stays), evaluates every one of them
with the standardized protocol, applies the rule of :mod:`ablate.report.sequential` at the
look's nominal level, and appends the look to ``<records>/<sweep>/looks_journal.json``.
It stops at the look that decides (efficacy or futility) or at the last look.

The journal is append-only and hash-chained: each entry holds the analysis hash, the
look's statistic, level and decision, the run ids it used with each eval.json's
``content_sha256``, the previous entry's sha256 and its own. A relaunch reads the looks
already journalled and never recomputes them with other data; a launch killed inside a
look resumes that look (its runs resume as any launch's do). An analysis that changed after
the first look is refused: the design was fixed before the data.

A sequential design takes one primary metric and two arms (one confirmatory test), so the
boundary is spent on that test alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.report.looks_journal import LookEntry, append_look, as_entry, read_looks


@dataclass
class LooksSummary:
    """What a sequential launch did: the launches of each look, and the looks journalled."""

    sweep: str
    looks: tuple[int, ...]
    entries: list[LookEntry] = field(default_factory=list)
    launches: list[Any] = field(default_factory=list)  # ablate.run.launch.LaunchSummary
    failed: str | None = None

    @property
    def decided(self) -> LookEntry | None:
        last = self.entries[-1] if self.entries else None
        return last if last is not None and last.decision != "continue" else None

    @property
    def exit_code(self) -> int:
        return 1 if self.failed else 0

    def text(self) -> str:
        lines = [s.text() for s in self.launches]
        for e in self.entries:
            lines.append(
                f"look {e.look} ({e.seeds_per_arm} seeds per arm): {e.metric} {e.other} - "
                f"{e.baseline} = {e.difference:+.4g}, permutation p {e.p:.3g} against level "
                f"{e.level:.3g}: {e.decision}"
            )
        decided = self.decided
        if self.failed:
            lines.append(f"sequential launch stopped: {self.failed}")
        elif decided is not None:
            word = {"efficacy": "decided (a difference)", "futility": "stopped for futility"}
            lines.append(
                f"sweep {self.sweep}: {word.get(decided.decision, 'at its last look')} at look "
                f"{decided.look} of {len(self.looks)}, {decided.seeds_per_arm} of at most "
                f"{self.looks[-1]} seeds per arm; `ablate report {self.sweep}` gives the verdict"
            )
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        return {
            "sweep": self.sweep,
            "looks": list(self.looks),
            "entries": [vars(e) for e in self.entries],
            "launches": [s.to_json() for s in self.launches],
            "failed": self.failed,
            "decided_at_look": None if self.decided is None else self.decided.look,
        }


def check_sequential(sweep: Any, seeds: int | None) -> None:
    """Refuse a sequential sweep the looks cannot run: a ``--seeds``, seeds other than the looks'
    1..max, more than one confirmatory test. A fixed design passes untouched."""
    seq = sweep.analysis.sequential
    if seq is None:
        return
    if seeds is not None:
        raise UserError(
            f"is refused for a sequential sweep: its design fixes the seeds (looks at "
            f"{', '.join(map(str, seq.looks))} seeds per arm); drop --seeds",
            field="--seeds",
        )
    want = tuple(range(1, seq.looks[-1] + 1))
    if tuple(sweep.seeds) != want:
        raise UserError(
            f"must be {seq.looks[-1]} (seeds 1..{seq.looks[-1]}, the last look's), since "
            f"analysis.sequential.looks ends at {seq.looks[-1]}; got {list(sweep.seeds)}",
            file=sweep.file,
            field="seeds",
        )
    if len(sweep.analysis.primary) != 1 or len(sweep.values) != 2:
        raise UserError(
            f"takes one confirmatory test: one primary metric and two arms (this sweep has "
            f"{len(sweep.analysis.primary)} primary metric(s) and {len(sweep.values)} arms)",
            file=sweep.file,
            field="analysis.sequential",
        )


# --------------------------------------------------------------------------- one look


def _arm_values(
    dirs: list[Path], metric: str, seeds: int
) -> tuple[dict[str, list[float]], dict[str, str]]:
    """Per arm, the metric of seeds 1..``seeds`` (seed order), and each run's eval sha256."""
    from ablate.report.eval_values import metric_value
    from ablate.rundir.binding import verified_eval
    from ablate.rundir.verify import state_of
    from ablate.spec.analysis import arm_label
    from ablate.spec.record import read_record

    values: dict[str, dict[int, float]] = {}
    sha: dict[str, str] = {}
    for d in dirs:
        rec = read_record(d)
        seed = rec.config.seed
        if rec.run is None or rec.run.varied is None or seed is None or seed > seeds:
            continue
        run = RunDir(d)
        ev = verified_eval(run, state_of(run)) or {}
        v = metric_value(ev, metric)
        if v is None or not math.isfinite(v):
            raise UserError(
                f"has no finite {metric} in its eval.json; a look needs it from every run",
                file=str(d),
            )
        values.setdefault(arm_label(rec.run.varied.value), {})[seed] = v
        sha[d.name] = str(ev.get("content_sha256"))
    return {a: [per[s] for s in sorted(per)] for a, per in values.items()}, sha


def launch_by_looks(options: Any) -> LooksSummary:
    """Run a sequential sweep's looks (``options``: ablate.run.launch.LaunchOptions, no seeds)."""
    import numpy as np

    from ablate.evaluate.harness import evaluate_run
    from ablate.report.sequential import decide_one, nominal_levels
    from ablate.run.launch import launch
    from ablate.run.lookup import run_dirs_for
    from ablate.rundir.binding import verified_eval
    from ablate.rundir.verify import state_of
    from ablate.spec.analysis import analysis_hash, arm_label
    from ablate.spec.sweep import load_sweep

    sweep = load_sweep(options.sweep)
    analysis = sweep.analysis
    seq = analysis.sequential
    if seq is None:
        raise ValueError("launch_by_looks needs a sweep with analysis.sequential")
    sweep_dir = Path(options.records) / sweep.name
    sha = analysis_hash(analysis)
    summary = LooksSummary(sweep=sweep.name, looks=seq.looks)
    journalled = read_looks(sweep_dir, sha)
    summary.entries = [as_entry(e) for e in journalled]
    if summary.decided is not None:
        return summary
    metric = analysis.primary[0]
    arms = [arm_label(v) for v in sweep.values]
    baseline = str(analysis.baseline) if analysis.baseline is not None else arms[0]
    other = next(a for a in arms if a != baseline)
    levels = nominal_levels(seq.looks, seq.boundary, analysis.alpha, analysis.alternative)
    for k in range(len(journalled), len(seq.looks)):
        n = seq.looks[k]
        launched = launch(replace(options, seeds=n))
        summary.launches.append(launched)
        if launched.exit_code != 0:
            summary.failed = f"look {k + 1}: {len(launched.failed)} run(s) not done"
            return summary
        dirs = [d for d in run_dirs_for(str(options.sweep), Path(options.records))]
        for d in dirs:
            run = RunDir(d)
            # an eval.json that does not verify is refused (one line), never overwritten here
            if verified_eval(run, state_of(run)) is None:
                evaluate_run(d)
        values, evals = _arm_values(dirs, metric, n)
        x = np.asarray(values.get(baseline, []), dtype=float)
        y = np.asarray(values.get(other, []), dtype=float)
        if x.size != n or y.size != n:
            summary.failed = (
                f"look {k + 1} needs {n} evaluated seeds per arm, has {x.size} of {baseline} "
                f"and {y.size} of {other}"
            )
            return summary
        decision, p = decide_one(
            x,
            y,
            level=levels[k],
            last=k + 1 == len(seq.looks),
            alternative=analysis.alternative,
            futility=seq.futility,
        )
        entry = LookEntry(
            look=k + 1,
            seeds_per_arm=n,
            metric=metric,
            baseline=baseline,
            other=other,
            level=levels[k],
            p=p,
            difference=float(y.mean() - x.mean()),
            decision=decision,
            runs=dict(sorted(evals.items())),
            values={baseline: x.tolist(), other: y.tolist()},
        )
        append_look(sweep_dir, entry, sha)
        summary.entries.append(entry)
        if decision != "continue":
            break
    return summary
