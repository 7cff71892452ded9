"""The pre-registered analysis of a sweep: what its report will test, fixed before launch.

A sweep's ``analysis`` section names the confirmatory family (the primary metrics, each
tested for every non-baseline arm against the baseline, Holm over the family only), the
alternative (the sign of ``mean(other arm) - mean(baseline)``), alpha, the smallest
effect of interest and, optionally, a noise estimate (per-seed SD) for the power of the
design. Secondary metrics are reported and labelled exploratory, never given a verdict.

It is part of the lock (:mod:`ablate.spec.lock`), so editing it after the lock is drift,
and ``ablate launch`` journals its hash before the first run starts
(:mod:`ablate.rundir.analysis_journal`). No torch: the plan/lock/check path reads it.
"""

from __future__ import annotations

import hashlib
from typing import Any, Literal

from pydantic import (
    Field,
    SerializerFunctionWrapHandler,
    field_validator,
    model_serializer,
    model_validator,
)

from ablate.metric_catalogue import DEFAULT_SECONDARY, HEADLINE, all_metric_names, metric_def
from ablate.spec.record import canonical_json
from ablate.spec.schema import Frozen

PositiveOrPerMetric = float | dict[str, float]

#: The most looks a sequential design may take (each an interim analysis of every arm).
MAX_LOOKS = 10
#: The fewest seeds per arm of a first look: what a report compares at least
#: (ablate.report.load.MIN_RUNS_PER_ARM).
MIN_FIRST_LOOK = 3


class Sequential(Frozen):
    """A pre-registered group-sequential design (:mod:`ablate.report.sequential`)."""

    looks: tuple[int, ...] = Field(
        description="seeds per arm at each interim analysis, increasing; the last is the most "
        "a study trains",
    )
    boundary: Literal["obrien_fleming", "pocock"] = Field(
        "obrien_fleming",
        description="the Lan-DeMets alpha-spending family: obrien_fleming spends almost nothing "
        "early, pocock evenly",
    )
    futility: float | None = Field(
        None,
        gt=0.0,
        lt=1.0,
        description="non-binding: an interim look whose permutation p exceeds it stops for "
        "futility; null: never",
    )

    @field_validator("looks")
    @classmethod
    def _increasing(cls, looks: tuple[int, ...]) -> tuple[int, ...]:
        if not 2 <= len(looks) <= MAX_LOOKS:
            raise ValueError(f"must hold 2 to {MAX_LOOKS} looks, got {len(looks)}")
        if looks[0] < MIN_FIRST_LOOK:
            raise ValueError(
                f"the first look needs at least {MIN_FIRST_LOOK} seeds per arm (a report "
                f"compares no fewer), got {looks[0]}"
            )
        if any(b <= a for a, b in zip(looks, looks[1:], strict=False)):
            raise ValueError(f"must increase strictly, got {list(looks)}")
        return looks


def _check_metric(name: str) -> str:
    if metric_def(name) is None:
        raise ValueError(f"unknown metric {name!r}; allowed: {', '.join(all_metric_names())}")
    return name


class Analysis(Frozen):
    """The analysis a sweep's report applies; every field is written before the first run."""

    primary: tuple[str, ...] = Field(
        HEADLINE,
        description="the confirmatory family: MODE.METRIC names, each given a verdict (Holm over them)",
    )
    alternative: Literal["two-sided", "greater", "less"] = Field(
        "two-sided",
        description="the sign of mean(other arm) - mean(baseline) the verdict may establish",
    )
    baseline: Any = Field(
        None,
        description="the varied value the other arms are compared with; None: the first of vary",
    )
    alpha: float = Field(0.05, gt=0.0, lt=1.0, description="the family-wise error rate")
    smallest_effect: PositiveOrPerMetric | None = Field(
        None,
        description="the smallest difference that matters, in the metric's units (one number, "
        "or MODE.METRIC -> number); the power of the design is computed for it",
    )
    noise_sd: PositiveOrPerMetric | None = Field(
        None,
        description="expected per-seed SD of the primary metric(s) (or MODE.METRIC -> SD); "
        "`ablate plan --pilot DIR` measures it instead",
    )
    power: float = Field(0.8, gt=0.0, lt=1.0, description="the power seeds-needed is solved for")
    secondary: tuple[str, ...] = Field(
        DEFAULT_SECONDARY, description="reported and labelled exploratory; never given a verdict"
    )
    sequential: Sequential | None = Field(
        None,
        description="a group-sequential design (looks, boundary, futility); null: the fixed "
        "design, every seed trained",
    )
    pool_parent_weights: bool = Field(
        False,
        description="true: the report pools children of one parent config bound to different "
        "parent checkpoints (a parent retrained, or trained on several machines) and lists "
        "them; false: it refuses such a pool",
    )

    @model_serializer(mode="wrap")
    def _fixed_design_unchanged(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        # A fixed design that refuses mixed parent weights serialises (and hashes, locks
        # and journals) as it did before these fields existed: no existing lock moves.
        out: dict[str, Any] = handler(self)
        if out.get("sequential") is None:
            out.pop("sequential", None)
        if out.get("pool_parent_weights") is False:
            out.pop("pool_parent_weights", None)
        return out

    @field_validator("primary", "secondary")
    @classmethod
    def _known(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        for n in names:
            _check_metric(n)
        if len(set(names)) != len(names):
            raise ValueError(f"names a metric twice: {list(names)}")
        return names

    @field_validator("smallest_effect", "noise_sd")
    @classmethod
    def _positive(cls, v: PositiveOrPerMetric | None) -> PositiveOrPerMetric | None:
        values = v.values() if isinstance(v, dict) else [] if v is None else [v]
        for x in values:
            if not x > 0:
                raise ValueError(f"must be > 0, got {x}")
        if isinstance(v, dict):
            for k in v:
                _check_metric(k)
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Analysis:
        if not self.primary:
            raise ValueError("primary must name at least one metric (the confirmatory family)")
        both = sorted(set(self.primary) & set(self.secondary))
        if both:
            raise ValueError(f"{', '.join(both)} is both primary and secondary; pick one")
        for name in ("smallest_effect", "noise_sd"):
            v = getattr(self, name)
            if isinstance(v, dict):
                extra = sorted(set(v) - set(self.primary))
                if extra:
                    raise ValueError(
                        f"{name} names {', '.join(extra)}, which is not a primary metric"
                    )
        return self

    def per_metric(self, name: str, field: Literal["smallest_effect", "noise_sd"]) -> float | None:
        v = getattr(self, field)
        return v.get(name) if isinstance(v, dict) else v


def analysis_hash(analysis: Analysis) -> str:
    """sha256 of the canonical JSON of the analysis (defaults filled, baseline resolved)."""
    return hashlib.sha256(canonical_json(analysis.model_dump(mode="json")).encode()).hexdigest()


def arm_label(value: Any) -> str:
    """A varied value as the report names its arm (a string as is, anything else as JSON)."""
    import json

    return value if isinstance(value, str) else json.dumps(value, sort_keys=True)
