"""``import_runs`` refuses every set that is no one-field study, and writes nothing then.

Plain config files (the plain adapter's input is the file itself) keep these fast; the
real-trainer version is tests/trainers/test_import_study.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ablate.errors import UserError
from ablate.trainers.study import ImportRefused, import_runs, read_study


def _runs(tmp_path: Path, *texts: str) -> list[Path]:
    out = []
    for i, text in enumerate(texts):
        folder = tmp_path / f"run{i}"
        folder.mkdir(parents=True)
        (folder / "config.yaml").write_text(text)
        out.append(folder / "config.yaml")
    return out


def _import(tmp_path: Path, runs: list[Path], **kw: object) -> Path:
    return import_runs(
        runs,
        sweep="s",
        records=tmp_path / "records",
        metrics=[],
        json_metrics=["eval.json:reward"],
        **kw,  # type: ignore[arg-type]
    )


def test_a_study_of_plain_configs_groups_arms_and_seeds(tmp_path: Path) -> None:
    runs = _runs(
        tmp_path,
        "seed: 1\nlr: 0.1\n",
        "seed: 2\nlr: 0.1\n",
        "seed: 1\nlr: 0.2\n",
        "seed: 2\nlr: 0.2\n",
    )
    study = read_study(_import(tmp_path, runs, baseline="0.2"))
    assert study.varied == "lr" and study.arms == (0.2, 0.1)
    assert [(r.value, r.seed) for r in study.runs] == [(0.1, 1), (0.1, 2), (0.2, 1), (0.2, 2)]
    assert study.analysis.registered == "after the runs"


def test_two_runs_varying_different_fields_refuse_the_set(tmp_path: Path) -> None:
    runs = _runs(tmp_path, "seed: 1\nlr: 0.1\nsteps: 5\n", "seed: 1\nlr: 0.2\nsteps: 5\n",
                 "seed: 1\nlr: 0.1\nsteps: 6\n")  # fmt: skip
    with pytest.raises(ImportRefused) as refused:
        _import(tmp_path, runs)
    assert refused.value.lines[0].startswith("refused: the runs vary 2 fields (lr, steps)")
    assert "refused: 2 fields differ (plain): lr, steps" in refused.value.lines
    assert not (tmp_path / "records").exists()


def test_nothing_varied_an_unset_seed_and_a_seed_twice_are_refused(tmp_path: Path) -> None:
    same = _runs(tmp_path / "a", "seed: 1\nlr: 0.1\n", "seed: 2\nlr: 0.1\n")
    with pytest.raises(UserError, match="nothing is varied"):
        _import(tmp_path, same)
    unset = _runs(tmp_path / "b", "seed: null\nlr: 0.1\n", "seed: 2\nlr: 0.2\n")
    with pytest.raises(UserError, match=r"has no integer seed \(seed: None\)"):
        _import(tmp_path, unset)
    twice = _runs(tmp_path / "c", "seed: 1\nlr: 0.1\n", "seed: 1\nlr: 0.1\n", "seed: 1\nlr: 0.2\n")
    with pytest.raises(UserError, match="a study holds each seed of an arm once"):
        _import(tmp_path, twice)
    assert not (tmp_path / "records").exists()


def test_a_baseline_that_is_no_arm_is_refused(tmp_path: Path) -> None:
    runs = _runs(tmp_path, "seed: 1\nlr: 0.1\n", "seed: 1\nlr: 0.2\n")
    with pytest.raises(UserError, match="which is no arm") as err:
        _import(tmp_path, runs, baseline="0.3")
    assert err.value.file == "--baseline"


def test_runs_differing_only_in_a_dumped_version_are_no_study(tmp_path: Path) -> None:
    """A real Hydra run, and its copy as another Hydra version would have written it (one
    Hydra version is installed here): the runs differ in provenance alone."""
    import shutil

    pytest.importorskip("hydra")
    from tests.trainers.foreign_runs import run_hydra, write_hydra_app

    first = run_hydra(write_hydra_app(tmp_path / "app"), tmp_path / "job0", "seed=1")
    second = tmp_path / "job1"
    shutil.copytree(first, second)
    hydra_yaml = second / ".hydra" / "hydra.yaml"
    text = hydra_yaml.read_text()
    assert "    version: 1.3." in text
    hydra_yaml.write_text(text.replace("    version: 1.3.", "    version: 1.2.", 1))
    config = second / ".hydra" / "config.yaml"
    config.write_text(config.read_text().replace("seed: 1", "seed: 2", 1))
    with pytest.raises(UserError, match=r"differ in provenance.versions.hydra-core alone"):
        _import(tmp_path, [first, second])
