"""Gates that cannot pass on nothing: ``check --records`` and ``status`` count every run.

``check --records`` refuses (exit 2, one line) a path that is not a records dir, and fails
(exit 1, the run named) where a run cannot be read, has lost its status.json or was
deleted. ``status`` shows every planned run, missing, unreadable and deleted ones as states
of their own, verifies a done run's evaluation (eval.json and eval.mcap), and exits 0 only
when every run is done and verified (1: a run needs a user; 3: runs are under way).
Readers write nothing: each case checks the tree is unchanged.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from ablate.run.progress import RunProgress, SweepProgress, render_table, summary_line
from tests.helpers import REPO
from tests.integrity.helpers import fabricated_records, run_cli, tree

pytestmark = pytest.mark.timeout(120)

SWEEP = "critic_only"


@pytest.fixture(scope="module")
def fabricated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return fabricated_records(tmp_path_factory.mktemp("gates") / "records")


@pytest.fixture
def records(fabricated: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "records"
    shutil.copytree(fabricated, copy, symlinks=True)
    (tmp_path / "no-sweeps").mkdir()
    return copy


def _runs(records: Path) -> list[Path]:
    return sorted(p for p in (records / SWEEP).iterdir() if p.is_dir())


def _check(records: Path, sweeps_dir: Path | None = None) -> list[str]:
    """``check`` of the records alone: the sweeps dir beside them holds no lock."""
    sweeps_dir = sweeps_dir or records.parent / "no-sweeps"
    return ["check", "--sweeps-dir", str(sweeps_dir), "--records", str(records)]


def _status_json(records: Path) -> tuple[int, dict]:
    code, out, err = run_cli(["status", SWEEP, "--records", str(records), "--json"])
    assert err == "", err
    return code, json.loads(out)


def _refused(args: list[str], root: Path, message: str) -> None:
    before = tree(root)
    code, out, err = run_cli(args)
    assert code == 2, f"exit {code}\nstdout: {out}\nstderr: {err}"
    assert err == f"ablate: error: {message}\n"
    assert tree(root) == before


def _corrupt(path: Path) -> None:
    """One byte of ``path`` changed, its size kept."""
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


# --------------------------------------------------------------------------- check --records


def test_check_refuses_records_that_do_not_exist(tmp_path: Path) -> None:
    (tmp_path / "no-sweeps").mkdir()
    gone = tmp_path / "nowhere"
    _refused(
        _check(gone),
        tmp_path,
        f"--records: {gone}: no such folder; give the records dir that `ablate launch` or "
        "`ablate plan --records` wrote",
    )


def test_check_refuses_records_that_are_a_file(tmp_path: Path) -> None:
    (tmp_path / "no-sweeps").mkdir()
    file = tmp_path / "records.json"
    file.write_text("{}")
    _refused(
        _check(file),
        tmp_path,
        f"--records: {file}: is a file, not a records dir; give the records dir that "
        "`ablate launch` or `ablate plan --records` wrote",
    )


def test_check_refuses_a_folder_that_holds_no_run(tmp_path: Path) -> None:
    (tmp_path / "no-sweeps").mkdir()
    empty = tmp_path / "records"
    (empty / "some-sweep").mkdir(parents=True)
    _refused(
        _check(empty),
        tmp_path,
        f"--records: {empty}: holds no run directory (<records>/<sweep>/<run>/record.json); "
        "give the records dir that `ablate launch` or `ablate plan --records` wrote",
    )


def test_check_says_which_folder_to_give_for_a_sweep_folder(records: Path) -> None:
    _refused(
        _check(records / SWEEP, records.parent / "no-sweeps"),
        records.parent,
        f"--records: {records / SWEEP}: is one sweep's folder; give the records dir above it, "
        f"{records}",
    )


def test_check_passes_every_run_of_a_verified_records_dir(records: Path) -> None:
    code, out, _ = run_cli(_check(records))
    assert code == 0, out
    assert out.splitlines()[-1] == (
        f"ok: 0/0 locked runs match (0 sweeps); 6/6 run directories verify under {records}"
    )


def test_check_fails_on_a_fifo_planted_as_status_json(records: Path) -> None:
    run = _runs(records)[0]
    (run / "status.json").unlink()
    os.mkfifo(run / "status.json")
    before = tree(records.parent)
    code, out, _ = run_cli(_check(records))
    assert code == 1, out
    assert (
        f"bad run: {run}/status.json: is a FIFO (named pipe); a status.json is a regular file"
        in (out.splitlines())
    )
    assert out.splitlines()[-1].endswith(f"5/6 run directories verify under {records}")
    assert tree(records.parent) == before


def test_check_fails_on_a_run_that_lost_its_status(records: Path) -> None:
    run = _runs(records)[0]
    (run / "status.json").unlink()
    before = tree(records.parent)
    code, out, _ = run_cli(_check(records))
    assert code == 1, out
    assert f"bad run: {run}/status.json: is missing" in out.splitlines()
    assert tree(records.parent) == before


def test_check_fails_on_a_run_its_journal_names_but_that_is_gone(records: Path) -> None:
    run = _runs(records)[0]
    _journal(records, [p.name for p in _runs(records)])
    shutil.rmtree(run)
    before = tree(records.parent)
    code, out, _ = run_cli(_check(records))
    assert code == 1, out
    assert (
        f"bad run: {run}: is gone, though its sweep's journal names it as planned"
        in out.splitlines()
    )
    assert out.splitlines()[-1].endswith(f"5/6 run directories verify under {records}")
    assert tree(records.parent) == before


def test_check_fails_on_a_corrupt_eval_mcap(records: Path) -> None:
    run = _runs(records)[0]
    _corrupt(run / "eval.mcap")
    code, out, _ = run_cli(_check(records))
    assert code == 1, out
    assert f"bad run: {run}/eval.mcap: has sha256" in out


# --------------------------------------------------------------------------- status


def _journal(records: Path, run_ids: list[str]) -> None:
    """The journal's part that status reads: the run ids a launch planned."""
    path = records / SWEEP / "analysis_journal.json"
    path.write_text(json.dumps({"entries": [{"run_ids": sorted(run_ids)}]}))


