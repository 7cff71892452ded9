"""Progress of a sweep, read from disk: the same table for the live view and ``ablate status``.

Everything shown comes from the run directories (``status.json`` the trainer keeps
current, ``record.json`` for totals), so a view of a sweep launched elsewhere, or on
another node, or by a launcher that died, shows the same thing.
"""

from __future__ import annotations

import json
import stat
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, TextIO

from ablate.errors import UserError
from ablate.io import (
    RECORD_MAX_BYTES,
    BrokenFile,
    RunDir,
    UnreadableFile,
    peek_json,
    read_bounded,
    read_small_json,
)
from ablate.run.journal import display

#: ``<records>/<sweep>/parents.json``: per parent id, whether this sweep's launch trained it.
PARENTS_NOTE = "parents.json"
PARENTS_DIR = "_parents"  # = ablate.spec.stage.PARENTS_DIR (not imported: no pydantic here)
#: ``<records>/<sweep>/analysis_journal.json`` (= ablate.rundir.analysis_journal.JOURNAL):
#: every launch notes the run ids it planned there, so a run dir deleted since is counted
JOURNAL = "analysis_journal.json"
JOURNAL_MAX_BYTES = 64 << 20
#: states of a run that is done and verified; ``ablate status`` exits 0 only when every
#: planned run is in one
SETTLED = ("done", "reused")
#: states that a launch carries on from without a user: ``ablate status`` exits 3 while
#: a run is in one and none needs a user
UNDER_WAY = ("planned", "waiting", "running", "interrupted")
#: states after which a run needs a user (retry, relaunch, a fixed parent, its files back,
#: read access): ``ablate status`` exits 1 when any run is in one of these, or in a state
#: this module does not know, so a script or CI job that polls it notices
UNHEALTHY = ("failed", "corrupt", "blocked", "missing", "unreadable", "deleted")
#: every state, in the order counts are shown
STATES = (*UNDER_WAY, *SETTLED, *UNHEALTHY)
#: what a done run's evaluation is: ``evaluated`` (eval.json bound to the run, eval.mcap of
#: its recorded sha256), ``corrupt`` (either fails that), None (not evaluated)
EvalState = str | None


@dataclass(frozen=True)
class RunProgress:
    """One run as a reader sees it. ``env_steps`` counts those done, of ``env_steps_total``."""

    run_id: str
    state: (
        str  # journal.DisplayState, or reused / waiting (for its parent) / blocked (parent failed)
    )
    iteration: int
    iterations: int | None
    fps: float | None
    level: int | None
    env_steps: int
    env_steps_total: int | None
    reason: str | None
    attempt: int | None
    #: a done run's evaluation (``evaluated``, ``corrupt``; None: none, or not looked at)
    eval: EvalState = None
    eval_reason: str | None = None

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class SweepProgress:
    """All runs of one sweep; ``eta_s`` from the measured fps of the runs now running."""

    sweep: str
    runs: tuple[RunProgress, ...]
    eta_s: float | None

    @property
    def total(self) -> int:
        return len(self.runs)

    def count(self, state: str) -> int:
        return sum(r.state == state for r in self.runs)

    @property
    def states(self) -> tuple[str, ...]:
        """Every known state, then any other a row holds (each counted; none dropped)."""
        others = sorted({r.state for r in self.runs} - set(STATES))
        return (*STATES, *others)

    @property
    def unhealthy(self) -> tuple[RunProgress, ...]:
        """Runs that will not finish without a user's action (a state of UNHEALTHY, or one not
        known here), and done runs whose evaluation does not verify."""
        known = (*SETTLED, *UNDER_WAY)
        return tuple(r for r in self.runs if r.state not in known or r.eval == "corrupt")

    @property
    def settled(self) -> bool:
        """Whether every run is done (or reused) and verified."""
        return all(r.state in SETTLED for r in self.runs)

    @property
    def exit_code(self) -> int:
        """``ablate status``'s: 0 every run done and verified, 1 any needs a user, 3 under way."""
        if self.unhealthy:
            return 1
        return 0 if self.settled else 3

    def to_json(self) -> dict[str, Any]:
        counts = {s: self.count(s) for s in self.states}
        return {
            "sweep": self.sweep,
            "total": self.total,
            **counts,
            "evaluated": sum(r.eval == "evaluated" for r in self.runs),
            "eval_corrupt": sum(r.eval == "corrupt" for r in self.runs),
            "eta_s": self.eta_s,
            "runs": [r.to_json() for r in self.runs],
        }


