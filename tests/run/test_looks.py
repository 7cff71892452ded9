"""A sequential sweep launched look by look, for real (smoke budget, the humanoid's parent stage).

The design ``looks: [3, 4]`` with a non-binding futility threshold of 0.01 stops at look 1
whatever the data: with 3 seeds per arm the smallest exact permutation p is 0.1, above
both the look's nominal level and the threshold. So the test knows, before any training,
that the launch must train seeds 1-3 of both arms, evaluate them, journal one look that
stops for futility, and never train seed 4.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.helpers import ablate, fixed_design_sweep
from tests.run.helpers import kill, start_ablate, started_training, status, wait_for

pytestmark = pytest.mark.slow

SEQUENTIAL = "  sequential: {looks: [3, 4], boundary: obrien_fleming, futility: 0.01}\n"


def sequential_sweep(folder: Path, analysis_line: str = SEQUENTIAL) -> Path:
    """critic_only.yaml as a sequential study of at most 4 seeds per arm (``analysis_line``
    its design in place of the shipped one), beside its parents."""
    fixed = fixed_design_sweep(folder)
    text = fixed.read_text()
    fixed.unlink()
    text = re.sub(r"\nseeds: \d+\n", "\nseeds: 4\n", text).replace(
        "name: critic_only\n", "name: seq\n"
    )
    assert "  noise_sd: 0.06\n" in text
    text = text.replace("  noise_sd: 0.06\n", "  noise_sd: 0.06\n" + analysis_line)
    path = folder / "seq.yaml"
    path.write_text(text)
    return path


def runs_by_seed(records: Path) -> dict[int, list[Path]]:
    out: dict[int, list[Path]] = {}
    for d in sorted((records / "seq").iterdir()):
        if (d / "record.json").is_file():
            seed = json.loads((d / "record.json").read_text())["config"]["seed"]
            out.setdefault(seed, []).append(d)
    return out


def test_a_look_that_decides_stops_the_launch_and_a_kill_resumes_the_same_look(
    tmp_path: Path,
) -> None:
    sweep = sequential_sweep(tmp_path)
    records = tmp_path / "records"
    base = ["--budget", "smoke", "--records", records, "--allow-dirty"]

    refused = ablate("launch", sweep, *base, "--seeds", "3")
    assert refused.returncode == 2
    assert refused.stderr.startswith("ablate: error: --seeds: is refused for a sequential sweep")
    assert not records.exists()

    # Kill the launcher while look 1's first run trains, then launch again.
    launcher = start_ablate("launch", sweep, *base, "--workers", "1", log=tmp_path / "l.log")
    wait_for(
        lambda: (records / "seq").is_dir() and bool(runs_by_seed(records)), "records", timeout=900
    )
    first = runs_by_seed(records)[1][0]
    wait_for(lambda: started_training(first), "look 1's first run to train", timeout=900)
    kill(launcher.pid)
    launcher.wait()
    assert not (records / "seq" / "looks_journal.json").exists()

    resumed = ablate("launch", sweep, *base, "--workers", "2", "--json", timeout=900)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    out = json.loads(resumed.stdout)
    assert out["decided_at_look"] == 1
    assert [e["decision"] for e in out["entries"]] == ["futility"]
    assert out["design"]["sequential"]["looks"] == [3, 4]
    by_seed = runs_by_seed(records)
    assert sorted(by_seed) == [1, 2, 3]  # seed 4 never planned, never trained
    for runs in by_seed.values():
        assert len(runs) == 2
        for run in runs:
            assert status(run)["state"] == "done"
            assert (run / "eval.json").is_file()
    journal = json.loads((records / "seq" / "looks_journal.json").read_text())
    assert len(journal) == 1 and journal[0]["look"] == 1 and journal[0]["seeds_per_arm"] == 3
    assert journal[0]["p"] >= 0.1 - 1e-9

    # A relaunch reads the journal: nothing trained, nothing rewritten.
    before = (records / "seq" / "looks_journal.json").read_bytes()
    again = ablate("launch", sweep, *base, "--json")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["launches"] == []
    assert (records / "seq" / "looks_journal.json").read_bytes() == before

    # The report's verdict is the journal's decision; the fixed-n analysis is labelled.
    report = ablate("report", sweep, "--records", records)
    assert report.returncode == 0, report.stderr
    data = json.loads((records / "seq" / "report" / "report.json").read_text())
    assert data["sequential"]["decision"] == "futility"
    assert data["sequential"]["seeds_used_per_arm"] == 3
    assert "stopped for futility at look 1 of 2" in data["verdicts"][0]
    assert "not the verdict" in data["sequential"]["naive_fixed_n"]["label"]
    assert "## Sequential design" in (records / "seq" / "report" / "report.md").read_text()

    # The design cannot change after its first look.
    changed = sequential_sweep(tmp_path, SEQUENTIAL.replace("[3, 4]", "[3, 5]"))
    changed.write_text(changed.read_text().replace("\nseeds: 4\n", "\nseeds: 5\n"))
    moved = ablate("launch", changed, *base)
    assert moved.returncode == 2
    assert "a sequential design cannot change after its first look" in moved.stderr
    assert len(moved.stderr.strip().splitlines()) == 1