def test_status_exits_0_only_when_every_run_is_done_and_verified(records: Path) -> None:
    code, shown = _status_json(records)
    assert code == 0
    assert (shown["total"], shown["done"], shown["evaluated"]) == (6, 6, 6)


def test_status_shows_and_counts_a_run_without_status_json(records: Path) -> None:
    run = _runs(records)[0]
    (run / "status.json").unlink()
    before = tree(records)
    code, shown = _status_json(records)
    assert code == 1
    assert (shown["total"], shown["done"], shown["missing"]) == (6, 5, 1)
    row = next(r for r in shown["runs"] if r["run_id"] == run.name)
    assert (row["state"], row["reason"]) == ("missing", f"{run}/status.json: is missing")
    code, out, err = run_cli(["status", SWEEP, "--records", str(records)])  # the table renders
    assert (code, err) == (1, "")
    assert "5/6 done, 1 missing" in out and f"missing {run.name}: " in out
    assert tree(records) == before


def test_status_counts_a_deleted_run_dir_the_journal_planned(records: Path) -> None:
    runs = _runs(records)
    _journal(records, [p.name for p in runs])
    shutil.rmtree(runs[2])
    before = tree(records)
    code, shown = _status_json(records)
    assert code == 1
    assert (shown["total"], shown["done"], shown["deleted"]) == (6, 5, 1)
    row = next(r for r in shown["runs"] if r["run_id"] == runs[2].name)
    assert row["state"] == "deleted" and row["reason"].startswith(f"{runs[2]}: is gone")
    code, out, _ = run_cli(["status", SWEEP, "--records", str(records)])
    assert code == 1 and "5/6 done, 1 deleted" in out
    assert tree(records) == before


def test_status_shows_a_fifo_status_json_as_unreadable_at_once(records: Path) -> None:
    run = _runs(records)[1]
    (run / "status.json").unlink()
    os.mkfifo(run / "status.json")
    before = tree(records)
    code, shown = _status_json(records)
    assert code == 1
    assert (shown["total"], shown["unreadable"]) == (6, 1)
    row = next(r for r in shown["runs"] if r["run_id"] == run.name)
    assert row["state"] == "unreadable"
    assert (
        row["reason"]
        == f"{run}/status.json: is a FIFO (named pipe); a status.json is a regular file"
    )
    assert tree(records) == before


def test_status_shows_a_fifo_record_json_as_unreadable(records: Path) -> None:
    run = _runs(records)[1]
    (run / "record.json").unlink()
    os.mkfifo(run / "record.json")
    code, shown = _status_json(records)
    assert code == 1
    row = next(r for r in shown["runs"] if r["run_id"] == run.name)
    assert row["state"] == "unreadable"
    assert (
        row["reason"]
        == f"{run}/record.json: is a FIFO (named pipe); a record.json is a regular file"
    )


def test_status_says_a_done_run_with_a_corrupt_eval_mcap_needs_a_user(records: Path) -> None:
    run = _runs(records)[0]
    _corrupt(run / "eval.mcap")
    before = tree(records)
    code, shown = _status_json(records)
    assert code == 1
    assert (shown["done"], shown["evaluated"], shown["eval_corrupt"]) == (6, 5, 1)
    row = next(r for r in shown["runs"] if r["run_id"] == run.name)
    assert row["eval"] == "corrupt"
    assert row["eval_reason"].startswith(f"{run}/eval.mcap: has sha256")
    code, out, _ = run_cli(["status", SWEEP, "--records", str(records)])
    assert code == 1 and "1 with a corrupt eval" in out and f"eval corrupt {run.name}: " in out
    assert tree(records) == before