_TOTALS_CACHE: dict[Path, tuple[int | None, int | None]] = {}


def _totals(run: RunDir) -> tuple[int | None, int | None]:
    """(iterations, total env steps) from the record; records are immutable, so cached."""
    if run.path not in _TOTALS_CACHE:
        try:
            config = peek_json(run.record, what="record.json")["config"]
            budget = config.get("budget", {})
            iterations = budget.get("iterations")
            total = config.get("derived", {}).get("total_env_steps")
            if total is None and iterations is not None:
                total = iterations * budget.get("n_envs", 0) * budget.get("rollout_steps", 0)
            _TOTALS_CACHE[run.path] = (iterations, total)
        except (OSError, ValueError, KeyError, TypeError):
            # a child planned before children had records; its status says its size
            status = run.read_status_lenient()
            return (status.iterations, status.env_steps_total)
    return _TOTALS_CACHE[run.path]


_PENDING_CACHE: dict[Path, tuple[tuple[int, int], bool]] = {}


def stage_pending(run: RunDir) -> bool:
    """Whether ``run`` is a child whose parent checkpoint is not bound yet (or has no record).

    Read from record.json as JSON (no pydantic here); cached while the file keeps its size
    and mtime, since binding rewrites it once.
    """
    try:
        st = run.record.stat()
    except OSError:
        return True
    key = (st.st_size, st.st_mtime_ns)
    cached = _PENDING_CACHE.get(run.path)
    if cached is not None and cached[0] == key:
        return cached[1]
    try:
        text = read_bounded(run.record, limit=RECORD_MAX_BYTES, what="record.json")
        transfers = json.loads(text)["config"].get("transfer") or []
        pending = any(
            isinstance(t, dict) and t.get("parent") and t.get("checkpoint_sha256") is None
            for t in transfers
        )
    except (OSError, UserError, ValueError, KeyError, TypeError, AttributeError):
        pending = False  # an unreadable record is the integrity chain's to name
    _PENDING_CACHE[run.path] = (key, pending)
    return pending


def _gone(run: RunDir) -> tuple[str, str] | None:
    """(state, why) where the run dir itself is not there to read: ``deleted``, or
    ``unreadable`` where something else has its name (None: it is a directory)."""
    try:
        mode = run.path.stat().st_mode
    except FileNotFoundError:
        return "deleted", (
            f"{run.path}: is gone, though the sweep planned it (its {JOURNAL} or a child names it); "
            "launch the sweep again to plan and run it"
        )
    except OSError:
        return None  # the sweep dir cannot be searched: verify says unreadable
    if not stat.S_ISDIR(mode):
        return "unreadable", f"{run.path}: is not a directory; a run directory is one"
    return None


def run_progress(
    run: RunDir, *, reused_parent: bool = False, with_eval: bool = False
) -> RunProgress:
    """One row; ``with_eval``: a done run's eval.json and eval.mcap are verified too."""
    gone = _gone(run)
    status = run.read_status_lenient()
    if gone is not None:
        state, why = gone
    elif status.state == "planned" and status.parent and stage_pending(run):
        state, why = "waiting", None  # a child whose record waits for its parent's checkpoint
    else:
        state, why = display(run, cached=True)
    if state == "done" and (status.reused_from or reused_parent):
        state = "reused"
    iterations, total = _totals(run)
    iterations = status.iterations or iterations
    iteration = status.iteration or 0
    if state == "done" and iterations is not None:
        iteration = iterations
    steps = 0
    if total is not None and iterations:
        finished = state in ("done", "reused")
        steps = total if finished else int(total * min(iteration, iterations) / iterations)
    if state in ("done", "reused") and iterations is not None:
        iteration = iterations
    label = run.path.name
    if run.path.parent.name == PARENTS_DIR:
        label = f"{PARENTS_DIR}/{label}"
    return RunProgress(
        run_id=label,
        state=state,
        iteration=iteration,
        iterations=iterations,
        fps=status.fps,
        level=status.level,
        env_steps=steps,
        env_steps_total=total,
        reason=one_line(why) if state not in (*SETTLED, *UNDER_WAY) else None,
        attempt=status.attempt,
        **(_evaluation(run) if with_eval and state in SETTLED else {}),
    )


