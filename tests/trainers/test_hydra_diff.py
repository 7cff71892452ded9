"""``ablate diff`` / ``show`` on run directories a real Hydra app wrote in the test."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import ablate
from tests.trainers.foreign_runs import run_hydra, write_hydra_app

# one process runs the module, so its module-scoped runs are made once
pytestmark = pytest.mark.xdist_group("hydra")

pytest.importorskip("hydra")  # the Hydra app runs with the `hydra` extra


@pytest.fixture(scope="module")
def hydra_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The base run, one override, two overrides, another seed, no seed: jobs of one real
    multirun (one process), found by the overrides Hydra recorded for each."""
    root = tmp_path_factory.mktemp("hydra")
    app = write_hydra_app(root / "app")
    out = run_hydra(app, root / "multi", "optim.lr=0.1,0.2", "steps=20,30", "seed=1,2,null",
                    multirun=True)  # fmt: skip
    jobs = {}
    for job in (p for p in out.iterdir() if (p / ".hydra").is_dir()):
        overrides = (job / ".hydra" / "overrides.yaml").read_text()
        jobs[tuple(line[2:] for line in overrides.splitlines())] = job
    return {
        "base": jobs[("optim.lr=0.1", "steps=20", "seed=1")],
        "lr": jobs[("optim.lr=0.2", "steps=20", "seed=1")],
        "two": jobs[("optim.lr=0.2", "steps=30", "seed=1")],
        "seed2": jobs[("optim.lr=0.1", "steps=20", "seed=2")],
        "noseed": jobs[("optim.lr=0.1", "steps=20", "seed=null")],
    }


def test_one_override_is_comparable(hydra_runs: dict[str, Path]) -> None:
    done = ablate("diff", hydra_runs["base"], hydra_runs["lr"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert "comparable: exactly one field differs: optim.lr: 0.1 vs 0.2 (hydra)" in done.stdout
    # the job dirs differ: shown as ignored with the reason, never silently
    assert "ignored: hydra.sweep: where a multirun writes" in done.stdout
    assert "ignored: hydra.job.num: a multirun job's index: a label (1 differing" in done.stdout
    assert "hydra.overrides: the command line's overrides restated" in done.stdout


def test_two_overrides_are_refused_naming_both(hydra_runs: dict[str, Path]) -> None:
    done = ablate("diff", hydra_runs["base"], hydra_runs["two"])
    assert done.returncode == 1, done.stdout + done.stderr
    assert "refused: 2 fields differ (hydra): optim.lr, steps" in done.stdout


def test_a_seed_that_differs_is_named_the_seed(hydra_runs: dict[str, Path]) -> None:
    done = ablate("diff", hydra_runs["base"], hydra_runs["seed2"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert "exactly one field differs: the seed (seed): 1 vs 2" in done.stdout


def test_an_unset_seed_is_named(hydra_runs: dict[str, Path]) -> None:
    done = ablate("diff", hydra_runs["base"], hydra_runs["noseed"], "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    out = json.loads(done.stdout)
    assert out["seed"]["state"] == "unset"
    assert [d["path"] for d in out["differences"]] == ["seed"]
    text = ablate("diff", hydra_runs["base"], hydra_runs["noseed"]).stdout
    assert "seed: unset in b (seed is null)" in text


def test_json_lists_the_differences_and_the_ignored(hydra_runs: dict[str, Path]) -> None:
    done = ablate("diff", hydra_runs["base"], hydra_runs["two"], "--json")
    assert done.returncode == 1
    out = json.loads(done.stdout)
    assert out["kind"] == "hydra" and out["comparable"] is False
    assert [d["path"] for d in out["differences"]] == ["optim.lr", "steps"]
    ignored = {i["path"]: i for i in out["ignored"]}
    assert ignored["hydra.job.num"]["differences"][0]["path"] == "hydra.job.num"


def test_two_kinds_are_refused_in_one_line(hydra_runs: dict[str, Path], tmp_path: Path) -> None:
    plain = tmp_path / "train.yaml"
    plain.write_text("seed: 1\nsteps: 20\n")
    done = ablate("diff", hydra_runs["base"], plain)
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stdout.strip().splitlines() == [
        "refused: a is a hydra run, b is a plain run; runs of different trainers name "
        "their fields differently and are never compared field by field"
    ]


def test_show_prints_the_overrides_and_the_ignored(hydra_runs: dict[str, Path]) -> None:
    done = ablate("show", hydra_runs["two"])
    assert done.returncode == 0, done.stderr
    assert "overrides: ['optim.lr=0.2', 'steps=30', 'seed=1']" in done.stdout
    assert "versions hydra-core 1.3" in done.stdout
    assert "ignored (not hashed, not compared): hydra.run:" in done.stdout
    # interpolations are left as written
    assert "log_dir: ${hydra:runtime.output_dir}" in done.stdout
