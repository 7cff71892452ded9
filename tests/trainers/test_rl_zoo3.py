"""rl-zoo3 run directories trained for real in the session (tests/trainers/conftest.py):
the adapter's record, ``ablate diff``/``show`` on them, and a 3-vs-3 study imported."""

from __future__ import annotations

import io
import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ablate.errors import UserError
from ablate.trainers import detect_kind
from ablate.trainers.rl_zoo3 import ADAPTER
from tests.helpers import ablate
from tests.trainers.conftest import ZOO_LR_ARM, ZOO_LR_BASE, ZOO_TIMESTEPS

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("rl_zoo3")]  # zoo_runs trains once

METRIC = "rollout/ep_rew_mean:last"


def test_a_run_directory_is_detected_as_rl_zoo3(zoo_runs: dict[str, Path]) -> None:
    assert detect_kind(zoo_runs["base-s1"]) == "rl_zoo3"
    assert detect_kind(zoo_runs["base-s1"].parent) is None


def test_the_record_holds_the_hyperparameters_the_budget_that_ran_and_sb3_defaults(
    zoo_runs: dict[str, Path],
) -> None:
    dump = ADAPTER.read(zoo_runs["base-s1"])
    assert dump.config["hyperparams"]["learning_rate"] == ZOO_LR_BASE
    assert dump.config["args"]["n_timesteps"] == ZOO_TIMESTEPS
    # config.yml keeps the zoo yaml's budget, not the -n that ran: ignored, with the reason
    assert dump.config["hyperparams"]["n_timesteps"] != ZOO_TIMESTEPS
    ignored = {f.path: f.reason for f in dump.ignored}
    assert "args.n_timesteps" in ignored["hyperparams.n_timesteps"]
    # SB3's own defaults, which neither yaml holds, come from the saved model
    assert dump.derived["vf_coef"] == 0.5
    assert dump.derived["max_grad_norm"] == 0.5
    assert dump.derived["normalize_advantage"] is True
    assert "vf_coef" not in dump.config["hyperparams"]
    # what restates a yaml field or is the learner's state is left out
    assert not {"learning_rate", "seed", "_total_timesteps", "num_timesteps"} & dump.derived.keys()
    # cloudpickles are never decoded: only the JSON SB3 wrote beside them
    assert ":serialized:" not in json.dumps(dump.derived)
    assert dump.derived["observation_space"]["_shape"] == [4]
    assert dump.seed_path == "args.seed" and dump.config["args"]["seed"] == 1
    assert {"log_folder", "tensorboard_log", "uuid", "device"} <= {
        f.path.removeprefix("args.") for f in dump.ignored
    }
    assert set(dump.provenance["dump_sha256"]) == {
        "CartPole-v1/config.yml",
        "CartPole-v1/args.yml",
        "CartPole-v1.zip",
    }
    assert dump.provenance["versions"]["Stable-Baselines3"]


def test_show_prints_the_derived_sb3_defaults(zoo_runs: dict[str, Path]) -> None:
    done = ablate("show", zoo_runs["base-s1"])
    assert done.returncode == 0, done.stderr
    assert "rl_zoo3 run (a foreign run ablate did not train)" in done.stdout
    derived = [line for line in done.stdout.splitlines() if line.endswith("# derived")]
    assert any(line.strip().startswith("vf_coef: 0.5") for line in derived), derived
    assert any(line.strip().startswith("max_grad_norm: 0.5") for line in derived), derived


