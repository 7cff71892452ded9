"""``ablate launch`` of a foreign sweep: run the planned commands, then audit each run's dump.

Each run trains in a child process of the launcher (the trainer's own command, in its
run directory, output to ``worker.log``), at most ``workers`` at once, while the launcher
holds the run's lock (``ablate.run.journal.hold_run_lock``, the lock of ablate's runs).
On Ray (``backend="ray"``) the same ``_train`` is a Ray task of one CPU, which holds the
lock and is the child's parent; the launcher still audits and journals every outcome.
The child is killed with the launcher (Linux: PR_SET_PDEATHSIG), so a killed launch leaves
``running`` runs whose lock is free: a relaunch reruns them from scratch (their ``out/``
removed first). No trainer is resumed: rl-zoo3 (``-i``), rsl_rl under
mjlab (``--agent.resume``) could continue from a checkpoint, but a resumed run is not the
run its record describes, so ablate starts it again.

After a run exits 0 (and its ``evaluation.command``, where the sweep names one), the
launcher reads the trainer's dump with its adapter into ``record.json``, reads every
registered metric, and audits it (``ablate.trainers.sweep.audit``): against its plan and
against its paired arms' runs of the same seed. Outcomes (``foreign_status.json``):
``done``; ``failed`` (the trainer exited non-zero, or exited 0 without its dump or a
metric: the reason says which); ``drifted`` (the audit found a field that moved: the
reason names it; the report refuses the run). ``trained`` is a run that exited 0 and was
not audited yet (the launcher was killed in between): the next launch audits it without
training it. A done run is never trained again, and where the trainer resolves before
a run (Hydra), a planned run whose complete config is done in another sweep under the same
records is not trained either: its ``out/`` is copied and audited as this run's. When every run is done the study record
(``study.json``, the format of ``ablate import``, registered before the runs) is written,
and ``ablate report NAME`` reads it.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from contextlib import ExitStack
from dataclasses import dataclass, field
from datetime import UTC, datetime
from functools import partial
from pathlib import Path
from typing import Any

from ablate.io import RunDir, atomic_write_text
from ablate.run.worker import die_with_parent
from ablate.spec.loading import read_json_file
from ablate.trainers.record import (
    ForeignRecord,
    foreign_record_json,
    make_foreign_record,
    read_foreign_record,
)
from ablate.trainers.sweep.audit import (
    added_by_override,
    against_pair,
    against_plan,
    record_path,
)
from ablate.trainers.sweep.commands import OUT_DIR, dump_dir, fill_placeholders, read_dump
from ablate.trainers.sweep.plan import (
    PLANNED_FILE,
    STATUS_FILE,
    ForeignPlan,
    PlannedRun,
    design_lines,
    load_plan,
    plan_foreign,
    read_planned,
    write_plan,
)
from ablate.trainers.sweep.schema import seed_key_of

__all__ = ["LaunchSummary", "launch_foreign", "read_status"]

AUDIT_FILE = "audit.json"
LOG_FILE = "worker.log"
ATTEMPT_FILES = (OUT_DIR, LOG_FILE, "record.json", AUDIT_FILE)
DONE_STATES = ("done",)
NEEDS_YOU = ("failed", "drifted")
PROGRESS_S = 30.0  # seconds between progress lines: a line per run, not a stream


@dataclass
class LaunchSummary:
    sweep: str
    out_dir: Path
    states: dict[str, str] = field(default_factory=dict)  # run id -> state
    trained: list[str] = field(default_factory=list)
    reused: dict[str, str] = field(default_factory=dict)  # run id -> the done run it copied
    reasons: dict[str, str] = field(default_factory=dict)
    train_s: dict[str, float] = field(default_factory=dict)
    overhead_s: dict[str, float] = field(default_factory=dict)  # audit + metrics, per run
    wall_s: float = 0.0

    @property
    def exit_code(self) -> int:
        return 0 if all(s == "done" for s in self.states.values()) else 1

    def lines(self) -> list[str]:
        counts: dict[str, int] = {}
        for s in self.states.values():
            counts[s] = counts.get(s, 0) + 1
        out = [
            f"{self.sweep}: {len(self.states)} runs: "
            + ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
            + f"; trained now {len(self.trained)}, reused {len(self.reused)}; {self.wall_s:.1f} s"
        ]
        out += [f"{rid}: {self.states[rid]}: {why}" for rid, why in sorted(self.reasons.items())]
        if self.exit_code == 0:
            out.append(f"report: ablate report {self.sweep} --records {self.out_dir.parent}")
        return out

    def to_json(self) -> dict[str, Any]:
        return {
            "sweep": self.sweep,
            "states": self.states,
            "trained": self.trained,
            "reused": self.reused,
            "reasons": self.reasons,
            "train_s": self.train_s,
            "overhead_s": self.overhead_s,
            "wall_s": self.wall_s,
            "exit_code": self.exit_code,
        }


def read_status(run_dir: Path) -> dict[str, Any]:
    path = Path(run_dir) / STATUS_FILE
    if not path.is_file():
        return {"state": "planned"}
    data = read_json_file(path, what="foreign run status")
    return data if isinstance(data, dict) else {"state": "planned"}


def _write_status(run_dir: Path, **fields: Any) -> None:
    atomic_write_text(
        Path(run_dir) / STATUS_FILE, json.dumps(fields, indent=2, sort_keys=True) + "\n"
    )


def _last_line(log: Path) -> str:
    try:
        lines = [ln.strip() for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return lines[-1][:300] if lines else ""


def _run(argv: list[str], cwd: Path, log: Path, *, own_venv: bool = False) -> int:
    """Run ``argv`` in ``cwd``, output appended to ``log``; its exit code. ``own_venv``: the
    trainer lives in another environment (mjlab's, Isaac Lab's), which this one's PYTHONPATH must not
    reach."""
    env = {**os.environ, "CUDA_VISIBLE_DEVICES": os.environ.get("CUDA_VISIBLE_DEVICES", "")}
    env.setdefault("OMP_NUM_THREADS", "1")
    if own_venv:
        env.pop("PYTHONPATH", None)
    with open(log, "ab") as out:
        out.write(("$ " + " ".join(argv) + "\n").encode())
        out.flush()
        proc = subprocess.Popen(
            argv,
            cwd=cwd,
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=env,
            # only prctl (and a parent check), before exec
            preexec_fn=partial(die_with_parent, os.getpid()),  # noqa: PLW1509
        )
        return proc.wait()


def _clear_attempt(run_dir: Path) -> None:
    """Remove what an earlier attempt left (a link is removed, never followed); the caller
    holds the run's lock."""
    for name in ATTEMPT_FILES:
        p = run_dir / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()


