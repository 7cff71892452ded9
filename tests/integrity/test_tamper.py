"""Tamper each artifact and each record section: every reader refuses, naming the file.

On a fabricated, verified sweep (tests/report/conftest.py: real records, hashed artifacts,
sealed eval.json): ``check --records`` (the whole integrity chain), ``report`` and
``status`` each see the tamper. Then, on really trained runs: a 0-byte telemetry of a done
run is rerun by a plain launch to bit-identical bytes, and one corrupted record fails only
its own run (``--all-or-nothing``: the whole launch, nothing written).
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.report.load import read_sweep
from ablate.run.progress import run_progress
from ablate.rundir.binding import seal
from tests.integrity.helpers import fabricated_records, run_cli, tree


def _json(path: Path) -> dict:
    return json.loads(path.read_text())


def _write(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2, sort_keys=True))


def _reseal(run: Path, **changes: object) -> None:
    data = {k: v for k, v in _json(run / "eval.json").items() if k != "content_sha256"}
    _write(run / "eval.json", seal(data | changes))


def _edit_sealed(run: Path, drop: str) -> None:
    """eval.json without ``drop``, resealed: a binding removed by someone who knows the seal."""
    data = {k: v for k, v in _json(run / "eval.json").items() if k not in ("content_sha256", drop)}
    _write(run / "eval.json", seal(data))


def _flip_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 1
    path.write_bytes(bytes(data))


def _swap_run_sections(a: Path, b: Path) -> None:
    ra, rb = _json(a / "record.json"), _json(b / "record.json")
    ra["run"], rb["run"] = rb["run"], ra["run"]
    _write(a / "record.json", ra)
    _write(b / "record.json", rb)


def _edit(path: Path, fn: Callable[[dict], None]) -> None:
    data = _json(path)
    fn(data)
    _write(path, data)


# (name, tamper(run, other), message fragment, whether status shows the run corrupt)
TAMPERS: list[tuple[str, Callable[[Path, Path], None], str, bool]] = [
    ("telemetry emptied", lambda r, o: (r / "telemetry.mcap").write_bytes(b""),
     "telemetry.mcap: sha256", True),
    ("final checkpoint flipped", lambda r, o: _flip_byte(r / "checkpoints" / "final.safetensors"),
     "final.safetensors: sha256", True),
    ("final checkpoint removed", lambda r, o: (r / "checkpoints" / "final.safetensors").unlink(),
     "final.safetensors: is missing", True),
    ("done without a manifest", lambda r, o: _edit(r / "status.json", lambda d: d.pop("artifacts")),
     "says done but holds no artifact manifest", True),
    ("status bound to another record", lambda r, o: _edit(
        r / "status.json", lambda d: d.update(config_hash="0" * 64)), "config_hash: is 000000000000", True),
    ("record config edited", lambda r, o: _edit(
        r / "record.json", lambda d: d["config"]["ppo"].update(gamma=0.9)), "config_hash: does not match", True),
    ("arm label swapped", lambda r, o: _edit(
        r / "record.json", lambda d: d["run"]["varied"].update(value=_json(o / "record.json")["run"]["varied"]["value"])),
     "run.varied.value: is", True),
    ("run sections swapped between runs", lambda r, o: _swap_run_sections(r, o), "run.varied.value", True),
    ("run id edited", lambda r, o: _edit(r / "record.json", lambda d: d["run"].update(run_id=d["run"]["run_id"] + "x")),
     "run.run_id: is", True),
    ("record provenance edited", lambda r, o: _edit(
        r / "record.json", lambda d: d["provenance"].update(host="elsewhere")),
     "recorded when the run finished: its provenance or run section was edited", True),
    ("record copied from another run", lambda r, o: shutil.copy(o / "record.json", r / "record.json"),
     "record.json: run.run_id: is", True),
    ("eval metric hand-edited", lambda r, o: _edit(r / "eval.json", lambda d: d["standing"].update(validated_reach_rate=0.99)),
     "eval.json: content_sha256: does not match", False),
    ("eval copied from another run", lambda r, o: shutil.copy(o / "eval.json", r / "eval.json"),
     "eval.json: run_id: is", False),
    ("eval of another checkpoint", lambda r, o: _reseal(r, checkpoint_sha256="ab" * 32),
     "eval.json: checkpoint_sha256: is", False),
    ("eval of another config", lambda r, o: _reseal(r, config_hash="cd" * 32), "eval.json: config_hash: is", False),
    ("eval under another protocol", lambda r, o: _reseal(r, protocol_hash="ef" * 32), "eval.json: protocol_hash: is", False),
    ("eval naming another run", lambda r, o: _reseal(r, run_id="critic_only-x-s0-00000000"), "eval.json: run_id: is", False),
    ("eval log replaced", lambda r, o: shutil.copy(o / "eval.mcap", r / "eval.mcap"), "eval.mcap: has sha256", False),
    ("eval log removed", lambda r, o: (r / "eval.mcap").unlink(), "eval.mcap: is missing", False),
    ("eval unbound from its log", lambda r, o: _edit_sealed(r, "eval_mcap_sha256"),
     "eval.json: eval_mcap_sha256: is missing", False),
]  # fmt: skip


@pytest.fixture(scope="module")
def fabricated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return fabricated_records(tmp_path_factory.mktemp("fabricated") / "records")


@pytest.mark.parametrize("name,tamper,needle,shows_corrupt", TAMPERS, ids=[t[0] for t in TAMPERS])
def test_every_reader_refuses_a_tamper(
    name: str, tamper: Callable[[Path, Path], None], needle: str, shows_corrupt: bool,
    fabricated: Path, tmp_path: Path,
) -> None:  # fmt: skip
    records = tmp_path / "records"
    shutil.copytree(fabricated, records)
    runs = sorted(p for p in (records / "critic_only").iterdir() if p.is_dir())
    run = next(p for p in runs if "-unified-" in p.name)
    other = next(p for p in runs if "-per_branch-" in p.name)
    assert read_sweep(records, "critic_only").runs  # verified before the tamper
    tamper(run, other)
    before = tree(records)
    code, out, _ = run_cli(["check", "--sweeps-dir", str(tmp_path), "--records", str(records)])
    assert code == 1 and needle in out, out
    with pytest.raises(UserError) as refused:
        read_sweep(records, "critic_only")
    assert needle in str(refused.value) and "\n" not in str(refused.value)
    state = run_progress(RunDir(run)).state
    assert (state == "corrupt") == shows_corrupt, state
    assert tree(records) == before  # readers write nothing


@pytest.mark.slow
def test_a_done_run_with_empty_telemetry_is_rerun_by_a_plain_launch(
    reference, tmp_path: Path
) -> None:
    """The issue's data loss: a done run whose telemetry is 0 bytes is not done; launch reruns it."""
    from tests.run.helpers import assert_same_training, launch_json, launch_smoke, run_dirs

    records = tmp_path / "records"
    shutil.copytree(reference[0], records)
    victim, other = sorted(run_dirs(records).values())
    (victim / "telemetry.mcap").write_bytes(b"")
    code, out, _ = run_cli(["status", "critic_only", "--records", str(records), "--json"])
    # the sweep's runs (the parent stage's row, _parents/<id>, is done and stays so)
    rows = [r for r in json.loads(out)["runs"] if not r["run_id"].startswith("_parents/")]
    states = {r["run_id"]: r["state"] for r in rows}
    assert states == {victim.name: "corrupt", other.name: "done"}
    assert code == 1  # a corrupt run needs a relaunch: status says so in its exit code too
    other_before = tree(other)
    result = launch_smoke(records, "--workers", "1", "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    rows = [r for r in launch_json(result)["runs"] if not r["run_id"].startswith("_parents/")]
    results = {r["run_id"]: r["result"] for r in rows}
    assert results == {victim.name: "done", other.name: "already_done"}
    assert tree(other) == other_before
    reference_runs = run_dirs(reference[0])
    assert_same_training(victim, reference_runs[victim.name])
    assert (victim / "telemetry.mcap").read_bytes()[:8] == (
        reference_runs[victim.name] / "telemetry.mcap"
    ).read_bytes()[:8]


@pytest.mark.slow
def test_one_corrupted_record_fails_its_own_run_not_the_sweep(reference, tmp_path: Path) -> None:
    from tests.run.helpers import launch_json, launch_smoke, run_dirs

    records = tmp_path / "records"
    shutil.copytree(reference[0], records)
    bad, good = sorted(run_dirs(records).values())
    _edit(bad / "record.json", lambda d: d["config"]["ppo"].update(gamma=0.5))
    (good / "status.json").unlink()  # so that the good run has something to do
    for p in list(good.iterdir()):
        if p.name not in ("record.json",):
            shutil.rmtree(p) if p.is_dir() else p.unlink()
    bad_before = tree(bad)
    strict = launch_smoke(records, "--workers", "1", "--all-or-nothing")
    assert strict.returncode == 2 and "--all-or-nothing: nothing was launched" in strict.stderr
    assert strict.stderr.count("\n") == 1 and "config_hash: does not match" in strict.stderr
    assert sorted(p.name for p in good.iterdir()) == ["record.json"]
    result = launch_smoke(records, "--workers", "1", "--json")
    assert result.returncode == 1, result.stdout + result.stderr
    runs = {r["run_id"]: r for r in launch_json(result)["runs"]}
    assert runs[good.name]["state"] == "done"
    assert runs[bad.name]["state"] == "corrupt" and runs[bad.name]["result"] == "refused"
    assert runs[bad.name]["reason"].startswith(f"{bad / 'record.json'}: config_hash")
    assert tree(bad) == bad_before  # nothing of the refused run was written


def test_a_done_run_named_relative_to_where_one_stands_verifies(
    fabricated: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from ablate.rundir.verify import verify_done

    # `cd records/<sweep>; ablate eval <run_id>` or `cd <run>; ablate eval .`: the path has
    # no parent of its own, and the record's sweep and run id are still checked
    records = tmp_path / "records"
    shutil.copytree(fabricated, records)
    run = next(p for p in sorted((records / "critic_only").iterdir()) if p.is_dir())
    monkeypatch.chdir(run.parent)
    assert verify_done(RunDir(Path(run.name))).ok
    monkeypatch.chdir(run)
    assert verify_done(RunDir(Path("."))).ok
    moved = records / "elsewhere" / run.name  # under another sweep's name: still refused
    shutil.copytree(run, moved)
    monkeypatch.chdir(moved.parent)
    verdict = verify_done(RunDir(Path(run.name)))
    assert not verdict.ok and "but the run lies under 'elsewhere'" in str(verdict.problem)