def _evaluation(run: RunDir) -> dict[str, Any]:
    """A done run's ``eval`` and ``eval_reason``: its eval.json checked against the run and
    eval.mcap against the sha256 eval.json binds (:func:`ablate.rundir.binding.verified_eval`)."""
    from ablate.errors import UserError
    from ablate.rundir.binding import verified_eval
    from ablate.rundir.verify import verify_done

    try:
        found = verified_eval(run, verify_done(run, cached=True))
    except UserError as err:
        return {"eval": "corrupt", "eval_reason": one_line(str(err))}
    return {"eval": None if found is None else "evaluated"}


def one_line(reason: str | None, limit: int = 1000) -> str | None:
    """A reason as one display line (a trainer's reason may carry a tensor dump).

    The limit is generous on purpose: a refusal names a file by its absolute path, and a
    cut that falls inside the path or just after it drops what is wrong with the file.
    """
    if reason is None:
        return None
    first = reason.strip().splitlines()[0] if reason.strip() else ""
    return first if len(first) <= limit else first[: limit - 3] + "..."


def sweep_progress(
    sweep: str, runs: list[RunDir], *, workers: int | None = None, with_eval: bool = False
) -> SweepProgress:
    """Rows in ``runs`` order. A parent's row says ``reused`` where this sweep did not train it;
    a waiting child's says ``blocked`` once its parent has failed. ``with_eval``: see
    :func:`run_progress` (``ablate status``; the live view of a launch does not)."""
    note = _parents_note(runs, sweep)
    views = []
    for r in runs:
        is_parent = r.path.parent.name == PARENTS_DIR
        entry = note.get(r.path.name)
        reused = (
            is_parent and isinstance(entry, dict) and entry.get("trained_by_this_sweep") is False
        )
        views.append(run_progress(r, reused_parent=reused, with_eval=with_eval))
    parent_failed = any(
        v.state == "failed" for v in views if v.run_id.startswith(PARENTS_DIR + "/")
    )
    if parent_failed:
        views = [replace(v, state="blocked") if v.state == "waiting" else v for v in views]
    rows = tuple(views)
    return SweepProgress(sweep, rows, _eta(rows, workers))


def _parents_note(runs: list[RunDir], sweep: str) -> dict[str, Any]:
    for r in runs:
        if r.path.parent.name == sweep:
            note = peek_json(r.path.parent / PARENTS_NOTE, what=PARENTS_NOTE)
            return note if isinstance(note, dict) else {}
    return {}


def _eta(views: tuple[RunProgress, ...], workers: int | None) -> float | None:
    todo = [
        v for v in views if v.state in ("planned", "waiting", "running", "interrupted", "corrupt")
    ]
    if not todo:
        return 0.0
    running = [v for v in views if v.state == "running" and v.fps]
    if not running:
        return None
    # The running runs' summed fps is the sweep's throughput while every worker is busy.
    per_run = sum(v.fps or 0.0 for v in running) / len(running)

    def left(rows: list[RunProgress]) -> float:
        return sum((v.env_steps_total or 0) - v.env_steps for v in rows)

    # A parent stage runs alone (its children wait for its checkpoint): its steps take one
    # slot's time, and only then do the children share the workers.
    parent = [v for v in todo if v.run_id.startswith(PARENTS_DIR + "/")]
    children = [v for v in todo if v not in parent]
    slots = min(workers or len(running), len(children)) if children else 1
    return left(parent) / per_run + left(children) / (per_run * max(slots, 1))


