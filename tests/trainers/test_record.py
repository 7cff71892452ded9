"""The foreign record: hashed as ablate's own, ignored fields outside the hash, verified on read."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ablate.errors import UserError
from ablate.spec.record import canonical_json, read_record
from ablate.trainers.lookup import read_foreign_dir
from ablate.trainers.record import (
    foreign_config_hash,
    read_foreign_record,
    write_foreign_record,
)
from tests.trainers.foreign_runs import run_hydra, write_hydra_app

# one process runs the module, so its module-scoped runs are made once
pytestmark = pytest.mark.xdist_group("foreign_record")

pytest.importorskip("hydra")  # the Hydra app runs with the `hydra` extra


@pytest.fixture(scope="module")
def two_dirs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The same config run twice by a real Hydra app, into two run dirs."""
    root = tmp_path_factory.mktemp("hydra_record")
    app = write_hydra_app(root / "app")
    return run_hydra(app, root / "one", "steps=5"), run_hydra(app, root / "two", "steps=5")


def test_the_hash_leaves_the_ignored_locations_out(two_dirs: tuple[Path, Path]) -> None:
    a, b = (read_foreign_dir(d) for d in two_dirs)
    assert a.config["hydra"]["run"]["dir"] != b.config["hydra"]["run"]["dir"]
    assert a.config_hash == b.config_hash
    import hashlib

    view = a.hashed_view()
    assert "run" not in view["config"]["hydra"]
    assert a.config_hash == hashlib.sha256(canonical_json(view).encode()).hexdigest()
    assert set(a.provenance.dump_sha256) == {
        ".hydra/config.yaml",
        ".hydra/hydra.yaml",
        ".hydra/overrides.yaml",
    }


def test_written_then_read_back_equal(two_dirs: tuple[Path, Path], tmp_path: Path) -> None:
    rec = read_foreign_dir(two_dirs[0])
    path = write_foreign_record(tmp_path, rec)
    assert read_foreign_record(path) == rec


def _tampered(rec_path: Path, edit: object) -> Path:
    data = json.loads(rec_path.read_text())
    edit(data)  # type: ignore[operator]
    rec_path.write_text(json.dumps(data))
    return rec_path


def test_a_changed_value_is_refused(two_dirs: tuple[Path, Path], tmp_path: Path) -> None:
    path = write_foreign_record(tmp_path, read_foreign_dir(two_dirs[0]))
    _tampered(path, lambda d: d["config"].__setitem__("steps", 6))
    with pytest.raises(UserError, match="the record was changed after it was written") as err:
        read_foreign_record(path)
    assert err.value.field == "config_hash"


def test_an_added_ignored_path_is_refused(two_dirs: tuple[Path, Path], tmp_path: Path) -> None:
    path = write_foreign_record(tmp_path, read_foreign_dir(two_dirs[0]))
    _tampered(path, lambda d: d["ignored"].append({"path": "steps", "reason": "hidden"}))
    with pytest.raises(UserError, match="changed after it was written"):
        read_foreign_record(path)


def test_ablates_reader_names_a_foreign_record(two_dirs: tuple[Path, Path], tmp_path: Path) -> None:
    path = write_foreign_record(tmp_path, read_foreign_dir(two_dirs[0]))
    with pytest.raises(UserError, match="record of a foreign 'hydra' run"):
        read_record(path)


def test_nan_cannot_be_hashed() -> None:
    with pytest.raises(ValueError):
        foreign_config_hash("plain", {"lr": float("nan")}, {}, None, ())
