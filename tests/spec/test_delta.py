"""Config deltas: a delta applied to its base gives back the other config, bit for bit."""

from __future__ import annotations

from typing import Any

import pytest

from ablate.spec.delta import DeltaError, apply_delta, config_delta
from ablate.spec.record import canonical_json
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec

BASE: dict[str, Any] = {
    "ppo": {"gamma": 0.99, "epochs": 5, "clamp": None},
    "hidden": [256, 256],
    "levels": [{"a": 1, "b": [0.0, 0.3]}, {"a": 2, "b": [0.1, 0.4]}],
    "gains": {"left_hip": 5.0, "knee": 2.0},
    "odd": {"a b": 1},
    "flag": True,
    "seed": 1,
}


def _roundtrip(other: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
    changes, removed = config_delta(BASE, other)
    assert canonical_json(apply_delta(BASE, changes, removed)) == canonical_json(other)
    return changes, removed


def test_a_leaf_change_is_one_dotted_path() -> None:
    other = {**BASE, "levels": [BASE["levels"][0], {"a": 2, "b": [0.1, 0.5]}]}
    assert _roundtrip(other) == ({"levels[1].b[1]": 0.5}, [])


def test_types_stay_apart_and_lists_of_another_length_are_replaced() -> None:
    other = {**BASE, "seed": 1.0, "flag": 1, "hidden": [64, 64, 64]}
    changes, removed = _roundtrip(other)
    assert changes == {"flag": 1, "hidden": [64, 64, 64], "seed": 1.0} and removed == []


def test_keys_added_removed_and_mappings_with_odd_keys() -> None:
    other = {k: v for k, v in BASE.items() if k != "flag"}
    other["gains"] = {"left_hip": 5.0, "ankle": 1.0}
    other["odd"] = {"a b": 2}
    other["ppo"] = {**BASE["ppo"], "clamp": {"low": -1}}
    changes, removed = _roundtrip(other)
    assert removed == ["flag", "gains.knee"]
    assert changes == {"gains.ankle": 1.0, "odd": {"a b": 2}, "ppo.clamp": {"low": -1}}


def test_a_resolved_config_roundtrips() -> None:
    a = resolve(RunSpec(seed=1)).model_dump(mode="json")
    b = resolve(RunSpec.model_validate({"seed": 2, "critic": {"topology": "unified"}})).model_dump(
        mode="json"
    )
    changes, removed = config_delta(a, b)
    assert "critic.topology" in changes and changes["seed"] == 2
    assert canonical_json(apply_delta(a, changes, removed)) == canonical_json(b)
    assert apply_delta(a, {}, []) == a and apply_delta(a, {}, []) is not a


@pytest.mark.parametrize(
    ("changes", "removed", "path", "message"),
    [
        ({"ppo..gamma": 1}, [], "ppo..gamma", "malformed"),
        ({"nope.x": 1}, [], "nope.x", "has no field nope"),
        ({"hidden[5]": 1}, [], "hidden[5]", "has no item 5"),
        ({"seed.x": 1}, [], "seed.x", "is not a mapping"),
        ({}, ["ppo.lam"], "ppo.lam", "names no field"),
    ],
)
def test_a_delta_that_does_not_fit_names_its_path(
    changes: dict[str, Any], removed: list[str], path: str, message: str
) -> None:
    with pytest.raises(DeltaError, match=message) as err:
        apply_delta(BASE, changes, removed)
    assert err.value.path == path
