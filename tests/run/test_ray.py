"""``ablate launch --backend ray`` end to end on a real local Ray instance."""

from __future__ import annotations

from pathlib import Path

from tests.run.helpers import assert_same_training, launch_json, launch_smoke, run_dirs, status


def test_ray_backend_runs_the_smoke_sweep_bit_identical_to_local(reference, tmp_path: Path) -> None:
    records = tmp_path / "records"
    result = launch_smoke(records, "--backend", "ray", "--workers", "2", "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    summary = launch_json(result)
    assert (summary["backend"], summary["total"], summary["done"], summary["ran"]) == (
        "ray",
        3,
        3,
        3,
    )  # the parent stage and its two runs
    local = run_dirs(reference[0])
    for run_id, run in run_dirs(records).items():
        assert status(run)["state"] == "done"
        # The same record trains to the same bytes in a Ray task as in a local worker.
        assert_same_training(run, local[run_id])
    # Launching again through Ray runs nothing.
    again = launch_json(launch_smoke(records, "--backend", "ray", "--workers", "2", "--json"))
    assert again["ran"] == 0 and again["done"] == 3


def test_an_address_where_no_cluster_listens_is_refused_before_writing(tmp_path: Path) -> None:
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    records = tmp_path / "records"
    result = launch_smoke(records, "--backend", "ray", "--address", f"127.0.0.1:{port}")
    assert result.returncode == 2
    assert result.stderr.startswith(
        f"ablate: error: --address 127.0.0.1:{port}: no Ray cluster answers"
    )
    assert not records.exists()
