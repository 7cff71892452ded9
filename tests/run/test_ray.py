"""``ablate launch --backend ray`` end to end on a real local Ray instance."""

from __future__ import annotations

from pathlib import Path

from tests.run.conftest import launch_json, launch_smoke, run_dirs, status, trained_tensors


def test_ray_backend_runs_the_smoke_sweep_bit_identical_to_local(reference, tmp_path: Path) -> None:
    records = tmp_path / "records"
    result = launch_smoke(records, "--backend", "ray", "--workers", "2", "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    summary = launch_json(result)
    assert (summary["backend"], summary["total"], summary["done"], summary["ran"]) == (
        "ray",
        2,
        2,
        2,
    )
    local = run_dirs(reference[0])
    for run_id, run in run_dirs(records).items():
        assert status(run)["state"] == "done"
        # The same record trains to the same bytes in a Ray task as in a local worker.
        assert trained_tensors(run) == trained_tensors(local[run_id])
    # Launching again through Ray runs nothing.
    again = launch_json(launch_smoke(records, "--backend", "ray", "--workers", "2", "--json"))
    assert again["ran"] == 0 and again["done"] == 2