def _train(plan: ForeignPlan, run_dir: Path, planned: PlannedRun, attempt: int) -> dict[str, Any]:
    """One attempt at one run, from scratch; the caller holds its lock."""
    from ablate.run.journal import hold_run_lock

    with hold_run_lock(RunDir(run_dir)) as claimed:
        if not claimed:
            return {"state": "busy"}
        _clear_attempt(run_dir)
        started = time.time()
        _write_status(
            run_dir, state="running", attempt=attempt, pid=os.getpid(), started_unix=started
        )
        log = run_dir / LOG_FILE
        own_venv = plan.content["kind"] in ("mjlab", "isaaclab")
        rc = _run(list(planned.command), run_dir, log, own_venv=own_venv)
        train_s = time.time() - started
        if rc != 0:
            why = f"the trainer exited {rc}: {_last_line(log) or 'no output'} (see {LOG_FILE})"
            _write_status(run_dir, state="failed", attempt=attempt, reason=why, train_s=train_s)
            return {"state": "failed", "reason": why, "train_s": train_s}
        evaluation = plan.content.get("evaluation")
        if evaluation:
            found = dump_dir(plan.sweep, run_dir)
            fill = {
                "seed": str(planned.seed),
                "run_dir": str(run_dir),
                "out_dir": str(found or run_dir / OUT_DIR),
            }
            rc = _run([fill_placeholders(a, fill) for a in evaluation], run_dir, log)
            if rc != 0:
                why = f"the evaluation exited {rc}: {_last_line(log) or 'no output'}"
                _write_status(run_dir, state="failed", attempt=attempt, reason=why, train_s=train_s)
                return {"state": "failed", "reason": why, "train_s": train_s}
        train_s = time.time() - started
        _write_status(run_dir, state="trained", attempt=attempt, train_s=train_s)
        return {"state": "trained", "train_s": train_s}


def _donor(plan: ForeignPlan, records: Path, planned: PlannedRun) -> Path | None:
    """A done run of another sweep under ``records`` with the same complete config (its
    planned hash: the composed config, so only where the trainer resolves before a run)."""
    if not plan.content["resolved_before_run"]:
        return None
    for other in sorted(Path(records).glob(f"*/*/{PLANNED_FILE}")):
        run_dir = other.parent
        if run_dir.parent.name == plan.name or read_status(run_dir).get("state") != "done":
            continue
        try:
            if read_planned(run_dir).planned_hash == planned.planned_hash:
                return run_dir
        except (OSError, ValueError, KeyError):
            continue
    return None


