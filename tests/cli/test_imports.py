"""What each command imports, measured with ``python -X importtime`` in a fresh process.

plan/diff/lock/check/show (and status) import neither torch nor ray, and no command's ``--help``
imports torch, ray or mujoco: heavy imports stay inside the command bodies.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import REPO
from tests.spec.helpers import SMALL_SWEEP, write

COMMANDS = (
    ("plan",),
    ("diff",),
    ("lock",),
    ("check",),
    ("show",),
    ("train",),
    ("launch",),
    ("status",),
    ("eval",),
    ("report",),
    ("audit",),
    ("import",),
    ("bench", "train"),
    ("bench", "env"),
    ("bench", "launch"),
    ("export", "csv"),
)


def imports(*args: str, code: int = 0, env: dict[str, str] | None = None) -> tuple[set[str], str]:
    """(the modules ``ablate ARGS`` imports, its stdout); asserts it exits with ``code``."""
    result = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "ablate", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == code, (args, result.stdout[-1000:], result.stderr[-2000:])
    modules = set()
    for line in result.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            modules.add(line.rsplit("|", 1)[1].strip())
    assert "ablate.cli" in modules  # the probe works
    return modules, result.stdout


def heavy(modules: set[str], roots: tuple[str, ...]) -> list[str]:
    return sorted(m for m in modules if m.split(".")[0] in roots)[:5]


@pytest.mark.slow
def test_plan_diff_lock_check_show_status_never_import_torch_or_ray(
    tmp_path: Path, g1_mjcf: Path
) -> None:
    env = dict(os.environ, ABLATE_G1_MJCF=str(g1_mjcf))  # the paper's sweeps are on the G1
    sweep = write(tmp_path / "tiny.yaml", SMALL_SWEEP)
    records = tmp_path / "records"
    modules, planned = imports("plan", str(sweep), "--records", str(records), "--json", env=env)
    plan = json.loads(planned)
    run_id = plan["runs"][0]["run_id"]
    runs = [  # (arguments, exit code): the paper's two sweeps differ in many fields, so refused
        (("lock", str(sweep)), 0),
        (("check", str(sweep), "--records", str(records)), 0),
        (("diff", "sweeps/paper/s6u.yaml", "sweeps/paper/s6s.yaml"), 1),
        (("status", plan["sweep"], "--records", str(records), "--json"), 3),  # planned: under way
        (("show", run_id, "--records", str(records)), 0),
    ]
    assert "ablate.spec.schema" in modules and not heavy(modules, ("torch", "ray")), "plan"
    for args, code in runs:
        modules, shown = imports(*args, code=code, env=env)
        assert "ablate.spec.schema" in modules
        assert not heavy(modules, ("torch", "ray")), f"ablate {args[0]} imported torch or ray"
    assert run_id in shown


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_help_of_every_command_imports_no_torch_ray_or_mujoco(command: tuple[str, ...]) -> None:
    modules, text = imports(*command, "--help")
    assert "Usage:" in text
    assert not heavy(modules, ("torch", "ray", "mujoco")), f"ablate {' '.join(command)} --help"
