"""rl-zoo3 run directories trained for real in the session (tests/trainers/conftest.py)."""

from __future__ import annotations

import io
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ablate.errors import UserError
from ablate.trainers import detect_kind
from ablate.trainers.rl_zoo3 import ADAPTER
from tests.trainers.conftest import ZOO_LR_ARM, ZOO_LR_BASE, ZOO_TIMESTEPS
from tests.trainers.helpers import differing

pytestmark = pytest.mark.slow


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
    assert dump.derived["_total_timesteps"] == ZOO_TIMESTEPS
    assert "vf_coef" not in dump.config["hyperparams"]
    # cloudpickles are never decoded: only the JSON SB3 wrote beside them
    assert not any(":serialized:" in str(v) for v in dump.derived.values())
    assert dump.derived["observation_space"]["_shape"] == [4]
    assert dump.seed_path == "args.seed" and dump.config["args"]["seed"] == 1
    assert {"log_folder", "tensorboard_log", "uuid", "device"} <= {
        f.path.removeprefix("args.") for f in dump.ignored
    }
    assert set(dump.provenance["dump_sha256"]) == {
        "CartPole-v1/config.yml",
        "CartPole-v1/args.yml",
        "CartPole-v1.zip:data",
    }
    assert dump.provenance["packages"]["Stable-Baselines3"]


def test_runs_differing_in_one_hyperparameter_differ_in_one_compared_field(
    zoo_runs: dict[str, Path],
) -> None:
    base, arm = ADAPTER.read(zoo_runs["base-s1"]), ADAPTER.read(zoo_runs["arm-s1"])
    assert arm.config["hyperparams"]["learning_rate"] == ZOO_LR_ARM
    assert differing(base, arm) == {"hyperparams.learning_rate"}


def test_runs_differing_in_two_hyperparameters_name_both(zoo_runs: dict[str, Path]) -> None:
    base, two = ADAPTER.read(zoo_runs["base-s1"]), ADAPTER.read(zoo_runs["two-s1"])
    assert differing(base, two) == {"hyperparams.learning_rate", "hyperparams.n_epochs"}


def test_a_different_seed_is_the_seed_field(zoo_runs: dict[str, Path]) -> None:
    base1, base2 = ADAPTER.read(zoo_runs["base-s1"]), ADAPTER.read(zoo_runs["base-s2"])
    assert differing(base1, base2) == {"args.seed"}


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
    assert differing(ADAPTER.read(first), ADAPTER.read(again)) == set()
    # and a different seed trains other weights: the comparison can fail
    other = _zip_entries(zoo_runs["base-s2"] / "CartPole-v1.zip", weights)
    assert other != _zip_entries(first / "CartPole-v1.zip", weights)


def test_a_python_object_tag_in_a_copied_dump_is_refused_with_file_line_and_tag(
    zoo_runs: dict[str, Path], tmp_path: Path
) -> None:
    copy = tmp_path / "CartPole-v1_1"
    shutil.copytree(zoo_runs["base-s1"], copy)
    config = copy / "CartPole-v1" / "config.yml"
    text = config.read_text()
    config.write_text(text + "- - env_wrapper\n  - !!python/object/apply:os.system ['true']\n")
    line = text.count("\n") + 2
    with pytest.raises(UserError) as caught:
        ADAPTER.read(copy)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{config}: line {line}: tag !!python/object/apply:os.system")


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
