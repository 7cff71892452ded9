"""Every bad spec file gets one line naming the file, the dotted field path and what is allowed."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ablate.errors import UserError
from ablate.spec.loading import load_spec, load_yaml, validate_model
from ablate.spec.schema import RunSpec


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("ppo:\n  gamma: [0.9\n", r"YAML syntax error at line 3, column 1"),
        (
            "critic:\n  topology: dual\n",
            r"critic\.topology: input should be 'unified', 'per_branch' or 'multi_head', got 'dual'",
        ),
        ("ppo: {gama: 0.9}\n", r"ppo\.gama: unknown field 'gama'; allowed: gamma, gae_lambda"),
        ("budget: {n_envs: many}\n", r"budget\.n_envs: input should be a valid integer"),
        (
            "optimizer: {learning_rate: -0.001}\n",
            r"optimizer\.learning_rate: input should be greater than 0, got -0.001",
        ),
        ("ppo: {gamma: 1.5}\n", r"ppo\.gamma: input should be less than or equal to 1, got 1.5"),
        ("ppo: {gamma: 0}\n", r"ppo\.gamma: input should be greater than 0, got 0"),
        ("budget: {n_envs: 0}\n", r"budget\.n_envs: input should be greater than 0, got 0"),
        (
            "robot: {name: atlas}\n",
            r"robot\.name: input should be 'humanoid' or 'unitree_g1_23dof', got 'atlas'",
        ),
        ("budget: {}\nbudget: {n_envs: 2}\n", r"key 'budget' is given twice"),
        (
            "ppo: {reward_clamp: [50, -10]}\n",
            r"ppo\.reward_clamp: must be \[low, high\] with low <= high",
        ),
        (
            "curriculum: {schedule: custom, levels: [{}, {pos_threshold: -1}]}\n",
            r"curriculum\.levels\[1\]\.pos_threshold: input should be greater than 0",
        ),
        ("- a\n- b\n", r"top level is a list, expected a mapping"),
        ("", r"is empty"),
        ("seed: -1\n", r"seed: input should be greater than or equal to 0"),
    ],
)
def test_bad_spec_is_one_line_with_file_and_path(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    with pytest.raises(UserError) as exc:
        load_spec(path)
    message = str(exc.value)
    assert message.startswith(str(path) + ": ")
    assert "\n" not in message
    import re

    assert re.search(expected, message), message


def test_missing_directory_and_binary_files(tmp_path: Path) -> None:
    with pytest.raises(UserError, match=r"nope\.yaml: no such run-spec YAML file"):
        load_spec(tmp_path / "nope.yaml")
    with pytest.raises(UserError, match="is a directory"):
        load_spec(tmp_path)
    binary = tmp_path / "model.yaml"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(UserError, match="binary file"):
        load_spec(binary)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: caf\xe9\n")
    with pytest.raises(UserError, match="not UTF-8"):
        load_spec(latin)


def test_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "secret.yaml"
    path.write_text("{}\n")
    path.chmod(0)
    if os.geteuid() == 0:  # root reads a mode-0 file; make the open fail as it would for a user
        real_open = os.open

        def denied(file: object, flags: int, *args: object, **kwargs: object) -> int:
            if Path(str(file)) == path:
                raise PermissionError(13, "Permission denied", str(file))
            return real_open(file, flags, *args, **kwargs)  # type: ignore[arg-type]

        monkeypatch.setattr(os, "open", denied)
    with pytest.raises(UserError, match="permission denied"):
        load_spec(path)


def test_seed_null_is_expressible(tmp_path: Path) -> None:
    path = tmp_path / "spec.yaml"
    path.write_text("seed: null\n")
    assert load_spec(path).seed is None


def test_yaml_1_1_floats_without_dot_are_numbers(tmp_path: Path) -> None:
    path = tmp_path / "spec.yaml"
    path.write_text("optimizer: {learning_rate: 3e-4}\n")  # PyYAML reads this as a string
    assert load_spec(path).optimizer.learning_rate == 3e-4


def _yaml(tmp_path: Path, text: str) -> dict[str, object]:
    path = tmp_path / "doc.yaml"
    path.write_text(text)
    return load_yaml(path)


def test_a_merge_key_then_an_override_is_yaml_and_the_override_wins(tmp_path: Path) -> None:
    text = "base: &base {n_envs: 8, rollout_steps: 16}\nbudget:\n  <<: *base\n  n_envs: 32\n"
    assert _yaml(tmp_path, text)["budget"] == {"n_envs": 32, "rollout_steps": 16}


def test_of_several_merged_mappings_the_first_gives_a_key(tmp_path: Path) -> None:
    text = "a: &a {gamma: 0.9}\nb: &b {gamma: 0.5, epochs: 2}\nppo:\n  <<: [*a, *b]\n"
    assert _yaml(tmp_path, text)["ppo"] == {"gamma": 0.9, "epochs": 2}


def test_a_key_written_twice_beside_a_merge_is_still_refused(tmp_path: Path) -> None:
    path = tmp_path / "doc.yaml"
    path.write_text("base: &base {n_envs: 8}\nbudget:\n  <<: *base\n  n_envs: 32\n  n_envs: 64\n")
    with pytest.raises(UserError) as exc:
        load_yaml(path)
    assert str(exc.value) == (
        f"{path}: YAML syntax error at line 5, column 3: key 'n_envs' is given twice"
    )


def test_a_merged_spec_validates_with_the_override(tmp_path: Path) -> None:
    path = tmp_path / "spec.yaml"
    path.write_text(
        "small: &small {n_envs: 8, rollout_steps: 16, iterations: 3}\n"
        "budget:\n  <<: *small\n  iterations: 5\n"
    )
    data = load_yaml(path)
    del data["small"]
    spec = validate_model(RunSpec, data, file=str(path))
    assert (spec.budget.n_envs, spec.budget.iterations) == (8, 5)
