"""``ablate diff a.yaml b.json``: the plain adapter, and the refusals of a bad dump."""

from __future__ import annotations

from pathlib import Path

from tests.helpers import ablate


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_yaml_and_a_json_differing_in_one_field_are_comparable(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.yaml", "seed: 3\nenv:\n  reward:\n    alive: 1.0\n    energy: 0.1\n")
    b = _write(tmp_path, "b.json", '{"seed": 3, "env": {"reward": {"alive": 1.0, "energy": 0.2}}}')
    done = ablate("diff", a, b)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "exactly one field differs: env.reward.energy: 0.1 vs 0.2 (plain)" in done.stdout


def test_two_fields_are_refused_and_a_missing_seed_is_named(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.yaml", "lr: 0.1\nbatch: 64\n")
    b = _write(tmp_path, "b.yaml", "lr: 0.2\nbatch: 32\n")
    done = ablate("diff", a, b)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "refused: 2 fields differ (plain): batch, lr" in done.stdout
    assert "seed: not located" in done.stdout


def test_ignore_takes_a_field_out_of_the_count(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.yaml", "lr: 0.1\nlog_dir: /runs/a\n")
    b = _write(tmp_path, "b.yaml", "lr: 0.2\nlog_dir: /runs/b\n")
    done = ablate("diff", a, b, "--ignore", "log_dir")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "ignored (--ignore): log_dir (1 differing fields not counted)" in done.stdout


def test_a_python_object_tag_is_refused_in_one_line(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.yaml", "lr: 0.1\n")
    b = _write(tmp_path, "b.yaml", "lr: !!python/object:os.system {}\n")
    done = ablate("diff", a, b)
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"ablate: error: {b}: line 1: tag !!python/object:os.system")