def _take(donor: Path, run_dir: Path) -> None:
    """Copy what a donor run trained (its ``out/`` and log) into ``run_dir``; the caller audits it."""
    from ablate.run.journal import hold_run_lock

    with hold_run_lock(RunDir(run_dir)) as claimed:
        if not claimed:
            return
        _clear_attempt(run_dir)
        shutil.copytree(donor / OUT_DIR, run_dir / OUT_DIR, symlinks=True)
        shutil.copyfile(donor / LOG_FILE, run_dir / LOG_FILE)
        _write_status(run_dir, state="trained", attempt=0, reused_from=str(donor), train_s=0.0)


def _metric_problem(plan: ForeignPlan, source: Path) -> str | None:
    from ablate.errors import UserError
    from ablate.trainers.metrics import metric_value

    analysis = plan.content["analysis"]
    for name in analysis["metrics"]:
        try:
            metric_value(source, name, analysis["json_metrics"])
        except UserError as err:
            return f"metric {name}: {err.message}"
    return None


def _audit(plan: ForeignPlan, run_dir: Path, planned: PlannedRun) -> dict[str, Any]:
    """Read the run's dump, its metrics, and audit it against its plan (pairs come later)."""
    from ablate.errors import UserError

    status = read_status(run_dir)
    kind = plan.content["kind"]
    base = {"attempt": status.get("attempt"), "train_s": status.get("train_s")}
    if "reused_from" in status:
        base["reused_from"] = status["reused_from"]
    source = dump_dir(plan.sweep, run_dir)
    if source is None:
        why = f"the trainer exited 0 but left no {kind} dump under {OUT_DIR}/"
        return {"state": "failed", "reason": why, **base}
    try:
        dump, dump_source = read_dump(plan.sweep, source)
        record = make_foreign_record(dump, source=dump_source)
    except UserError as err:
        return {"state": "failed", "reason": f"its dump does not read: {err}", **base}
    atomic_write_text(run_dir / "record.json", foreign_record_json(record))
    problem = _metric_problem(plan, source)
    if problem is not None:
        return {"state": "failed", "reason": f"the trainer exited 0 without {problem}", **base}
    found = against_plan(kind, planned, seed_key_of(plan.sweep.base.trainer), record)
    if kind == "isaaclab" and (run_dir / LOG_FILE).is_file():
        found += added_by_override(planned, (run_dir / LOG_FILE).read_text(errors="replace"))
    atomic_write_text(
        run_dir / AUDIT_FILE,
        json.dumps({"against_plan": found, "config_hash": record.config_hash}, indent=2) + "\n",
    )
    if found:
        return {
            "state": "drifted",
            "reason": "differs from its plan in " + "; ".join(found),
            **base,
        }
    return {"state": "done", **base}


def _pair_audit(plan: ForeignPlan, out: Path) -> dict[str, str]:
    """run id -> reason, for done runs whose record differs from a paired arm's run (same
    seed, another value) in a field besides the varied one and the seed."""
    kind = plan.content["kind"]
    varied = record_path(kind, plan.content["varied"])
    by_seed: dict[int, list[tuple[str, ForeignRecord]]] = {}
    for r in plan.runs:
        if (
            read_status(out / r.run_id).get("state") in ("done", "drifted")
            and (out / r.run_id / "record.json").is_file()
        ):
            by_seed.setdefault(r.seed, []).append((r.run_id, read_foreign_record(out / r.run_id)))
    ignore = tuple(plan.content.get("audit_ignore") or ())
    drifted: dict[str, str] = {}
    for rows in by_seed.values():
        for i, (a_id, a) in enumerate(rows):
            for b_id, b in rows[i + 1 :]:
                found = against_pair(a, b, varied, ignore)
                if found:
                    for me, other in ((a_id, b_id), (b_id, a_id)):
                        drifted.setdefault(
                            me, f"differs from its paired run {other} in " + "; ".join(found)
                        )
    return drifted