def runs_in(records: Path, sweep: str, values: tuple[Any, ...] | None = None) -> list[RunDir]:
    """Every run directory of ``sweep`` on disk, in plan order.

    Plan order is the order ``plan_sweep`` makes (value-major, then seed), per
    materialisation: runs are grouped by when their records were written (one plan's
    records share a provenance time), then by the varied value's place in ``values``
    (the sweep file's order; without it, sorted), then seed.
    """
    root = records / sweep
    if not root.is_dir():
        return []
    try:
        entries = sorted(root.iterdir())
    except OSError as exc:
        raise UnreadableFile(
            f"cannot be listed ({exc.strerror}); ablate needs read access to a sweep's folder",
            file=str(root),
        ) from None
    # children waiting for their parent have a status.json and no record yet; a folder
    # that cannot be looked into may be a run: it is shown, as unreadable
    on_disk = [p for p in entries if is_run_dir(p)]
    named = {p.name for p in on_disk}
    dirs = on_disk + [root / i for i in sorted(planned_ids(root)) if i not in named]
    keys = {p: _plan_key(p) for p in dirs}
    order = [_canonical(v) for v in values] if values is not None else []
    for _, value, _ in sorted(keys.values()):
        if value not in order:
            order.append(value)
    return [
        RunDir(p)
        for p in sorted(
            dirs, key=lambda p: (keys[p][0], order.index(keys[p][1]), keys[p][2], p.name)
        )
    ]


def is_run_dir(path: Path) -> bool:
    """Whether a sweep folder's entry is a run directory: it holds a record or a status, or
    it is a folder that cannot be looked into."""
    try:
        if not path.is_dir():
            return False
        return (path / "record.json").exists() or (path / "status.json").exists()
    except PermissionError:
        return True


def planned_ids(sweep_dir: Path) -> set[str]:
    """The run ids every launch of the sweep planned, from its journal (empty without one).

    A journal that cannot be read is refused (BrokenFile naming it): without it, a deleted
    run dir would go uncounted.
    """
    try:
        doc = read_small_json(sweep_dir / JOURNAL, limit=JOURNAL_MAX_BYTES, what="analysis journal")
    except FileNotFoundError:
        return set()
    entries = doc.get("entries") if isinstance(doc, dict) else None
    if not isinstance(entries, list):
        raise BrokenFile(
            "is not an ablate analysis journal (no entries list)", file=str(sweep_dir / JOURNAL)
        )
    return {
        i
        for e in entries
        if isinstance(e, dict) and isinstance(e.get("run_ids"), list)
        for i in e["run_ids"]
        if isinstance(i, str) and i and "/" not in i and i not in (".", "..")
    }


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


def _plan_key(run_dir: Path) -> tuple[str, str, int]:
    """(when the record was written, the varied value as JSON, seed) from record.json."""
    try:
        record = peek_json(run_dir / "record.json", what="record.json")
        if not isinstance(record, dict):
            return ("", _canonical(None), 0)
        varied = (record.get("run") or {}).get("varied") or {}
        return (
            str(record["provenance"]["created_utc"]),
            _canonical(varied.get("value")),
            int(record["config"].get("seed") or 0),
        )
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return ("", _canonical(None), 0)


def parents_of(records: Path, runs: list[RunDir]) -> list[RunDir]:
    """The parent stages the runs name (``status.json`` ``parent``), each once, in order."""
    seen: list[str] = []
    for r in runs:
        parent = r.read_status_lenient().parent
        if parent is not None and parent not in seen:
            seen.append(parent)
    # a parent named but not on disk is shown, as deleted: its children cannot start
    return [RunDir(records / p) for p in seen if ".." not in Path(p).parts]


# --------------------------------------------------------------------------- rendering


