"""What a sweep will cost before it runs: the estimated wall time on this machine and backend.

``ablate plan`` and ``ablate launch`` print it. Per run shape (robot, envs, rollout,
epochs, minibatch, topology, network sizes: what throughput depends on) the throughput
comes from, in order:

1. **history**: done runs of that shape anywhere under the records directory; their
   ``status.json`` holds the CPU seconds the training process used (``setup_cpu_s``,
   ``train_cpu_s``), what the run costs a core of its own whatever else shared the cores
   while it trained (a run trained by hand beside a test suite takes several times its
   CPU time in wall time); older runs hold only the wall times ``setup_s`` and ``train_s``
   or, older still, the last iteration's ``fps``;
2. **cache**: an earlier calibration on this host, younger than ``CACHE_MAX_AGE_S``;
3. **calibration**: ``python -m ablate.learn.calibrate``, a few seconds of real PPO
   iterations of that shape in a separate process (so plan never imports torch).

The sweep's wall time is then a list schedule of the runs still to do over ``workers``
slots in plan order: every worker pays ``import_s`` once (in parallel), every run
``setup_s + env_steps * s_per_env_step``, slowed by ``workers / cores`` where more
workers than cores share them. A parent stage still to do runs first and alone (its
children wait for its checkpoint), so its time adds to the children's schedule.
Evaluation is not included.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ablate.io import RunDir, atomic_write_json, peek_json

if TYPE_CHECKING:
    from ablate.spec.sweep import Plan

# A launch whose estimate exceeds this asks for confirmation on a terminal.
CONFIRM_ABOVE_S = 3 * 3600.0
CACHE_MAX_AGE_S = 7 * 86400.0
CALIBRATION_SECONDS = 1.0  # timed seconds per run shape
# A calibration slower than this (a machine far busier than its cores) leaves the estimate unknown.
CALIBRATION_TIMEOUT_S = 120.0
# Worker start beyond the imports (spawn, first request) and the launcher's own work.
LAUNCH_OVERHEAD_S = 1.0
# Older done runs hold only the last iteration's fps; their setup is assumed this long.
DEFAULT_SETUP_S = 1.5
DEFAULT_IMPORT_S = 4.0


@dataclass(frozen=True)
class Throughput:
    """How fast runs of one shape train here. ``source``: history | cache | calibration."""

    import_s: float
    setup_s: float
    s_per_env_step: float
    source: str
    runs: int = 0  # history: how many done runs it is from


@dataclass(frozen=True)
class Estimate:
    """The estimated wall time of the runs still to do (``todo`` of ``total``)."""

    wall_s: float | None  # None: not known (the calibration failed; ``unknown`` says why)
    total: int
    todo: int
    workers: int
    cores: int
    backend: str
    sources: tuple[str, ...]
    unknown: str | None = None
    first: int = 0  # of ``todo``, how many run as a stage of their own before the rest

    @property
    def needs_confirmation(self) -> bool:
        return self.wall_s is not None and self.wall_s > CONFIRM_ABOVE_S

    def to_json(self) -> dict[str, Any]:
        return {**asdict(self), "sources": list(self.sources)}

    def text(self) -> str:
        if self.todo == 0:
            return f"estimated wall time: 0 s (all {self.total} runs done)"
        if self.wall_s is None:
            return f"estimated wall time: unknown ({self.unknown})"
        done = f", {self.total - self.todo} already done" if self.todo < self.total else ""
        where = (
            f"{self.workers} at a time on this machine's {self.cores} cores"
            if self.backend == "local"
            else f"{self.workers} Ray workers, each assumed as fast as a core here"
        )
        stage = " (the parent stage first, alone)" if self.first else ""
        return (
            f"estimated wall time: {format_duration(self.wall_s)} to train {self.todo} "
            f"run{'s' if self.todo != 1 else ''}{stage}"
            f"{done} ({where}; throughput from {', '.join(self.sources)}; evaluation not included)"
        )


def format_duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def shape_key(config: dict[str, Any]) -> str:
    """What throughput depends on, from a resolved config's JSON form."""
    budget, ppo, robot = config["budget"], config["ppo"], config["robot"]
    shape = {
        "robot": robot.get("name"),
        "mjcf_sha256": robot.get("mjcf_sha256"),
        "n_envs": budget["n_envs"],
        "rollout_steps": budget["rollout_steps"],
        "epochs": ppo["epochs"],
        "minibatch_size": ppo["minibatch_size"],
        "topology": config["critic"]["topology"],
        "actor": config["actor"]["network"]["hidden"],
        "critic": config["critic"]["network"]["hidden"],
    }
    return hashlib.sha256(json.dumps(shape, sort_keys=True).encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- sources


def from_history(records: Path, keys: set[str]) -> dict[str, Throughput]:
    """Throughput per shape from done runs under ``records/*/*`` (median over runs)."""
    found: dict[str, list[tuple[float, float]]] = {}
    if not records.is_dir():
        return {}
    for status_file in records.glob("*/*/status.json"):
        try:
            status = RunDir(status_file.parent).read_status_lenient()
            if status.state != "done":
                continue
            config = peek_json(status_file.parent / "record.json", what="record.json")["config"]
            key = shape_key(config)
            if key not in keys:
                continue
            steps = config["derived"]["total_env_steps"]
            cpu = (status.setup_cpu_s, status.train_cpu_s)
            spans = cpu if None not in cpu else (status.setup_s, status.train_s)
            if spans[0] is not None and spans[1] is not None:
                setup = float(spans[0])
                rate = max(float(spans[1]) - setup, 0.0) / steps
            elif status.fps:
                setup, rate = DEFAULT_SETUP_S, 1.0 / status.fps
            else:
                continue
        except (OSError, ValueError, KeyError, TypeError, ZeroDivisionError):
            continue
        found.setdefault(key, []).append((setup, rate))
    out = {}
    for key, samples in found.items():
        setups = sorted(s for s, _ in samples)
        rates = sorted(r for _, r in samples)
        out[key] = Throughput(
            import_s=DEFAULT_IMPORT_S,
            setup_s=setups[len(setups) // 2],
            s_per_env_step=rates[len(rates) // 2],
            source="history",
            runs=len(samples),
        )
    return out


#: the throughput cache holds one small entry per machine and run shape
CACHE_MAX_BYTES = 16 << 20


def cache_file() -> Path:
    root = os.environ.get("ABLATE_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME")
    base = Path(root) if root else Path.home() / ".cache"
    return (base if os.environ.get("ABLATE_CACHE_DIR") else base / "ablate") / "throughput.json"


def _cache_key(key: str) -> str:
    return f"{socket.gethostname()}/{os.cpu_count()}/{key}"


def from_cache(keys: set[str]) -> dict[str, Throughput]:
    try:
        entries = peek_json(cache_file(), limit=CACHE_MAX_BYTES, what="throughput cache")
    except (OSError, ValueError):
        return {}
    out = {}
    now = time.time()
    for key in keys:
        entry = entries.get(_cache_key(key)) if isinstance(entries, dict) else None
        if not isinstance(entry, dict) or now - entry.get("measured_unix", 0) > CACHE_MAX_AGE_S:
            continue
        try:
            out[key] = Throughput(
                import_s=float(entry["import_s"]),
                setup_s=float(entry["setup_s"]),
                s_per_env_step=float(entry["s_per_env_step"]),
                source="cache",
            )
        except (KeyError, TypeError, ValueError):
            continue
    return out


def _store(measured: dict[str, Throughput]) -> None:
    path = cache_file()
    try:
        entries = peek_json(path, limit=CACHE_MAX_BYTES, what="throughput cache")
        if not isinstance(entries, dict):
            entries = {}
    except (OSError, ValueError):
        entries = {}
    for key, t in measured.items():
        entries[_cache_key(key)] = {
            "import_s": t.import_s,
            "setup_s": t.setup_s,
            "s_per_env_step": t.s_per_env_step,
            "measured_unix": time.time(),
        }
    try:
        atomic_write_json(path, entries)
    except OSError:
        pass  # a cache that cannot be written costs a calibration next time, nothing else


class CalibrationFailed(RuntimeError):
    """The calibration process did not measure; the estimate is then unknown, not fatal."""


def calibrate(configs: dict[str, dict[str, Any]], seconds: float) -> dict[str, Throughput]:
    """Measure each shape in one subprocess (``python -m ablate.learn.calibrate``)."""
    if not configs:
        return {}
    keys = list(configs)
    with tempfile.TemporaryDirectory(prefix="ablate-calibrate-") as tmp:
        spec = Path(tmp) / "configs.json"
        spec.write_text(json.dumps([configs[k] for k in keys]))
        env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
        done = subprocess.run(
            [sys.executable, "-m", "ablate.learn.calibrate", str(spec), "--seconds", str(seconds)],
            capture_output=True,
            text=True,
            env=env,
            timeout=CALIBRATION_TIMEOUT_S,
        )
    if done.returncode != 0:
        # the exception line: the last one a traceback does not indent
        lines = [x for x in done.stderr.splitlines() if x.strip() and not x[0].isspace()]
        tail = (lines or ["(no output)"])[-1]
        raise CalibrationFailed(f"calibration failed: {tail}")
    results = json.loads(done.stdout.strip().splitlines()[-1])
    out = {
        key: Throughput(
            import_s=r["import_s"],
            setup_s=r["setup_s"],
            s_per_env_step=r["s_per_env_step"],
            source="calibration",
        )
        for key, r in zip(keys, results, strict=True)
    }
    _store(out)
    return out


# --------------------------------------------------------------------------- the estimate


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def schedule_wall(run_seconds: Sequence[float], workers: int, import_s: float) -> float:
    """Makespan of runs taken in order by the first free of ``workers`` slots."""
    if not run_seconds:
        return 0.0
    slots = [import_s] * max(1, min(workers, len(run_seconds)))
    for seconds in run_seconds:
        i = slots.index(min(slots))
        slots[i] += seconds
    return max(slots) + LAUNCH_OVERHEAD_S


def estimate(
    configs: Iterable[dict[str, Any]],
    *,
    total: int,
    records: Path,
    workers: int,
    backend: str = "local",
    seconds: float = CALIBRATION_SECONDS,
    planning_s: float = 0.0,
    first: Sequence[dict[str, Any]] = (),
) -> Estimate:
    """The wall time of training ``configs`` (resolved config JSON, the runs still to do).

    ``first``: runs of a stage before them (a sweep's parent, when it is still to do),
    scheduled over the same workers and finished before any of ``configs`` starts.
    ``planning_s``: what planning the sweep took in this process (a launch plans it too).
    """
    stages = [list(first), list(configs)]
    todo = [c for stage in stages for c in stage]
    n_cores = cores()
    by_key = {shape_key(c): c for c in todo}
    keys = set(by_key)
    found = from_history(records, keys)
    found.update(from_cache(keys - set(found)))
    missing = {k: by_key[k] for k in keys - set(found)}
    shape = {"total": total, "todo": len(todo), "workers": workers, "cores": n_cores}
    try:
        found.update(calibrate(missing, seconds))
    except (CalibrationFailed, subprocess.TimeoutExpired, ValueError) as exc:
        # the run itself will say what is wrong with its config; a plan is not refused for it
        return Estimate(None, **shape, backend=backend, sources=(), unknown=str(exc))  # type: ignore[arg-type]
    import_s = max((t.import_s for t in found.values()), default=0.0)
    wall = planning_s
    for stage in (s for s in stages if s):
        slots = max(1, min(workers, len(stage)))
        contention = max(1.0, slots / n_cores) if backend == "local" else 1.0
        run_seconds = []
        for c in stage:
            t = found[shape_key(c)]
            run_seconds.append(
                t.setup_s + c["derived"]["total_env_steps"] * t.s_per_env_step * contention
            )
        # workers start (imports) once; a later stage reuses them
        wall += schedule_wall(run_seconds, workers, import_s)
        import_s = 0.0
    labels = {
        f"{t.runs} earlier runs" if t.source == "history" else t.source for t in found.values()
    }
    return Estimate(
        wall_s=wall,
        **shape,  # type: ignore[arg-type]
        backend=backend,
        sources=tuple(sorted(labels)),
        first=len(stages[0]),
    )


def plan_estimate(
    plan: Plan,
    records: Path,
    *,
    workers: int,
    backend: str = "local",
    retry_failed: bool = False,
    planning_s: float = 0.0,
) -> Estimate:
    """The estimate of ``plan``: its runs not done under ``records``,
    the parent stage (when it is to do) first and alone, as launch runs it."""
    settled = {"done"} if retry_failed else {"done", "failed"}

    def to_do(run_dir: RunDir) -> bool:
        return run_dir.read_status_lenient().state not in settled

    # a value's runs differ in their seed only (ablate.spec.sweep.plan): one dump per value
    dumped: dict[str, dict[str, Any]] = {}
    todo = []
    for run in plan.runs:
        if to_do(RunDir(records / plan.sweep.name / run.run_id)):
            key = json.dumps(run.value, sort_keys=True)
            if key not in dumped:
                dumped[key] = run.record.config.model_dump(mode="json")
            todo.append(dict(dumped[key], seed=run.seed))
    parent = plan.parent
    first = []
    if parent is not None and to_do(parent.run_dir(records)):
        first.append(parent.record.config.model_dump(mode="json"))
    return estimate(
        todo,
        total=len(plan.runs) + (parent is not None),
        records=records,
        workers=workers,
        backend=backend,
        planning_s=planning_s,
        first=first,
    )
