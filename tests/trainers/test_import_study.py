"""``ablate import`` / ``report`` / ``lock`` / ``check`` on a real Hydra sweep: 3 seeds x 2 values.

The app trains a tiny real loop per job and logs ``Train/mean_reward`` with the
tensorboard package's event writer; Hydra's multirun runs the six jobs in one process.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import ablate
from tests.trainers.foreign_runs import run_hydra, write_hydra_app

pytest.importorskip("hydra")  # the Hydra app runs with the `hydra` extra

# six real jobs and a dozen CLI calls (~20 s on 2 cores), in one process: its fixtures run once
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("import_study")]

METRIC = "Train/mean_reward:mean_last:5"


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    root = tmp_path_factory.mktemp("hydra_study")
    app = write_hydra_app(root / "app")
    out = run_hydra(app, root / "multirun", "seed=1,2,3", "optim.lr=0.05,0.3", multirun=True)
    return app, sorted(p for p in out.iterdir() if (p / ".hydra").is_dir())


@pytest.fixture(scope="module")
def imported(sweep: tuple[Path, list[Path]], tmp_path_factory: pytest.TempPathFactory) -> Path:
    records = tmp_path_factory.mktemp("records")
    done = ablate(
        "import", *sweep[1], "--sweep", "lr", "--records", records, "--metric", METRIC,
        "--metric-json", "eval.json:final.reward",
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert "varied optim.lr = 0.05 | 0.3 (baseline 0.05); seeds 1, 2, 3" in done.stdout
    return records


def test_report_gives_the_statistics_labelled_registered_after(imported: Path) -> None:
    done = ablate("report", "lr", "--records", imported, "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    assert report["registered"] == "after the runs"
    assert report["arms"] == ["0.05", "0.3"]
    values = report["values"][METRIC]
    assert [r["seed"] for r in values["0.3"]] == [1, 2, 3]
    cmp = {c["metric"]: c for c in report["comparisons"]}[METRIC]
    assert cmp["x"]["n"] == 3 and cmp["y"]["n"] == 3
    assert cmp["min_permutation_p"] == pytest.approx(0.1)  # 2 of the 20 splits, two-sided
    assert cmp["sign_flip_p"] is not None  # both arms ran seeds 1, 2, 3: paired
    assert report["design"]["can_reach_alpha"] is False
    text = ablate("report", "lr", "--records", imported).stdout
    assert "analysis registered after the runs" in text
    assert "smallest exact p is 0.1" in text
    assert (imported / "lr" / "report" / "report.md").is_file()


def test_lock_then_check_passes_and_a_moved_field_drifts(
    sweep: tuple[Path, list[Path]], imported: Path, tmp_path: Path
) -> None:
    study = imported / "lr"
    assert ablate("lock", study).returncode == 0
    done = ablate("check", study)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "ok: 6/6 locked runs match" in done.stdout
    new_ok = run_hydra(sweep[0], tmp_path / "ok", "seed=4", "optim.lr=0.3")
    assert ablate("check", study, "--run", new_ok).returncode == 0
    moved = run_hydra(sweep[0], tmp_path / "moved", "seed=4", "optim.lr=0.3", "noise=0.5")
    done = ablate("check", study, "--run", moved)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "config.noise: locked 0.3, current 0.5" in done.stdout


def test_a_tampered_imported_record_is_refused_by_diff_and_check(
    imported: Path, tmp_path: Path
) -> None:
    import shutil

    records = tmp_path / "records"
    shutil.copytree(imported, records)
    runs = sorted(p for p in (records / "lr").iterdir() if (p / "record.json").is_file())
    record = runs[0] / "record.json"
    record.write_text(record.read_text().replace('"steps": 20', '"steps": 21'))
    done = ablate("diff", runs[0], runs[1])
    assert done.returncode == 2
    assert "the record was changed after it was written" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    done = ablate("check", "--records", records, "--sweeps-dir", tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    assert f"bad run: {record}: config_hash" in done.stdout
    study = records / "lr" / "study.json"
    study.write_text(study.read_text().replace('"alpha": 0.05', '"alpha": 0.1'))
    done = ablate("report", "lr", "--records", records)
    assert done.returncode == 2
    assert "study_hash: does not match the study's content" in done.stderr


def test_show_prints_an_imported_run(imported: Path) -> None:
    run_id = sorted(p.name for p in (imported / "lr").iterdir() if p.name.startswith("lr-"))[0]
    done = ablate("show", run_id, "--records", imported)
    assert done.returncode == 0, done.stderr
    assert f"run {run_id} (imported sweep lr, optim.lr = 0.05)" in done.stdout


def test_a_multirun_folder_stands_for_its_jobs(
    sweep: tuple[Path, list[Path]], tmp_path: Path
) -> None:
    multirun = sweep[1][0].parent
    done = ablate("import", multirun, "--sweep", "lr", "--records", tmp_path, "--metric", METRIC)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.startswith("imported 6 hydra runs as lr")


def test_a_set_varying_two_fields_is_refused_with_the_diff(
    sweep: tuple[Path, list[Path]], tmp_path: Path
) -> None:
    other = run_hydra(sweep[0], tmp_path / "other", "seed=1", "optim.lr=0.3", "steps=30")
    done = ablate("import", sweep[1][0], other, "--sweep", "x", "--records", tmp_path / "r",
                  "--metric", METRIC)  # fmt: skip
    assert done.returncode == 1, done.stdout + done.stderr
    assert "differs from" in done.stdout and "in 2 fields besides the seed" in done.stdout
    assert "optim.lr: 0.05 vs 0.3" in done.stdout and "steps: 20 vs 30" in done.stdout
    assert not (tmp_path / "r" / "x").exists()


def test_a_python_object_tag_in_a_dump_is_refused_and_nothing_written(
    sweep: tuple[Path, list[Path]], tmp_path: Path
) -> None:
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(sweep[1][1], bad)
    config = bad / ".hydra" / "config.yaml"
    config.write_text(config.read_text() + "hook: !!python/object/apply:os.system ['true']\n")
    records = tmp_path / "records"
    done = ablate("import", sweep[1][0], bad, "--sweep", "x", "--records", records,
                  "--metric", METRIC)  # fmt: skip
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "tag !!python/object/apply:os.system is not read" in lines[0]
    assert not records.exists()
