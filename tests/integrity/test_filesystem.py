"""The filesystem refusing: one line, the right exit code, nothing half-written.

Every case runs the real CLI against a real filesystem that refuses (tests/integrity/mounts.py):
a full tmpfs (ENOSPC), the same remounted read-only (EROFS), a child without root's
permission bypass (EACCES), ``--records`` naming a file (ENOTDIR). Each asserts the exit code
(1: the environment refused; 2: the path given is the wrong kind), the one ``ablate: error:``
line naming the path (no traceback) and the tree as it was before the command, byte for
byte, mtimes and modes included.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import FIXED_CRITIC_ONLY, ablate
from tests.integrity.mounts import (
    ablate_without_dac,
    assert_one_line_error,
    fill,
    mount_tmpfs,
    remount_read_only,
    tree,
)
from tests.report.helpers import SWEEP, make_run, run_path

#: the sweep file these reports apply: critic_only as a fixed design (the shipped one is
#: sequential, reported from the looks its launch journalled; these runs are fabricated)
FIXED_SWEEP = str(FIXED_CRITIC_ONLY)

ARM_VALUES = {"unified": [0.2, 0.3, 0.25, 0.3], "per_branch": [0.5, 0.6, 0.55, 0.62]}
NO_SPACE = "No space left on device"
READ_ONLY = "Read-only file system"


def _fabricated_sweep(records: Path) -> Path:
    """A done, evaluated 4-seed sweep of real records (fabricated checkpoints): what report reads."""
    for arm, values in ARM_VALUES.items():
        for seed, v in enumerate(values):
            make_run(records, arm, seed, standing={"validated_reach_rate": v})
    return records


@pytest.fixture
def tmpfs(tmp_path: Path, request: pytest.FixtureRequest):
    """``tmpfs(name, size)``: a fresh tmpfs under tmp_path, unmounted when the test ends."""
    return lambda name="fs", size="32m": mount_tmpfs(tmp_path / name, size, request)


# --------------------------------------------------------------------------- the report, as a set


@pytest.mark.slow
def test_a_full_disk_during_report_leaves_the_old_report_whole(tmpfs) -> None:
    records = _fabricated_sweep(tmpfs())
    first = ablate("report", FIXED_SWEEP, "--records", records)
    assert first.returncode == 0, first.stderr
    old = json.loads((records / SWEEP / "report" / "report.json").read_text())
    filler = fill(records, leave=64 * 1024)  # the report set (~800 KB) does not fit
    before = tree(records)

    # another confirmatory family: a different report, which must be written
    metric = ["--metric", "standing.position_only_rate"]
    full = ablate("report", FIXED_SWEEP, "--records", records, *metric)
    line = assert_one_line_error(full, 1, str(records / SWEEP / "report"), NO_SPACE, "free space")
    assert tree(records) == before, "a failed report changed the tree"
    print(f"report on a full disk: exit 1, {line}")

    filler.unlink()
    again = ablate("report", FIXED_SWEEP, "--records", records, *metric)
    assert again.returncode == 0, again.stderr
    new = json.loads((records / SWEEP / "report" / "report.json").read_text())
    chosen = "the confirmatory family was chosen with --metric, not pre-registered"
    assert chosen in new["exploratory_why"] and chosen not in old["exploratory_why"]
    md = (records / SWEEP / "report" / "report.md").read_text()
    assert chosen in md  # the .md of the same set as the .json
    assert sorted(p.name for p in (records / SWEEP).iterdir() if p.name.startswith(".")) == []


@pytest.mark.slow
def test_a_read_only_records_dir_reports_an_already_reported_sweep(tmpfs) -> None:
    """A report equal to the one on disk needs no write; one that differs says why it cannot."""
    records = _fabricated_sweep(tmpfs())
    assert ablate("report", FIXED_SWEEP, "--records", records).returncode == 0
    remount_read_only(records)
    before = tree(records)
    same = ablate("report", FIXED_SWEEP, "--records", records)
    assert same.returncode == 0, same.stderr
    assert "Traceback" not in same.stderr
    other = ablate("report", FIXED_SWEEP, "--records", records, "--metric", "standing.timeout_rate")
    assert_one_line_error(other, 1, str(records / SWEEP / "report"), READ_ONLY, "read-write")
    assert tree(records) == before


# --------------------------------------------------------------------------- read-only records dir


@pytest.mark.slow
def test_a_read_only_records_dir_serves_every_read_only_command(tmpfs, tmp_path: Path) -> None:
    records = _fabricated_sweep(tmpfs())
    remount_read_only(records)
    before = tree(records)
    unified, per_branch = run_path(records, "unified", 0), run_path(records, "per_branch", 0)
    empty = tmp_path / "no-sweeps"
    empty.mkdir()
    for args, code in [
        (["status", SWEEP, "--records", records], 0),
        (["status", SWEEP, "--records", records, "--json"], 0),
        (["show", unified], 0),
        (["diff", unified, per_branch], 0),
        (["check", "--sweeps-dir", empty, "--records", records], 0),
    ]:
        result = ablate(*args)
        assert "Traceback" not in result.stderr, (args, result.stderr[-2000:])
        assert result.returncode == code, (args, result.stdout[-2000:], result.stderr[-2000:])
    assert tree(records) == before


@pytest.mark.slow
def test_eval_on_a_read_only_records_dir_refuses_before_evaluating(tmpfs) -> None:
    records = _fabricated_sweep(tmpfs())
    remount_read_only(records)
    before = tree(records)
    run = run_path(records, "unified", 0)
    result = ablate("eval", run)
    assert_one_line_error(result, 1, str(run), READ_ONLY, "eval.json")
    assert tree(records) == before


def test_export_on_a_read_only_records_dir_says_where_else(tmpfs, tmp_path: Path) -> None:
    records = _fabricated_sweep(tmpfs())
    remount_read_only(records)
    before = tree(records)
    refused = ablate("export", "csv", SWEEP, "--records", records)
    assert_one_line_error(refused, 1, str(records / SWEEP / "telemetry.csv"), READ_ONLY)
    elsewhere = ablate("export", "csv", SWEEP, "--records", records, "--out", tmp_path / "t.csv")
    assert elsewhere.returncode == 0, elsewhere.stderr
    assert (tmp_path / "t.csv").stat().st_size > 0
    assert tree(records) == before


def test_train_on_a_read_only_records_dir(tmpfs) -> None:
    records = _fabricated_sweep(tmpfs())
    remount_read_only(records)
    before = tree(records)
    run = run_path(records, "unified", 0)
    result = ablate("train", run, "--force")
    assert_one_line_error(result, 1, str(run), READ_ONLY)
    assert tree(records) == before


# --------------------------------------------------------------------------- permissions


@pytest.mark.slow
def test_a_run_dir_without_read_permission(tmp_path: Path) -> None:
    records = _fabricated_sweep(tmp_path / "records")
    run = run_path(records, "unified", 0)
    run.chmod(0o000)
    try:
        before = tree(records)
        for args in (["show", run], ["report", FIXED_SWEEP, "--records", records]):
            result = ablate_without_dac(*args)
            if result.returncode == 0:
                pytest.skip("permission bits do not bind this process (no capabilities to drop)")
            assert_one_line_error(result, 1, str(run), "Permission denied", "chmod")
        assert tree(records) == before
    finally:
        run.chmod(0o755)


@pytest.mark.slow
def test_a_records_dir_without_write_permission(tmp_path: Path) -> None:
    records = _fabricated_sweep(tmp_path / "records")
    sweep_dir = records / SWEEP
    sweep_dir.chmod(0o555)
    try:
        before = tree(records)
        result = ablate_without_dac("report", FIXED_SWEEP, "--records", records)
        if result.returncode == 0:
            pytest.skip("permission bits do not bind this process (no capabilities to drop)")
        assert_one_line_error(result, 1, str(sweep_dir), "Permission denied")
        assert tree(records) == before
    finally:
        sweep_dir.chmod(0o755)


# --------------------------------------------------------------------------- launch


@pytest.mark.slow
def test_records_naming_a_file_is_a_bad_argument(tmp_path: Path, g1_mjcf: Path) -> None:
    a_file = tmp_path / "records.txt"
    a_file.write_text("not a folder\n")
    before = tree(tmp_path)
    sweep = FIXED_CRITIC_ONLY  # launched with --seeds: the fixed design
    for command in ("launch", "plan"):
        extra = ["--allow-dirty"] if command == "launch" else []
        result = ablate(
            command, sweep, "--budget", "smoke", "--seeds", "1", "--records", a_file, *extra
        )
        assert_one_line_error(result, 2, str(a_file), "Not a directory", "give a directory")
    assert tree(tmp_path) == before


@pytest.mark.slow
def test_launch_of_unfinished_runs_on_a_read_only_records_dir(tmpfs, g1_mjcf) -> None:
    records = tmpfs()
    sweep = [FIXED_CRITIC_ONLY, "--budget", "smoke", "--seeds", "1"]
    assert ablate("plan", *sweep, "--records", records, "--no-estimate").returncode == 0
    remount_read_only(records)
    before = tree(records)
    result = ablate("launch", *sweep, "--records", records, "--allow-dirty")
    assert_one_line_error(result, 1, str(records / "critic_only"), READ_ONLY, "read-write")
    assert tree(records) == before


@pytest.mark.slow
def test_a_full_disk_while_records_are_first_written(tmpfs, g1_mjcf: Path) -> None:
    records = tmpfs(size="40k")  # room for a few records, not for 7 runs' and the journal
    before = tree(records)
    result = ablate(
        "launch", FIXED_CRITIC_ONLY, "--budget", "smoke", "--seeds", "3",
        "--records", records, "--allow-dirty", "--json",
    )  # fmt: skip
    assert_one_line_error(result, 1, str(records), NO_SPACE)
    assert tree(records) == before, "the launch left part of its records behind"
    planned = ablate(
        "plan", FIXED_CRITIC_ONLY, "--budget", "smoke", "--seeds", "3",
        "--records", records, "--no-estimate",
    )  # fmt: skip
    assert_one_line_error(planned, 1, str(records), NO_SPACE)
    assert tree(records) == before, "the plan left part of its records behind"


@pytest.mark.slow
def test_a_full_disk_mid_training_fails_the_run_with_the_reason(reference, tmpfs) -> None:
    """The records fit, the parent's checkpoint does not: it fails, saying so, and the children
    wait; with room again, ``--retry-failed`` ends every run done, bit-identical."""
    from tests.run.helpers import SMOKE, assert_same_training, launch_json, run_dirs, status
    from tests.run.helpers import SWEEP as SMOKE_SWEEP

    records = tmpfs(size="600k")
    args = ["launch", SMOKE_SWEEP, *SMOKE, "--records", records, "--allow-dirty", "--workers", "1"]
    cut = ablate(*args, "--json")
    assert cut.returncode == 1 and "Traceback" not in cut.stderr, cut.stderr[-3000:]
    (parent,) = (records / "_parents").iterdir()
    reason = status(parent)["reason"]
    assert status(parent)["state"] == "failed" and NO_SPACE in reason and "free space" in reason
    assert "blocked" in {r["result"] for r in launch_json(cut)["runs"]}
    subprocess.run(["mount", "-o", "remount,size=64m", str(records)], check=True)
    again = ablate(*args, "--retry-failed", "--json")
    assert again.returncode == 0, again.stderr[-3000:]
    assert launch_json(again)["done"] == 3
    for run_id, run in run_dirs(records).items():
        assert_same_training(run, run_dirs(reference[0])[run_id])


@pytest.mark.slow
def test_launch_with_every_run_done_writes_nothing(reference, tmpfs) -> None:
    from tests.run.helpers import SMOKE
    from tests.run.helpers import SWEEP as SMOKE_SWEEP

    records = tmpfs()
    shutil.copytree(reference[0], records, dirs_exist_ok=True, symlinks=True)
    remount_read_only(records)
    before = tree(records)
    result = ablate("launch", SMOKE_SWEEP, *SMOKE, "--records", records, "--allow-dirty", "--json")
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads(result.stdout)
    assert summary["done"] == summary["total"] == 3 and summary["ran"] == 0
    assert tree(records) == before


@pytest.mark.slow
def test_a_full_disk_during_eval_leaves_the_run_as_it_was(reference, tmpfs) -> None:
    from tests.run.helpers import run_dirs

    records = tmpfs()
    shutil.copytree(reference[0], records, dirs_exist_ok=True, symlinks=True)
    run = sorted(run_dirs(records).values())[0]
    fill(records, leave=256 * 1024)  # eval.mcap of one mode is ~0.8 MB
    before = tree(records)
    result = ablate("eval", run, "--mode", "standing")
    assert_one_line_error(result, 1, str(run / "eval.mcap"), NO_SPACE)
    assert tree(records) == before


# --------------------------------------------------------------------------- shared records dirs


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o002])
def test_files_and_dirs_honour_the_umask(tmp_path: Path, umask: int) -> None:
    from ablate.io import atomic_write_json, make_dirs, replace_dir, write_files

    previous = os.umask(umask)
    try:
        make_dirs(tmp_path / "a" / "b")
        atomic_write_json(tmp_path / "a" / "b" / "status.json", {"state": "planned"})
        write_files(tmp_path / "a", {"eval.mcap": b"x", "eval.json": b"{}"})
        replace_dir(tmp_path / "a" / "report", {"report.md": b"# r\n"}, what="the report")
    finally:
        os.umask(previous)
    for path, full in [
        ("a", 0o777),
        ("a/b", 0o777),
        ("a/b/status.json", 0o666),
        ("a/eval.mcap", 0o666),
        ("a/eval.json", 0o666),
        ("a/report", 0o777),
        ("a/report/report.md", 0o666),
    ]:
        mode = (tmp_path / path).stat().st_mode & 0o777
        assert mode == full & ~umask, (path, oct(mode), oct(umask))


@pytest.mark.slow
def test_a_launched_sweep_is_readable_by_the_team(reference) -> None:
    """Under the usual umask 022 every file a launch wrote is 0644 and every folder 0755."""
    records = reference[0]  # the folder itself is pytest's (0700); what is in it, ablate's
    for path in records.rglob("*"):
        mode = path.stat().st_mode & 0o777
        assert mode & 0o044 == 0o044, (str(path.relative_to(records)), oct(mode))


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_replace_dir_swaps_a_set_in_whole_and_leaves_an_equal_one_alone(
    tmp_path: Path, exchange: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Both ways of swapping: the atomic exchange, and the two renames a filesystem without it
    (NFS) gets."""
    import ablate.io
    from ablate.io import replace_dir

    if not exchange:
        monkeypatch.setattr(ablate.io, "_exchange", lambda a, b: False)

    target = tmp_path / "report"
    assert replace_dir(target, {"report.json": b"1", "report.md": b"one"}, what="the report")
    inode = target.stat().st_ino
    assert not replace_dir(target, {"report.json": b"1", "report.md": b"one"}, what="the report")
    assert target.stat().st_ino == inode  # untouched
    assert replace_dir(target, {"report.json": b"2", "figure.png": b"p"}, what="the report")
    assert sorted(p.name for p in target.iterdir()) == ["figure.png", "report.json"]
    assert (target / "report.json").read_bytes() == b"2"
    assert [p.name for p in tmp_path.iterdir()] == ["report"]  # no staging folder left


def test_a_fault_outside_any_boundary_is_still_one_line(tmp_path: Path) -> None:
    """main() turns an OSError no boundary named into the same one line (the last defence)."""
    probe = (
        "import sys; sys.argv = ['ablate', 'status']\n"
        "import ablate.cli as cli\n"
        "def boom(): open(sys.argv[0] + '/nowhere/x', 'w')\n"
        "cli.app = boom\n"
        "cli.main()\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])},
    )  # fmt: skip
    assert_one_line_error(result, 2, "ablate/nowhere/x", "`ablate status`", "No such file")
