"""The design of a sweep before it runs, and a pilot's noise estimate.

``ablate plan`` prints the design, ``ablate launch`` prints it and hands
:func:`plan_feasibility` to the launch, which journals its result
(:mod:`ablate.rundir.analysis_journal`) before any run starts.

No torch: ``ablate plan`` and ``ablate launch`` use it before anything is trained.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.report import design
from ablate.spec.analysis import Analysis, arm_label
from ablate.spec.loading import read_json_file


@dataclass(frozen=True)
class Noise:
    """Per-seed SDs per primary metric: metric -> (baseline arm, other arm), and where from."""

    sds: dict[str, tuple[float, float]]
    source: str


def analysis_noise(analysis: Analysis) -> Noise:
    sds = {}
    for m in analysis.primary:
        sd = analysis.per_metric(m, "noise_sd")
        if sd is not None:
            sds[m] = (sd, sd)
    return Noise(sds, "analysis.noise_sd")


def pilot_noise(pilot: Path, analysis: Analysis, arms: list[str]) -> Noise:
    """The per-arm SD of each primary metric over a finished sweep's done, evaluated runs.

    ``pilot`` is that sweep's records folder (``<records>/<sweep>``). Its arms must carry
    the labels of this sweep's baseline and other arm.
    """
    from ablate.spec.record import read_record

    pilot = Path(pilot)
    if not pilot.is_dir():
        raise UserError("is not a folder of run records (<records>/<sweep>)", file=str(pilot))
    values: dict[str, dict[str, list[float]]] = {}
    for d in sorted(p for p in pilot.iterdir() if (p / "record.json").is_file()):
        rd = RunDir(d)
        if rd.read_state() != "done" or not (d / "eval.json").is_file():
            continue
        rec = read_record(d)
        if rec.run is None or rec.run.varied is None:
            continue
        arm = arm_label(rec.run.varied.value)
        ev = read_json_file(d / "eval.json")
        for m in analysis.primary:
            mode, _, key = m.partition(".")
            v = (ev.get(mode) or {}).get(key)
            if v is not None and math.isfinite(float(v)):
                values.setdefault(m, {}).setdefault(arm, []).append(float(v))
    base, other = analysis.baseline, next(a for a in arms if a != analysis.baseline)
    sds: dict[str, tuple[float, float]] = {}
    for m in analysis.primary:
        per_arm = values.get(m, {})
        for a in (base, other):
            if len(per_arm.get(a, [])) < 2:
                raise UserError(
                    f"has {len(per_arm.get(a, []))} done, evaluated run(s) of arm {a} with {m}; "
                    "a pilot needs at least 2 per arm",
                    file=str(pilot),
                )
        sds[m] = (_sd(per_arm[base]), _sd(per_arm[other]))
    n = min(len(v) for per in values.values() for v in per.values())
    return Noise(sds, f"pilot {pilot} ({n}+ seeds per arm)")


def _sd(v: list[float]) -> float:
    mean = sum(v) / len(v)
    return math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1))


def sweep_design(
    analysis: Analysis,
    arms: list[str],
    seeds_per_arm: int,
    *,
    family: tuple[str, ...] | None = None,
    noise: Noise | None = None,
) -> design.Feasibility:
    """The feasibility of ``analysis`` for these arms and seeds (``family``: the primary metrics kept)."""
    family = analysis.primary if family is None else family
    noise = noise or analysis_noise(analysis)
    return design.feasibility(
        seeds_per_arm=seeds_per_arm,
        baseline=str(analysis.baseline),
        others=tuple(a for a in arms if a != analysis.baseline),
        family=family,
        alpha=analysis.alpha,
        alternative=analysis.alternative,
        effects={m: analysis.per_metric(m, "smallest_effect") for m in family},
        noise=noise.sds,
        noise_source=noise.source,
        target_power=analysis.power,
    )


def sequential_design(analysis: Analysis, feas: design.Feasibility) -> Any:
    """The operating characteristics of the analysis's sequential rule (None: a fixed design),
    at the smallest effect and noise the feasibility used (``analysis.noise_sd`` or a pilot)."""
    seq = analysis.sequential
    if seq is None:
        return None
    from ablate.report.sequential import operating_characteristics

    test = feas.tests[0] if feas.tests else None
    have_noise = test is not None and test.power is not None and test.effect is not None
    return operating_characteristics(
        seq.looks,
        seq.boundary,
        alpha=analysis.alpha,
        alternative=analysis.alternative,
        futility=seq.futility,
        effect=test.effect if have_noise and test else None,
        sd=test.sd_baseline if have_noise and test else None,
        sd_other=test.sd_other if have_noise and test else None,
        target_power=analysis.power,
    )


def design_lines(feas: design.Feasibility, left_out: dict[str, str]) -> list[str]:
    """What ``plan`` and ``launch`` say of a design: its feasibility, then what the family leaves out."""
    return [
        *feas.lines(),
        *(f"left out of the confirmatory family: {m}: {why}" for m, why in left_out.items()),
    ]


def plan_design(
    plan: Any, *, pilot: Path | None = None
) -> tuple[design.Feasibility, dict[str, str]]:
    """The feasibility of a planned sweep, and the primary metrics its config cannot measure.

    A primary metric of a mode no configured curriculum level trains for (the walking mode
    without any velocity command) is left out of the family, as the report will.
    """
    from ablate.report.conditions import RunLevels, compare_conditions

    analysis = plan.sweep.analysis
    arms = [arm_label(v) for v in plan.values]
    first = plan.runs[0].record.config.model_dump(mode="json")
    modes = tuple(first["evaluation"]["modes"])
    conditions = compare_conditions([RunLevels(arms[0], first, None)], modes)
    untrained = {c.mode: c.why_untrained for c in conditions if not c.trained}
    left_out = {
        m: str(untrained[m.partition(".")[0]])
        for m in analysis.primary
        if m.partition(".")[0] in untrained
    }
    family = tuple(m for m in analysis.primary if m not in left_out)
    noise = pilot_noise(pilot, analysis, arms) if pilot is not None else None
    feas = sweep_design(analysis, arms, len(plan.seeds), family=family, noise=noise)
    return feas, left_out


def plan_feasibility(plan: Any) -> design.Feasibility:
    """The feasibility a launch journals for ``plan`` (its design, the family as the report keeps it)."""
    return plan_design(plan)[0]
