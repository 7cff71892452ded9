"""Canonical hashing, atomic records, verification on read."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ablate.errors import UserError
from ablate.spec.record import (
    canonical_json,
    config_hash,
    make_record,
    provenance,
    read_record,
    record_json,
    write_record,
)
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec

json_scalars = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text()
)
json_values = st.recursive(
    json_scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=20,
)


@pytest.fixture(scope="module")
def record():  # noqa: ANN201
    return make_record(resolve(RunSpec(seed=1)))


def _reordered(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _reordered(value[k]) for k in reversed(list(value))}
    if isinstance(value, list):
        return [_reordered(v) for v in value]
    return value


@given(st.dictionaries(st.text(max_size=8), json_values, max_size=6))
@pytest.mark.slow
def test_canonical_json_ignores_key_order(data: dict[str, Any]) -> None:
    assert canonical_json(_reordered(data)) == canonical_json(data)
    assert config_hash(_reordered(data)) == config_hash(data)


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_floats_round_trip_exactly(x: float) -> None:
    back = json.loads(canonical_json({"x": x}))["x"]
    assert back == x and math.copysign(1.0, back) == math.copysign(1.0, x)
    assert canonical_json({"x": back}) == canonical_json({"x": x})


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6))
def test_any_change_of_a_float_changes_the_hash(x: float) -> None:
    y = math.nextafter(x, math.inf)
    assert config_hash({"gamma": x}) != config_hash({"gamma": y})


def test_nan_cannot_be_hashed() -> None:
    with pytest.raises(ValueError):
        canonical_json({"x": float("nan")})


@settings(max_examples=25, deadline=None)
@given(
    gamma=st.floats(min_value=0.5, max_value=1.0, exclude_min=True),
    lr=st.floats(min_value=1e-6, max_value=1e-2),
    seed=st.integers(min_value=0, max_value=2**31),
)
def test_record_round_trip_keeps_hash(
    tmp_path_factory: pytest.TempPathFactory, gamma: float, lr: float, seed: int
) -> None:
    rec = make_record(
        resolve(
            RunSpec.model_validate(
                {"ppo": {"gamma": gamma}, "optimizer": {"learning_rate": lr}, "seed": seed}
            )
        )
    )
    d = tmp_path_factory.mktemp("rec")
    write_record(d, rec)
    back = read_record(d / "record.json")
    assert (
        back == rec and back.config.ppo.gamma == gamma and back.config.optimizer.learning_rate == lr
    )


def test_record_json_has_the_four_keys(record, tmp_path: Path) -> None:  # noqa: ANN001
    write_record(tmp_path, record)
    data = json.loads((tmp_path / "record.json").read_text())
    assert set(data) == {"config", "config_hash", "provenance", "run"}
    assert data["config_hash"] == config_hash(data["config"])
    prov = data["provenance"]
    assert {"commit", "dirty", "diff_sha256"} <= set(prov["git"])
    assert {
        "python",
        "ablate",
        "mujoco",
        "torch",
        "stable-baselines3",
        "gymnasium",
        "numpy",
    } <= set(prov["versions"])
    assert prov["versions"]["torch"]  # read from metadata, not imported
    assert prov["platform"] and prov["created_utc"]
    assert read_record(tmp_path) == record  # a run dir works as well as the file


def test_tampered_record_is_refused(record, tmp_path: Path) -> None:  # noqa: ANN001
    write_record(tmp_path, record)
    path = tmp_path / "record.json"
    data = json.loads(path.read_text())
    data["config"]["rewards"]["loco"]["vx"] = 3.0
    path.write_text(json.dumps(data, indent=2))
    with pytest.raises(UserError, match=r"record\.json: config_hash: does not match .*refusing"):
        read_record(path)


def test_location_is_not_identity(record) -> None:  # noqa: ANN001
    data = record.config.model_dump(mode="json")
    moved = json.loads(json.dumps(data))
    moved["robot"]["mjcf"] = "/elsewhere/humanoid.xml"
    assert config_hash(moved) == config_hash(data)
    moved["robot"]["mjcf_sha256"] = "0" * 64
    assert config_hash(moved) != config_hash(data)


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (b"{not json", "not valid JSON"),
        (b"[]", "not a run record"),
        (b'{"config": {}}', "missing config_hash, provenance"),
        (b"\x00\x01binary", "binary"),
    ],
)
def test_unreadable_records_are_refused(tmp_path: Path, content: bytes, needle: str) -> None:
    path = tmp_path / "record.json"
    path.write_bytes(content)
    with pytest.raises(UserError, match=needle):
        read_record(path)
    with pytest.raises(UserError, match="no such record.json"):
        read_record(tmp_path / "missing.json")


def test_write_is_atomic_and_leaves_no_temp_files(record, tmp_path: Path) -> None:  # noqa: ANN001
    write_record(tmp_path, record)
    write_record(tmp_path, record)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["record.json"]
    assert (tmp_path / "record.json").read_text() == record_json(record)


def test_provenance_has_git_state() -> None:
    p = provenance()
    assert p.git.commit is None or len(p.git.commit) == 40
    assert (p.git.diff_sha256 is not None) == bool(p.git.dirty)
