"""``ablate launch <foreign sweep> --backend ray`` on a real local Ray instance (the Hydra app)."""

from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import pytest

from tests.helpers import ablate
from tests.trainers.helpers import sigkill_launch_when
from tests.trainers.test_launch_hydra import _env, _states, _sweep

pytest.importorskip("hydra")
pytest.importorskip("ray")

# the group of the other Ray tests: two local Ray instances at once compete for ports
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("ray")]


def _launch(sweep: Path, records: Path, *extra: str) -> dict:
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--workers", "2",
                  "--json", *extra, env=_env())  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads(done.stdout)


def _study(records: Path) -> tuple[dict[str, str], dict]:
    """run id -> config hash of the study, and metric -> arm -> (seed, value) of its report
    (the event files' names carry their writer's pid and clock: not compared)."""
    study = json.loads((records / "hy" / "study.json").read_text())
    report = ablate("report", "hy", "--records", records, "--json")
    assert report.returncode == 0, report.stderr
    values = {
        metric: {arm: [(r["seed"], r["value"]) for r in rows] for arm, rows in arms.items()}
        for metric, arms in json.loads(report.stdout)["values"].items()
    }
    return {r["run_id"]: r["config_hash"] for r in study["runs"]}, values


def test_a_ray_launch_gives_the_study_of_the_local_pool(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s")
    local = _launch(sweep, tmp_path / "local")
    ray = _launch(sweep, tmp_path / "ray", "--backend", "ray")
    assert set(ray["states"].values()) == {"done"} and len(ray["trained"]) == 4, ray
    hashes, values = _study(tmp_path / "ray")
    assert (hashes, values) == _study(tmp_path / "local")
    assert len(set(hashes.values())) == 4
    # each run trained once, in a Ray worker, not in the launcher
    states = _states(tmp_path / "ray", "hy")
    assert all(st["attempt"] == 1 for st in states.values())
    print(f"smoke sweep wall: local {local['wall_s']:.1f} s, ray {ray['wall_s']:.1f} s")
    # a relaunch through Ray trains nothing
    again = _launch(sweep, tmp_path / "ray", "--backend", "ray")
    assert again["trained"] == [] and set(again["states"].values()) == {"done"}


def test_sigkill_of_the_ray_driver_leaves_the_run_to_rerun(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s", seeds=1)
    # long enough that the kill lands while the first run trains in its Ray task
    sweep.write_text(sweep.read_text().replace("smoke: {steps: 6}", "smoke: {steps: 30000}"))
    records = tmp_path / "rec"
    args = ["launch", str(sweep), "--budget", "smoke", "--records", str(records),
            "--workers", "1", "--backend", "ray"]  # fmt: skip
    sigkill_launch_when(
        args,
        _env(),
        lambda: (
            (records / "hy").is_dir()
            and "running" in [s["state"] for s in _states(records, "hy").values()]
        ),
    )
    (victim,) = [rid for rid, s in _states(records, "hy").items() if s["state"] == "running"]
    from ablate.io import RunDir
    from ablate.run.journal import lock_is_held

    # Ray's processes share the driver's fate: the task's process goes, and its lock with it
    deadline = time.monotonic() + 60
    while lock_is_held(RunDir(records / "hy" / victim)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not lock_is_held(RunDir(records / "hy" / victim))
    again = _launch(sweep, records, "--backend", "ray")
    assert victim in again["trained"] and set(again["states"].values()) == {"done"}, again
    assert _states(records, "hy")[victim]["attempt"] == 2


def test_an_address_where_nothing_listens_is_refused_before_writing(tmp_path: Path) -> None:
    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    sweep = _sweep(tmp_path / "s")
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--backend", "ray",
                  "--address", f"127.0.0.1:{port}", env=_env())  # fmt: skip
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"ablate: error: --address 127.0.0.1:{port}: no Ray cluster answers"
    ), lines
    assert not records.exists()


def test_set_stays_refused_for_a_foreign_sweep_on_ray(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s")
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--backend", "ray", "--set", "a=1", "--records", records)
    assert done.returncode == 2 and "--set" in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and not records.exists()
