"""analysis.sequential is part of the lock: changing it is drift that `ablate check` names."""

from __future__ import annotations

from pathlib import Path

from tests.helpers import ablate
from tests.run.test_looks import SEQUENTIAL, sequential_sweep


def test_changing_the_looks_after_locking_is_drift(tmp_path: Path) -> None:
    sweep = sequential_sweep(tmp_path)
    locked = ablate("lock", sweep)
    assert locked.returncode == 0, locked.stderr
    assert ablate("check", sweep).returncode == 0
    sequential_sweep(tmp_path, SEQUENTIAL.replace("obrien_fleming", "pocock"))
    drift = ablate("check", sweep)
    assert drift.returncode == 1
    assert "analysis.sequential.boundary: locked 'obrien_fleming', current 'pocock'" in drift.stdout


def test_plan_states_the_operating_characteristics(tmp_path: Path) -> None:
    sweep = sequential_sweep(tmp_path, SEQUENTIAL.replace("[3, 4]", "[3, 5, 7]"))
    sweep.write_text(sweep.read_text().replace("\nseeds: 4\n", "\nseeds: 7\n"))
    planned = ablate("plan", sweep, "--no-estimate")
    assert planned.returncode == 0, planned.stderr
    assert "sequential design: looks at 3, 5, 7 seeds per arm" in planned.stdout
    assert "type-I error" in planned.stdout and "expected seeds per arm" in planned.stdout
    assert "the look(s) at 3 seeds per arm cannot stop for a difference" in planned.stdout
    wrong = ablate("plan", sweep.with_name("seq.yaml"), "--no-estimate", "--seeds", "5")
    assert wrong.returncode == 2 and "drop --seeds" in wrong.stderr
    sweep.write_text(sweep.read_text().replace("\nseeds: 7\n", "\nseeds: 6\n"))
    mismatch = ablate("plan", sweep, "--no-estimate")
    assert mismatch.returncode == 2
    assert "seeds: must be 7 (seeds 1..7, the last look's)" in mismatch.stderr
