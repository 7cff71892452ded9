"""Run directories written by the real trainers during the test run, once per session.

Every fixture here trains for real with a smoke budget (rl-zoo3 PPO on CartPole-v1, mjlab
on its Cartpole task, CPU only) into a temp dir; nothing is hand-written. Each fixture's
wall time is printed in the terminal summary. A trainer that is not installed skips its
tests with the reason.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.helpers import REPO

#: fixture name -> wall seconds, for the terminal summary.
FIXTURE_WALL_S: dict[str, float] = {}

#: rl-zoo3's smoke budget: PPO's CartPole-v1 rollout is 8 envs x 32 steps, so two updates.
ZOO_TIMESTEPS = 512
ZOO_LR_BASE = 0.001
ZOO_LR_ARM = 0.003


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    if FIXTURE_WALL_S:
        terminalreporter.write_sep("-", "real-trainer fixtures (wall s)")
        for name, seconds in FIXTURE_WALL_S.items():
            terminalreporter.write_line(f"{name}: {seconds:.1f}")


@dataclass(frozen=True)
class ZooRun:
    """One rl-zoo3 training: its log folder's name, seed and ``-params`` overrides."""

    name: str
    seed: int
    hyperparams: tuple[str, ...] = ()


def _zoo_command(run: ZooRun) -> list[str]:
    return [
        sys.executable, "-m", "rl_zoo3.train",
        "--algo", "ppo", "--env", "CartPole-v1",
        "-n", str(ZOO_TIMESTEPS), "--seed", str(run.seed),
        # TensorBoard inside the run's own folder, where ablate import finds its metrics
        "-f", run.name, "-tb", f"{run.name}/ppo/CartPole-v1_1",
        "--eval-freq", "256", "--eval-episodes", "2",
        "--num-threads", "1", "--device", "cpu", "--verbose", "0",
        *(("--hyperparams", *run.hyperparams) if run.hyperparams else ()),
    ]  # fmt: skip


