"""mjlab run directories trained for real in the session, and Isaac Lab's layout dumped from
mjlab's real config the way Isaac Lab's train script dumps it (tests/trainers/conftest.py)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from ablate.errors import UserError
from ablate.trainers import detect_kind
from ablate.trainers.mjlab import ISAACLAB, MJLAB
from tests.helpers import ablate
from tests.trainers.conftest import MJLAB_WEIGHT_ARM
from tests.trainers.helpers import differing

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("mjlab")]  # mjlab_runs trains once

_WEIGHT = "env.rewards.smooth_reward.weight"


def test_mjlab_and_isaaclab_directories_are_told_apart(
    mjlab_runs: dict[str, Path], isaaclab_runs: dict[str, Path]
) -> None:
    assert detect_kind(mjlab_runs["base-s1"]) == "mjlab"
    assert detect_kind(isaaclab_runs["base-s1"]) == "isaaclab"
    assert detect_kind(mjlab_runs["base-s1"] / "params") is None


def test_an_mjlab_record_holds_both_dumps_whole_with_git_state(
    mjlab_runs: dict[str, Path],
) -> None:
    dump = MJLAB.read(mjlab_runs["base-s1"])
    env, agent = dump.config["env"], dump.config["agent"]
    assert env["rewards"]["smooth_reward"]["weight"] == 1.0
    assert env["scene"]["num_envs"] == 2 and agent["max_iterations"] == 1
    # code defaults the run never set are in the dump, tags read as plain data
    assert agent["algorithm"]["gamma"] == 0.99
    assert agent["actor"]["hidden_dims"] == [64, 64]
    assert env["rewards"]["smooth_reward"]["func"].endswith(".cartpole_smooth_reward")
    assert env["actions"]["effort"]["transmission_type"].endswith("TransmissionType('joint')")
    assert dump.seed_path == "agent.seed" and agent["seed"] == 1 and env["seed"] == 1
    ignored = {f.path for f in dump.ignored}
    assert {"agent.experiment_name", "agent.run_name", "agent.logger", "env.seed"} <= ignored
    # the scene copied num_envs into its terrain before the dump: one setting, one field
    assert env["scene"]["terrain"]["num_envs"] == 2 and "env.scene.terrain.num_envs" in ignored
    assert set(dump.provenance["dump_sha256"]) == {"params/env.yaml", "params/agent.yaml"}
    ((diff_name, git),) = dump.provenance["git"].items()
    assert diff_name.startswith("git/") and diff_name.endswith(".diff")
    assert len(git["commit"]) == 40 and len(git["sha256"]) == 64


def test_mjlab_runs_differing_in_one_reward_weight_are_comparable(
    mjlab_runs: dict[str, Path],
) -> None:
    base, arm = MJLAB.read(mjlab_runs["base-s1"]), MJLAB.read(mjlab_runs["arm-s1"])
    assert arm.config["env"]["rewards"]["smooth_reward"]["weight"] == MJLAB_WEIGHT_ARM
    # their run folders' timestamps and names differ, but no dumped field but the weight
    assert differing(base, arm) == {_WEIGHT}
    done = ablate("diff", mjlab_runs["base-s1"], mjlab_runs["arm-s1"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert (
        f"comparable: exactly one field differs: {_WEIGHT}: 1.0 vs {MJLAB_WEIGHT_ARM} (mjlab)"
        in done.stdout
    )
    assert "ignored: env.seed: the train script's copy of agent.seed" in done.stdout


def test_mjlab_runs_differing_in_two_fields_are_refused_naming_both(
    mjlab_runs: dict[str, Path],
) -> None:
    done = ablate("diff", mjlab_runs["base-s1"], mjlab_runs["two-s1"])
    assert done.returncode == 1, done.stdout + done.stderr
    assert (
        f"refused: 2 fields differ (mjlab): agent.algorithm.entropy_coef, {_WEIGHT}" in done.stdout
    )


def _scalars(run_dir: Path) -> dict[str, list[float]]:
    events = EventAccumulator(str(run_dir), size_guidance={"scalars": 0})
    events.Reload()
    return {tag: [e.value for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]}


def test_two_same_seed_mjlab_runs_on_the_cpu_are_bitwise_identical(
    mjlab_runs: dict[str, Path],
) -> None:
    first, again = mjlab_runs["base-s1"], mjlab_runs["repeat-base-s1"]
    a = torch.load(first / "model_0.pt", map_location="cpu", weights_only=True)
    b = torch.load(again / "model_0.pt", map_location="cpu", weights_only=True)
    for part in ("actor_state_dict", "critic_state_dict"):
        assert a[part].keys() == b[part].keys()
        for key, tensor in a[part].items():
            assert torch.equal(tensor, b[part][key]), (part, key)
    timing = ("Perf/", "Time/")
    scalars_a = {k: v for k, v in _scalars(first).items() if not k.startswith(timing)}
    scalars_b = {k: v for k, v in _scalars(again).items() if not k.startswith(timing)}
    assert scalars_a and scalars_a == scalars_b
    assert differing(MJLAB.read(first), MJLAB.read(again)) == set()


def test_a_python_object_tag_in_a_copied_mjlab_dump_is_refused_with_file_line_and_tag(
    mjlab_runs: dict[str, Path], tmp_path: Path
) -> None:
    copy = tmp_path / "run"
    shutil.copytree(mjlab_runs["base-s1"], copy)
    agent = copy / "params" / "agent.yaml"
    text = agent.read_text()
    agent.write_text(text.replace("seed: 1\n", "seed: !!python/object:os.system {}\n", 1))
    with pytest.raises(UserError) as caught:
        MJLAB.read(copy)
    message = str(caught.value)
    assert "\n" not in message
    line = text[: text.index("seed: 1\n")].count("\n") + 1
    assert message.startswith(f"{agent}: line {line}: tag !!python/object:os.system ")


def test_an_enum_of_another_package_is_refused_in_an_mjlab_dump(
    mjlab_runs: dict[str, Path], tmp_path: Path
) -> None:
    copy = tmp_path / "run"
    shutil.copytree(mjlab_runs["base-s1"], copy)
    env = copy / "params" / "env.yaml"
    env.write_text(env.read_text().replace("mjlab.actuator.actuator.TransmissionType", "os.system"))
    with pytest.raises(UserError, match=r"tag !!python/object/apply:os\.system is not read"):
        MJLAB.read(copy)


def test_an_unset_seed_is_read_as_unset(mjlab_runs: dict[str, Path], tmp_path: Path) -> None:
    # mjlab's train CLI always sets one (agent.seed is an int); a dump edited to null
    copy = tmp_path / "run"
    shutil.copytree(mjlab_runs["base-s1"], copy)
    for name in ("agent.yaml", "env.yaml"):
        path = copy / "params" / name
        text = path.read_text()
        path.write_text(re.sub(r"^seed: 1$", "seed: null", text, count=1, flags=re.M))
    dump = MJLAB.read(copy)
    assert dump.seed_path == "agent.seed" and dump.config["agent"]["seed"] is None
    done = ablate("diff", mjlab_runs["base-s1"], copy)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "seed: unset in b (agent.seed is null)" in done.stdout


def test_isaaclab_dumps_differing_in_one_reward_weight_differ_in_that_field(
    isaaclab_runs: dict[str, Path],
) -> None:
    base, arm = ISAACLAB.read(isaaclab_runs["base-s1"]), ISAACLAB.read(isaaclab_runs["arm-s1"])
    # log_dir (with the run folder's timestamp) and the devices are ignored, with reasons
    ignored = {f.path: f.reason for f in base.ignored}
    assert {"env.log_dir", "env.sim.device", "agent.device"} <= ignored.keys()
    assert base.config["env"]["log_dir"] != arm.config["env"]["log_dir"]
    assert base.config["env"]["rewards"]["smooth_reward"]["func"].endswith(
        ":cartpole_smooth_reward"
    )
    assert differing(base, arm) == {_WEIGHT}
    assert base.provenance["git"]
    done = ablate("diff", isaaclab_runs["base-s1"], isaaclab_runs["arm-s1"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"comparable: exactly one field differs: {_WEIGHT}: 1.0 vs" in done.stdout
    assert "ignored: env.log_dir: the run's own folder" in done.stdout


def test_isaaclab_seed_differences_are_the_seed_field(isaaclab_runs: dict[str, Path]) -> None:
    base1, base2 = ISAACLAB.read(isaaclab_runs["base-s1"]), ISAACLAB.read(isaaclab_runs["base-s2"])
    assert differing(base1, base2) == {"agent.seed"}
    done = ablate("diff", isaaclab_runs["base-s1"], isaaclab_runs["base-s2"])
    assert done.returncode == 0, done.stdout + done.stderr
    assert "exactly one field differs: the seed (agent.seed): 1 vs 2" in done.stdout


def test_an_mjlab_run_and_an_isaaclab_run_are_refused_in_one_line(
    mjlab_runs: dict[str, Path], isaaclab_runs: dict[str, Path]
) -> None:
    done = ablate("diff", mjlab_runs["base-s1"], isaaclab_runs["base-s1"])
    assert done.returncode == 1, done.stdout + done.stderr
    assert "refused: a is a mjlab run, b is an isaaclab run" in done.stdout
