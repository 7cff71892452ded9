"""The post-run audit's two comparisons on foreign records (ablate.trainers.sweep.audit)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ablate.trainers.base import ForeignDump
from ablate.trainers.record import ForeignRecord, make_foreign_record
from ablate.trainers.sweep.audit import against_pair, against_plan
from ablate.trainers.sweep.plan import PlannedRun


def _record(lr: float, seed: int, noise: float = 0.3, version: str = "1.3.2") -> ForeignRecord:
    config = {"seed": seed, "steps": 6, "noise": noise, "optim": {"lr": lr, "momentum": 0.0}}
    dump = ForeignDump(
        kind="hydra",
        config=config,
        seed_path="seed",
        provenance={"versions": {"hydra-core": version}, "dump_sha256": {}},
    )
    return make_foreign_record(dump, source=Path("."))


def _planned(config: dict[str, Any]) -> PlannedRun:
    return PlannedRun("r", 0.1, 1, (), {"optim.lr": 0.1}, "h", config, config)


def test_paired_runs_may_differ_in_the_varied_field_and_the_seed_only() -> None:
    assert against_pair(_record(0.1, 1), _record(0.2, 1), "optim.lr") == []
    assert against_pair(_record(0.1, 1), _record(0.2, 2), "optim.lr") == []
    moved = against_pair(_record(0.1, 1), _record(0.2, 1, noise=0.5), "optim.lr")
    assert moved == ["noise: 0.3 vs 0.5"]
    versions = against_pair(_record(0.1, 1), _record(0.2, 1, version="1.3.3"), "optim.lr")
    assert len(versions) == 1 and "hydra-core" in versions[0]
    # a path the sweep declared before the runs (audit.ignore) is not counted
    newer = _record(0.2, 1, version="1.3.3")
    assert against_pair(_record(0.1, 1), newer, "optim.lr", ("provenance.versions",)) == []
    assert against_pair(_record(0.1, 1), newer, "optim.lr", ("provenance.git",)) == versions


def test_a_dump_must_hold_the_planned_config_field_for_field() -> None:
    planned = _planned({"seed": 1, "steps": 6, "noise": 0.3, "optim": {"lr": 0.1, "momentum": 0.0}})
    assert against_plan("hydra", planned, "seed", _record(0.1, 1)) == []
    assert against_plan("hydra", planned, "seed", _record(0.1, 1, noise=0.5)) == [
        "noise: planned 0.3, dumped 0.5"
    ]
    assert against_plan("hydra", planned, "seed", _record(0.2, 1)) == [
        "optim.lr: planned 0.1, dumped 0.2"
    ]


def test_a_trainer_that_cannot_resolve_is_held_to_its_overrides_and_seed() -> None:
    planned = PlannedRun("r", 0.1, 1, (), {"optim.lr": 0.1}, "h", None, None)
    assert against_plan("hydra", planned, "seed", _record(0.1, 1, noise=0.9)) == []
    assert against_plan("hydra", planned, "seed", _record(0.1, 2)) == ["seed: planned 1, dumped 2"]
