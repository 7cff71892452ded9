"""The derived rule of the foreign diff, and ``show``'s marking of derived values.

Dumps built through the adapter seam (``ForeignDump``) as an adapter returns them; the
rl-zoo3 adapter's tests cover the same on a real trainer's saved model.
"""

from __future__ import annotations

from pathlib import Path

from ablate.trainers.base import ForeignDump
from ablate.trainers.diff import diff_foreign
from ablate.trainers.record import make_foreign_record
from ablate.trainers.show import foreign_record_text


def _record(lr: float, default_eps: float, seed: int = 1) -> object:
    dump = ForeignDump(
        kind="plain",
        config={"seed": seed, "learning_rate": lr},
        derived={"learning_rate": lr, "optimizer": {"eps": default_eps}, "seed": seed},
        seed_path="seed",
        provenance={"dump_sha256": {}},
    )
    return make_foreign_record(dump, source=Path("."))


def test_a_derived_value_restating_a_counted_field_is_not_counted() -> None:
    result = diff_foreign(_record(0.1, 1e-8), _record(0.2, 1e-8))  # type: ignore[arg-type]
    assert [d.path for d in result.differences] == ["learning_rate"]
    assert [d.path for d in result.derived] == ["derived.learning_rate"]
    assert result.comparable


def test_a_derived_value_differing_alone_is_counted() -> None:
    result = diff_foreign(_record(0.1, 1e-8), _record(0.2, 1e-5))  # type: ignore[arg-type]
    assert [d.path for d in result.differences] == ["learning_rate", "derived.optimizer.eps"]
    assert not result.comparable


def test_two_seeds_differ_in_the_seed_alone() -> None:
    result = diff_foreign(_record(0.1, 1e-8, 1), _record(0.1, 1e-8, 2))  # type: ignore[arg-type]
    assert [d.path for d in result.differences] == ["seed"]
    assert result.is_seed(result.differences[0]) and result.seed.state == "differs"


def test_show_marks_each_derived_line() -> None:
    text = foreign_record_text(_record(0.1, 1e-8))  # type: ignore[arg-type]
    derived = text.split("--- derived", 1)[1].splitlines()[1:]
    assert derived and all(line.endswith("# derived") for line in derived)
    assert "  eps: 1.0e-08  # derived" in derived
