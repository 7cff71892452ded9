"""RunStatus: status.json read as a typed value; writing it keeps the file's own mapping."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from ablate.io import BrokenFile, RunDir, RunStatus, UnreadableFile


def test_status_reads_typed_and_writes_the_same_mapping(tmp_path: Path) -> None:
    run = RunDir(tmp_path)
    assert run.read_status() is None and run.read_state() is None
    assert run.read_status_lenient() == RunStatus(state=None)
    run.write_status("planned", iteration=0, iterations=3, reason=None, parent="_parents/p")
    on_disk = json.loads(run.status.read_text())
    assert set(on_disk) == {"state", "iteration", "iterations", "reason", "parent", "updated_unix"}
    on_disk["kept"] = {"by": "another tool"}  # a key ablate does not read survives a rewrite
    run.status.write_text(json.dumps(on_disk))
    run.write_status("running", iteration=1, fps=12.5)
    status = run.read_status()
    assert status is not None and (status.state, status.iteration, status.iterations) == (
        "running",
        1,
        3,
    )
    assert (status.fps, status.parent, status.reason) == (12.5, "_parents/p", None)
    assert json.loads(run.status.read_text())["kept"] == {"by": "another tool"}
    with pytest.raises(TypeError, match="not RunStatus fields: itteration"):
        run.write_status("running", itteration=2)


@pytest.mark.parametrize(
    ("content", "field"),
    [('{"state": "finished"}', "state"), ('{"pid": "12"}', "pid"), ('{"host": 3}', "host")],
)
def test_a_status_of_the_wrong_shape_is_a_broken_file(
    tmp_path: Path, content: str, field: str
) -> None:
    run = RunDir(tmp_path)
    run.status.write_text(content)
    with pytest.raises(BrokenFile) as exc:
        run.read_status()
    assert exc.value.field == field
    assert run.read_status_lenient().state is None  # to be rewritten


@pytest.mark.timeout(30)
def test_a_fifo_in_place_of_status_json_is_unreadable_and_written_afresh(tmp_path: Path) -> None:
    run = RunDir(tmp_path / "sweep" / "run")
    run.path.mkdir(parents=True)
    os.mkfifo(run.status)
    with pytest.raises(UnreadableFile) as exc:
        run.read_status()  # at once: a FIFO is never opened blocking
    assert (
        str(exc.value) == f"{run.status}: is a FIFO (named pipe); a status.json is a regular file"
    )
    assert run.read_status_lenient().state is None
    run.write_status("planned", iteration=0)  # replaced atomically, never read
    assert run.read_status() == RunStatus(
        state="planned", iteration=0, updated_unix=run.read_status().updated_unix
    )