def test_runs_differing_in_one_hyperparameter_are_comparable(zoo_runs: dict[str, Path]) -> None:
    done = ablate("diff", zoo_runs["base-s1"], zoo_runs["arm-s1"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert (
        "comparable: exactly one field differs: "
        f"hyperparams.learning_rate: {ZOO_LR_BASE} vs {ZOO_LR_ARM} (rl_zoo3)"
    ) in done.stdout
    # the -params overrides and the log folders differ too: shown ignored, with reasons
    assert "ignored: args.hyperparams: the -params overrides" in done.stdout
    assert "ignored: args.log_folder: where the run was saved" in done.stdout


def test_runs_differing_in_two_hyperparameters_are_refused_naming_both(
    zoo_runs: dict[str, Path],
) -> None:
    done = ablate("diff", zoo_runs["base-s1"], zoo_runs["two-s1"])
    assert done.returncode == 1, done.stdout + done.stderr
    assert (
        "refused: 2 fields differ (rl_zoo3): hyperparams.learning_rate, hyperparams.n_epochs"
        in done.stdout
    )


def test_a_different_seed_is_named_the_seed(zoo_runs: dict[str, Path]) -> None:
    done = ablate("diff", zoo_runs["base-s1"], zoo_runs["base-s2"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert "exactly one field differs: the seed (args.seed): 1 vs 2" in done.stdout


def _zip_entries(model: Path, names: tuple[str, ...]) -> dict[str, bytes]:
    with zipfile.ZipFile(model) as archive:
        return {n: archive.read(n) for n in names}


def test_two_same_seed_runs_on_the_cpu_are_bitwise_identical(zoo_runs: dict[str, Path]) -> None:
    first, again = zoo_runs["base-s1"], zoo_runs["repeat-base-s1"]
    weights = ("policy.pth", "policy.optimizer.pth")
    assert _zip_entries(first / "CartPole-v1.zip", weights) == _zip_entries(
        again / "CartPole-v1.zip", weights
    )
    a, b = np.load(first / "evaluations.npz"), np.load(again / "evaluations.npz")
    for key in ("timesteps", "results", "ep_lengths"):
        assert np.array_equal(a[key], b[key]), key
    done = ablate("diff", first, again)
    assert done.returncode == 0 and "comparable: no field differs" in done.stdout, done.stdout
    # and a different seed trains other weights: the comparison can fail
    other = _zip_entries(zoo_runs["base-s2"] / "CartPole-v1.zip", weights)
    assert other != _zip_entries(first / "CartPole-v1.zip", weights)


def _planted(run_dir: Path, tmp_path: Path) -> tuple[Path, Path, int]:
    """A copy of a real run whose config.yml gains a !!python/object tag (its line)."""
    copy = tmp_path / "planted" / "CartPole-v1_1"
    shutil.copytree(run_dir, copy)
    config = copy / "CartPole-v1" / "config.yml"
    text = config.read_text()
    config.write_text(text + "- - env_wrapper\n  - !!python/object/apply:os.system ['true']\n")
    return copy, config, text.count("\n") + 2


def test_a_python_object_tag_in_a_copied_dump_is_refused_with_one_line(
    zoo_runs: dict[str, Path], tmp_path: Path
) -> None:
    copy, config, line = _planted(zoo_runs["base-s1"], tmp_path)
    with pytest.raises(UserError) as caught:
        ADAPTER.read(copy)
    assert str(caught.value).startswith(
        f"{config}: line {line}: tag !!python/object/apply:os.system is not read"
    )
    done = ablate("diff", zoo_runs["base-s1"], copy)
    assert done.returncode == 2, done.stdout + done.stderr
    (message,) = done.stderr.strip().splitlines()
    assert message.startswith(f"ablate: error: {config}: line {line}: tag !!python/object")
    records = tmp_path / "records"
    done = ablate(
        "import", zoo_runs["base-s1"], copy, "--sweep", "x", "--records", records,
        "--metric", METRIC,
    )  # fmt: skip
    assert done.returncode == 2, done.stdout + done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not records.exists()


def test_a_model_without_its_parameter_entry_is_refused(
    zoo_runs: dict[str, Path], tmp_path: Path
) -> None:
    copy = tmp_path / "CartPole-v1_1"
    shutil.copytree(zoo_runs["base-s1"], copy)
    model = copy / "CartPole-v1.zip"
    kept = io.BytesIO()
    with zipfile.ZipFile(model) as src, zipfile.ZipFile(kept, "w") as dst:
        for name in src.namelist():
            if name != "data":
                dst.writestr(name, src.read(name))
    model.write_bytes(kept.getvalue())
    with pytest.raises(UserError, match="holds no 'data' entry"):
        ADAPTER.read(copy)


@pytest.fixture(scope="module")
def zoo_study(zoo_runs: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 3-vs-3 learning-rate study, imported with a TensorBoard metric."""
    records = tmp_path_factory.mktemp("zoo_records")
    runs = [zoo_runs[f"{arm}-s{s}"] for arm in ("base", "arm") for s in (1, 2, 3)]
    done = ablate("import", *runs, "--sweep", "zoo-lr", "--records", records, "--metric", METRIC)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (
        f"varied hyperparams.learning_rate = {ZOO_LR_BASE} | {ZOO_LR_ARM} "
        f"(baseline {ZOO_LR_BASE}); seeds 1, 2, 3"
    ) in done.stdout
    return records


def test_an_imported_3_vs_3_study_reports_per_arm_statistics_registered_after_the_runs(
    zoo_study: Path,
) -> None:
    done = ablate("report", "zoo-lr", "--records", zoo_study, "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    assert report["registered"] == "after the runs"
    assert report["arms"] == [str(ZOO_LR_BASE), str(ZOO_LR_ARM)]
    values = report["values"][METRIC]
    for arm in report["arms"]:
        assert [r["seed"] for r in values[arm]] == [1, 2, 3]
        # one value per run, read from the run's own TensorBoard events
        assert all(np.isfinite(r["value"]) for r in values[arm])
    (cmp,) = [c for c in report["comparisons"] if c["metric"] == METRIC]
    assert cmp["x"]["n"] == 3 and cmp["y"]["n"] == 3
    assert cmp["min_permutation_p"] == pytest.approx(0.1)
    text = ablate("report", "zoo-lr", "--records", zoo_study).stdout
    assert "analysis registered after the runs" in text


def test_a_study_with_a_run_varying_two_hyperparameters_is_refused(
    zoo_runs: dict[str, Path], tmp_path: Path
) -> None:
    records = tmp_path / "records"
    done = ablate(
        "import", zoo_runs["base-s1"], zoo_runs["arm-s2"], zoo_runs["two-s1"],
        "--sweep", "x", "--records", records, "--metric", METRIC,
    )  # fmt: skip
    assert done.returncode == 1, done.stdout + done.stderr
    assert "hyperparams.n_epochs" in done.stdout
    assert not records.exists()


def test_lock_then_check_fails_on_a_new_run_that_moved_an_unvaried_hyperparameter(
    zoo_runs: dict[str, Path], zoo_study: Path, tmp_path: Path
) -> None:
    records = tmp_path / "records"
    shutil.copytree(zoo_study, records)
    study = records / "zoo-lr"
    assert ablate("lock", study).returncode == 0
    done = ablate("check", study)
    assert done.returncode == 0, done.stdout + done.stderr
    # a new run of the study's config at its varied field's other value: no drift
    done = ablate("check", study, "--run", zoo_runs["repeat-base-s1"])
    assert done.returncode == 0, done.stdout + done.stderr
    # n_epochs moved: drift, named, even though learning_rate (the varied field) moved too
    done = ablate("check", study, "--run", zoo_runs["two-s1"])
    assert done.returncode == 1, done.stdout + done.stderr
    assert "config.hyperparams.n_epochs: locked 20, current 5" in done.stdout