def launch_foreign(
    sweep_file: Path,
    *,
    seeds: int | None,
    budget: str | None,
    records: Path,
    workers: int = 1,
    retry_failed: bool = False,
    echo: Any = print,
    replan: bool = True,
    backend: str = "local",
    address: str | None = None,
    progress_s: float = PROGRESS_S,
) -> LaunchSummary:
    """Plan (or find the same plan), train what is not done, audit, write the study.

    ``replan=False``: run the plan on disk as it is (written by ``ablate plan``), without
    asking the trainer again; what moved since then is found by the audit of each dump.
    ``backend="ray"``: each run's training is a Ray task of one CPU (``address``: join that
    cluster; None: start a local instance of ``workers`` CPUs), joined before anything is
    written; the launcher audits and journals here as on the local pool.
    ``progress_s``: every that many seconds, one line per run in training (its last step of
    the analysis' TensorBoard tag); before training, the estimate from this sweep's runs.
    """
    started = time.monotonic()
    with ExitStack() as stack:
        train: Any = _train
        if backend == "ray":
            from ablate.run.ray_backend import RayCalls

            calls = stack.enter_context(RayCalls(max(1, workers), address=address))
            train = partial(_train_in_ray, calls)
        return _launch(sweep_file, seeds, budget, records, workers, retry_failed, echo,
                       replan, train, started, progress_s)  # fmt: skip


def _train_in_ray(
    calls: Any, plan: ForeignPlan, run_dir: Path, planned: PlannedRun, attempt: int
) -> dict[str, Any]:
    """``_train`` as a Ray task; a task whose process died is the run's failure, journalled
    here (the task could not): ``--retry-failed`` trains it again."""
    from ablate.run.ray_backend import RayTaskLost

    try:
        return calls.call(_train, plan, run_dir, planned, attempt)
    except RayTaskLost as err:
        why = f"{err} (see {LOG_FILE})"
        _write_status(run_dir, state="failed", attempt=attempt, reason=why)
        return {"state": "failed", "reason": why}


def _progress_tag(plan: ForeignPlan) -> str | None:
    """The TensorBoard tag of the analysis' first TensorBoard metric (None: JSON metrics only)."""
    analysis = plan.content["analysis"]
    for name in analysis["metrics"]:
        if name not in analysis["json_metrics"]:
            from ablate.trainers.metrics import parse_tb_metric

            return parse_tb_metric(name).tag
    return None


def progress_lines(plan: ForeignPlan, out: Path, run_ids: list[str]) -> list[str]:
    """One line per run of ``run_ids`` journalled ``running``: its seconds so far and the last
    step of the analysis' TensorBoard tag in its events so far."""
    from ablate.trainers.metrics import last_step

    tag = _progress_tag(plan)
    lines = []
    for run_id in run_ids:
        st = read_status(out / run_id)
        if st.get("state") != "running":
            continue
        line = (
            f"{run_id}: running {time.time() - float(st.get('started_unix') or time.time()):.0f} s"
        )
        if tag is not None:
            step = last_step(out / run_id / OUT_DIR, tag)
            line += f", {tag} not logged yet" if step is None else f", {tag} at step {step}"
        lines.append(line)
    return lines