def _fmt_duration(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"


_STYLE = {
    "done": "green",
    "failed": "red",
    "running": "cyan",
    "interrupted": "yellow",
    "corrupt": "magenta",
    "planned": "dim",
    "reused": "green",
    "waiting": "dim",
    "blocked": "red",
    "missing": "red",
    "unreadable": "red",
    "deleted": "red",
}


def render_table(progress: SweepProgress) -> Any:
    """A rich renderable: one row per run, done of total and the ETA, then each failure's reason."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    # Text objects, never markup: a state or a run id is shown as it is, whatever it holds
    table = Table(title=f"sweep {progress.sweep}", caption=summary_line(progress), expand=False)
    table.add_column("run", no_wrap=True)
    table.add_column("state", no_wrap=True, min_width=11)
    for name in ("iteration", "fps", "level"):
        table.add_column(name, no_wrap=True, justify="right")
    for r in progress.runs:
        total = "?" if r.iterations is None else str(r.iterations)
        table.add_row(
            Text(r.run_id),
            Text(r.state, style=_STYLE.get(r.state, "")),
            f"{r.iteration}/{total}",
            "" if r.fps is None else f"{r.fps:,.0f}",
            "" if r.level is None else str(r.level),
        )
    reasons = [
        Text.assemble((r.state, _STYLE.get(r.state, "")), f" {r.run_id}: {r.reason}")
        for r in progress.runs
        if r.reason is not None
    ] + [
        Text.assemble(("eval corrupt", "magenta"), f" {r.run_id}: {r.eval_reason}")
        for r in progress.runs
        if r.eval == "corrupt"
    ]
    return Group(table, *reasons)


def summary_line(progress: SweepProgress) -> str:
    done = progress.count("done") + progress.count("reused")
    parts = [f"{done}/{progress.total} done"]
    for state in progress.states:
        if state not in ("done", "planned", "waiting") and progress.count(state):
            parts.append(f"{progress.count(state)} {state}")
    for eval_state, says in (("evaluated", "evaluated"), ("corrupt", "with a corrupt eval")):
        n = sum(r.eval == eval_state for r in progress.runs)
        if n:
            parts.append(f"{n} {says}")
    if any(progress.count(s) for s in ("planned", "waiting", "running", "interrupted")):
        parts.append(f"ETA {_fmt_duration(progress.eta_s)}")
    return ", ".join(parts)


class PlainLog:
    """Log lines for a non-terminal: each state change once, and a progress line every ``every_s``.

    The first update prints one summary line, not a line per run (a sweep of a hundred
    planned runs is one line). A run seen ``planned`` (or ``interrupted``) and next seen
    ``done`` or ``failed`` ran in between, however short: its ``running`` line is printed
    first, so every run that ran has one.
    """

    def __init__(self, stream: TextIO | None = None, every_s: float = 30.0) -> None:
        self.stream = stream or sys.stdout
        self.every_s = every_s
        self._last: dict[str, str] | None = None
        self._last_progress = time.monotonic()

    def update(self, progress: SweepProgress) -> None:
        now = time.monotonic()
        periodic = now - self._last_progress >= self.every_s
        if self._last is None:
            self._last = {r.run_id: r.state for r in progress.runs}
            self._print(f"ablate: sweep {progress.sweep}: {summary_line(progress)}")
            for r in progress.runs:
                if r.state == "running":
                    self._line(r)
            return
        for r in progress.runs:
            before = self._last.get(r.run_id)
            # a child whose parent finished goes waiting -> planned: nothing ran yet
            if before != r.state and r.state != "planned":
                if r.state in ("done", "failed") and before in (
                    "planned",
                    "interrupted",
                    "waiting",
                ):
                    self._line(r, state="running", iteration=False)
                self._line(r)
            elif periodic and r.state == "running":
                self._line(r)
            self._last[r.run_id] = r.state
        if periodic:
            self._last_progress = now
            self._print(f"ablate: {summary_line(progress)}")

    def _print(self, line: str) -> None:
        print(line, file=self.stream, flush=True)

    def _line(self, r: RunProgress, *, state: str | None = None, iteration: bool = True) -> None:
        total = "?" if r.iterations is None else r.iterations
        extra = f" iteration {r.iteration}/{total}" if iteration else ""
        if r.fps and iteration:
            extra += f" fps {r.fps:.0f}"
        if r.level is not None and iteration:
            extra += f" level {r.level}"
        if r.reason and state is None:
            extra += f": {r.reason}"
        self._print(f"ablate: {r.run_id} {state or r.state}{extra}")


class LiveView:
    """The rich live table on a terminal, :class:`PlainLog` lines otherwise, nothing with ``quiet``."""

    def __init__(self, *, quiet: bool = False, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stdout
        self.quiet = quiet
        self.tty = self.stream.isatty()
        self._live: Any = None
        self._plain = PlainLog(self.stream)

    def __enter__(self) -> LiveView:
        if not self.quiet and self.tty:
            from rich.console import Console
            from rich.live import Live

            self._live = Live(
                console=Console(file=self.stream), refresh_per_second=2, transient=False
            )
            self._live.__enter__()
        return self

    def update(self, progress: SweepProgress) -> None:
        if self.quiet:
            return
        if self._live is not None:
            self._live.update(render_table(progress))
        else:
            self._plain.update(progress)

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.__exit__(None, None, None)