def test_status_exits_3_while_runs_are_under_way(records: Path) -> None:
    run = _runs(records)[0]
    status = json.loads((run / "status.json").read_text())
    planned = {k: status[k] for k in ("iterations",)} | {"state": "planned", "iteration": 0}
    (run / "status.json").write_text(json.dumps(planned))
    code, shown = _status_json(records)
    assert code == 3
    assert (shown["planned"], shown["done"]) == (1, 5)


def test_a_state_status_does_not_know_is_shown_counted_and_needs_a_user() -> None:
    def row(run_id: str, state: str) -> RunProgress:
        return RunProgress(run_id, state, 0, 3, None, None, 0, None, "why [red]not[/]", None)

    progress = SweepProgress("s", (row("a", "done"), row("b[/]", "[bold]exotic")), 0.0)
    assert progress.exit_code == 1
    counted = progress.to_json()
    assert (counted["total"], counted["done"], counted["[bold]exotic"]) == (2, 1, 1)
    assert summary_line(progress) == "1/2 done, 1 [bold]exotic"
    from rich.console import Console

    console = Console(record=True, width=120)
    console.print(render_table(progress))  # text as it is: no markup is read from a state
    shown = console.export_text()
    assert "[bold]exotic b[/]: why [red]not[/]" in shown


# --------------------------------------------------------------------------- permissions

#: root reads every file; without these two capabilities it is refused as a user is
WITHOUT_OVERRIDE = ["setpriv", "--bounding-set=-dac_override,-dac_read_search"]


def _as_a_user(*args: str) -> subprocess.CompletedProcess[str]:
    """``python -m ablate ARGS`` with a user's file access (root's reading override dropped)."""
    prefix: list[str] = []
    if os.geteuid() == 0:
        if shutil.which("setpriv") is None:
            pytest.skip("root reads every file, and setpriv (util-linux) is not here to drop that")
        prefix = WITHOUT_OVERRIDE
    return subprocess.run(
        [*prefix, sys.executable, "-m", "ablate", *args],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture
def forbidden(records: Path) -> Iterator[Path]:
    """A run dir of ``records`` its reader may neither list nor enter (mode 000)."""
    run = _runs(records)[0]
    os.chmod(run, 0)
    yield run
    os.chmod(run, 0o755)


def test_check_fails_on_a_run_dir_it_cannot_read(records: Path, forbidden: Path) -> None:
    before = tree(records.parent)
    result = _as_a_user(*_check(records))
    assert result.returncode == 1, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    assert (
        f"bad run: {forbidden}: cannot be read: permission denied; ablate needs read access to it"
        in lines
    )
    assert lines[-1].endswith(f"5/6 run directories verify under {records}")
    assert tree(records.parent) == before


def test_status_shows_a_run_dir_it_cannot_read_as_unreadable(
    records: Path, forbidden: Path
) -> None:
    before = tree(records.parent)
    result = _as_a_user("status", SWEEP, "--records", str(records), "--json")
    assert result.returncode == 1, result.stderr
    shown = json.loads(result.stdout)
    assert (shown["total"], shown["done"], shown["unreadable"]) == (6, 5, 1)
    row = next(r for r in shown["runs"] if r["run_id"] == forbidden.name)
    assert row["state"] == "unreadable"
    assert row["reason"] == (
        f"{forbidden}: cannot be read: permission denied; ablate needs read access to it"
    )
    assert tree(records.parent) == before


# --------------------------------------------------------------------------- a real launch


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_status_of_a_launched_sweep_file_counts_a_deleted_run(reference, tmp_path: Path) -> None:
    """The issue's case on a real launch: one run dir removed, `status SWEEP.yaml` said all done."""
    from tests.helpers import ablate
    from tests.run.helpers import SWEEP as SWEEP_FILE
    from tests.run.helpers import run_dirs

    records = tmp_path / "records"
    shutil.copytree(reference[0], records)
    victim = sorted(run_dirs(records).values())[0]
    shutil.rmtree(victim)
    before = tree(records)
    result = ablate("status", SWEEP_FILE, "--records", records, "--json")
    assert result.returncode == 1, result.stderr
    shown = json.loads(result.stdout)
    # the parent stage and the 2 runs the launch planned, one of them gone
    assert (shown["total"], shown["done"], shown["deleted"]) == (3, 2, 1)
    assert {r["run_id"]: r["state"] for r in shown["runs"]}[victim.name] == "deleted"
    table = ablate("status", SWEEP_FILE, "--records", records)
    assert table.returncode == 1 and "2/3 done, 1 deleted" in table.stdout
    checked = ablate("check", "--sweeps-dir", tmp_path / "none", "--records", records)
    assert checked.returncode == 2  # no such sweeps dir: the gate refuses to check nothing
    (tmp_path / "none").mkdir()
    checked = ablate("check", "--sweeps-dir", tmp_path / "none", "--records", records)
    assert checked.returncode == 1, checked.stdout + checked.stderr
    assert checked.stdout.splitlines()[-1].endswith(f"2/3 run directories verify under {records}")
    assert tree(records) == before