def estimate_line(out: Path, to_train: int, workers: int) -> str:
    """The wall time of training ``to_train`` runs on ``workers``, from the mean ``train_s``
    of the runs of this sweep that trained before (reused ones excluded)."""
    seconds = []
    for path in sorted(Path(out).glob(f"*/{PLANNED_FILE}")):
        st = read_status(path.parent)
        if st.get("state") == "done" and "reused_from" not in st and st.get("train_s"):
            seconds.append(float(st["train_s"]))
    runs = f"{to_train} run{'s' if to_train != 1 else ''} to train"
    if not seconds:
        return f"estimate: {runs}; no calibration yet (no run of this sweep has trained)"
    mean = sum(seconds) / len(seconds)
    waves = -(-to_train // max(1, workers))
    return (
        f"estimate: {runs}, about {mean * waves:.0f} s on {workers} worker"
        f"{'s' if workers != 1 else ''} (the mean train_s, {mean:.1f} s, of {len(seconds)} "
        f"trained run{'s' if len(seconds) != 1 else ''} of this sweep)"
    )


def _launch(
    sweep_file: Path,
    seeds: int | None,
    budget: str | None,
    records: Path,
    workers: int,
    retry_failed: bool,
    echo: Any,
    replan: bool,
    train: Any,
    started: float,
    progress_s: float,
) -> LaunchSummary:
    if replan:
        plan = plan_foreign(sweep_file, seeds=seeds, budget=budget)
        out = write_plan(plan, records)
    else:
        plan = load_plan(sweep_file, records)
        out = Path(records) / plan.name
    summary = LaunchSummary(sweep=plan.name, out_dir=out)
    for line in design_lines(plan.content):  # what the design can show, before compute
        echo(line)
    todo: list[PlannedRun] = []
    to_audit: list[PlannedRun] = []
    for r in plan.runs:
        st = read_status(out / r.run_id)
        state = st.get("state")
        if state == "done":
            continue
        if state in NEEDS_YOU and not retry_failed:
            continue
        if state == "trained":
            to_audit.append(r)
        else:
            todo.append(r)
    audit_times: dict[str, float] = {}

    def audit_one(r: PlannedRun) -> None:
        t0 = time.monotonic()
        result = _audit(plan, out / r.run_id, planned=read_planned(out / r.run_id))
        _write_status(out / r.run_id, **result)
        audit_times[r.run_id] = time.monotonic() - t0
        echo(
            f"{r.run_id}: {result['state']}"
            + (f": {result['reason']}" if "reason" in result else "")
        )

    for r in list(todo):
        donor = _donor(plan, Path(records), r)
        if donor is not None:
            _take(donor, out / r.run_id)
            todo.remove(r)
            to_audit.append(r)
            summary.reused[r.run_id] = str(donor)
    for r in to_audit:
        audit_one(r)
    if todo:
        echo(estimate_line(out, len(todo), max(1, workers)))
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures: dict[Future[dict[str, Any]], PlannedRun] = {}
        for r in todo:
            attempt = int(read_status(out / r.run_id).get("attempt") or 0) + 1
            futures[pool.submit(train, plan, out / r.run_id, r, attempt)] = r
        pending = set(futures)
        shown = time.monotonic()
        while pending:
            finished, pending = wait(pending, timeout=progress_s, return_when=FIRST_COMPLETED)
            if time.monotonic() - shown >= progress_s:
                for line in progress_lines(plan, out, [futures[f].run_id for f in pending]):
                    echo(line)
                shown = time.monotonic()
            for f in finished:
                r = futures[f]
                result = f.result()
                if result["state"] == "trained":
                    summary.trained.append(r.run_id)
                    summary.train_s[r.run_id] = result["train_s"]
                    audit_one(r)
                elif result["state"] == "failed":
                    summary.trained.append(r.run_id)
                    echo(f"{r.run_id}: failed: {result['reason']}")
    t0 = time.monotonic()
    for run_id, why in _pair_audit(plan, out).items():
        st = read_status(out / run_id)
        if st.get("state") == "done":
            _write_status(out / run_id, **{**st, "state": "drifted", "reason": why})
            echo(f"{run_id}: drifted: {why}")
    pair_s = time.monotonic() - t0
    for r in plan.runs:
        st = read_status(out / r.run_id)
        summary.states[r.run_id] = st.get("state", "planned")
        if st.get("reason"):
            summary.reasons[r.run_id] = st["reason"]
        if r.run_id in audit_times:
            summary.overhead_s[r.run_id] = audit_times[r.run_id] + pair_s / len(plan.runs)
    if summary.exit_code == 0:
        write_study(plan, out)
    summary.wall_s = time.monotonic() - started
    return summary


def write_study(plan: ForeignPlan, out: Path) -> Path:
    """``study.json`` (``ablate.trainers.study``'s format) of a launched sweep whose runs are
    all done: its analysis the plan's, registered before the runs."""
    from ablate.trainers.study import (
        STUDY_FILE,
        STUDY_VERSION,
        Study,
        StudyAnalysis,
        analysis_hash,
        study_hash,
    )

    c = plan.content
    kind = c["kind"]
    records = [read_foreign_record(out / r.run_id) for r in plan.runs]
    analysis = StudyAnalysis(**c["analysis"])
    if analysis_hash(analysis) != c["analysis_hash"]:
        raise AssertionError("the plan's analysis does not hash as the study's")
    content: dict[str, Any] = {
        "study_version": STUDY_VERSION,
        "kind": records[0].kind,  # the adapter's (a command trainer's dump is plain)
        "sweep": c["sweep"],
        "varied": record_path(kind, c["varied"]),
        "seed_path": records[0].seed_path,
        "baseline": c["baseline"],
        "arms": [c["baseline"], *(v for v in c["values"] if v != c["baseline"])],
        "runs": [
            {
                "run_id": r.run_id,
                "value": r.value,
                "seed": r.seed,
                "config_hash": rec.config_hash,
                "source": rec.provenance.source,
            }
            for r, rec in zip(plan.runs, records, strict=True)
        ],
        "analysis": analysis.model_dump(mode="json"),
        "analysis_hash": c["analysis_hash"],
        "imported_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "plan_hash": c["plan_hash"],
    }
    content["study_hash"] = study_hash(content)
    Study.model_validate(content)
    path = out / STUDY_FILE
    atomic_write_text(path, json.dumps(content, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return path