def _train_zoo(base: Path, run: ZooRun) -> Path:
    result = subprocess.run(
        _zoo_command(run),
        cwd=base,
        env={**os.environ, "CUDA_VISIBLE_DEVICES": ""},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    return base / run.name / "ppo" / "CartPole-v1_1"


def train_zoo_runs(base: Path, runs: Iterable[ZooRun]) -> dict[str, Path]:
    """Train ``runs`` two at a time (one torch thread each); name -> its run directory."""
    runs = list(runs)
    with ThreadPoolExecutor(max_workers=2) as pool:
        dirs = list(pool.map(lambda r: _train_zoo(base, r), runs))
    return {run.name: d for run, d in zip(runs, dirs, strict=True)}


def _lr(value: float) -> tuple[str, ...]:
    return (f"learning_rate:{value}",)


#: A 3-vs-3 study varying learning_rate, one run varying two hyperparameters, and a
#: repeat of base seed 1 (bitwise determinism).
ZOO_RUNS: tuple[ZooRun, ...] = (
    *(ZooRun(f"base-s{s}", s, _lr(ZOO_LR_BASE)) for s in (1, 2, 3)),
    *(ZooRun(f"arm-s{s}", s, _lr(ZOO_LR_ARM)) for s in (1, 2, 3)),
    ZooRun("two-s1", 1, (*_lr(ZOO_LR_ARM), "n_epochs:5")),
    ZooRun("repeat-base-s1", 1, _lr(ZOO_LR_BASE)),
)


@pytest.fixture(scope="session")
def zoo_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Run directories of ``ZOO_RUNS`` trained by ``python -m rl_zoo3.train``."""
    if importlib.util.find_spec("rl_zoo3") is None:
        pytest.skip("rl_zoo3 is not installed (pip install -e '.[rl_zoo3]')")
    base = tmp_path_factory.mktemp("rl_zoo3")
    start = time.perf_counter()
    dirs = train_zoo_runs(base, ZOO_RUNS)
    FIXTURE_WALL_S[f"zoo_runs ({len(ZOO_RUNS)} runs)"] = time.perf_counter() - start
    return dirs


#: mjlab's smoke budget on the CPU: Cartpole-Balance, 2 envs x 8 steps, one iteration.
MJLAB_TASK = "Mjlab-Cartpole-Balance"
MJLAB_WEIGHT_ARM = 2.0


def mjlab_train_command() -> Path | None:
    """mjlab's ``train`` in its own venv (scripts/bootstrap.sh makes ``.venv-mjlab``:
    mjlab pins mujoco 3.x, ablate's own tests mujoco 4.x), or ``$ABLATE_MJLAB_TRAIN``."""
    found = os.environ.get("ABLATE_MJLAB_TRAIN")
    path = Path(found) if found else REPO / ".venv-mjlab" / "bin" / "train"
    return path if path.is_file() else None


@dataclass(frozen=True)
class MjlabRun:
    """One mjlab training: its log root's name, seed and extra tyro overrides."""

    name: str
    seed: int
    overrides: tuple[str, ...] = ()


def _train_mjlab(train: Path, base: Path, run: MjlabRun) -> Path:
    command = [
        str(train), MJLAB_TASK,
        "--gpu-ids", "None", "--agent.logger", "tensorboard",
        "--env.scene.num-envs", "2", "--agent.num-steps-per-env", "8",
        "--agent.max-iterations", "1", "--agent.seed", str(run.seed),
        "--log-root", run.name, *run.overrides,
    ]  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    result = subprocess.run(
        command,
        cwd=base,
        env={**env, "CUDA_VISIBLE_DEVICES": "", "OMP_NUM_THREADS": "1"},
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    (run_dir,) = (base / run.name / "cartpole").iterdir()
    return run_dir


def _weight(value: float) -> tuple[str, ...]:
    return ("--env.rewards.smooth-reward.weight", str(value))


MJLAB_RUNS: tuple[MjlabRun, ...] = (
    MjlabRun("base-s1", 1),
    MjlabRun("arm-s1", 1, _weight(MJLAB_WEIGHT_ARM)),
    MjlabRun("two-s1", 1, (*_weight(MJLAB_WEIGHT_ARM), "--agent.algorithm.entropy-coef", "0.02")),
    MjlabRun("repeat-base-s1", 1),
)


@pytest.fixture(scope="session")
def mjlab_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Run directories of ``MJLAB_RUNS`` trained by mjlab's ``train`` on the CPU."""
    train = mjlab_train_command()
    if train is None:
        pytest.skip("mjlab is not installed (scripts/bootstrap.sh makes .venv-mjlab)")
    base = tmp_path_factory.mktemp("mjlab")
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        dirs = list(pool.map(lambda r: _train_mjlab(train, base, r), MJLAB_RUNS))
    FIXTURE_WALL_S[f"mjlab_runs ({len(MJLAB_RUNS)} runs)"] = time.perf_counter() - start
    return {run.name: d for run, d in zip(MJLAB_RUNS, dirs, strict=True)}


@pytest.fixture(scope="session")
def isaaclab_runs(
    mjlab_runs: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Path]:
    """Isaac Lab run directories in its train script's layout, dumped the way it dumps
    (``write_isaaclab_layout.py`` in mjlab's venv, on mjlab's real Cartpole config), with the
    ``git/`` state rsl_rl wrote in a real mjlab run (the same rsl_rl code Isaac Lab calls)."""
    train = mjlab_train_command()
    assert train is not None  # mjlab_runs skipped otherwise
    python = train.parent / "python"
    script = Path(__file__).with_name("write_isaaclab_layout.py")
    base = tmp_path_factory.mktemp("isaaclab") / "logs" / "rsl_rl" / "cartpole"
    layouts = {
        "base-s1": ("1",),
        "arm-s1": ("1", f"smooth_reward={MJLAB_WEIGHT_ARM}"),
        "base-s2": ("2",),
    }
    dirs = {name: base / f"2026-01-01_00-00-0{index}_{name}" for index, name in enumerate(layouts)}
    start = time.perf_counter()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    specs = [",".join((str(dirs[name]), *args)) for name, args in layouts.items()]
    result = subprocess.run(
        [str(python), str(script), MJLAB_TASK, *specs],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    for run_dir in dirs.values():
        shutil.copytree(mjlab_runs["base-s1"] / "git", run_dir / "git")
    FIXTURE_WALL_S[f"isaaclab_runs ({len(layouts)} dumps)"] = time.perf_counter() - start
    return dirs
