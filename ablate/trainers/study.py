"""An imported study: finished foreign runs gathered into a records dir as one sweep.

Layout (``ablate import DIR... --sweep NAME [--records DIR]``)::

    <records>/<NAME>/study.json            the study record (below), hashed
    <records>/<NAME>/<run_id>/record.json  one foreign record per run (ablate.trainers.record)
    <records>/<NAME>/study.lock.json       ``ablate lock <records>/<NAME>``: the drift gate's lock
    <records>/<NAME>/report/               ``ablate report NAME``: report.json, report.md

``study.json`` = ``{study_version, kind, sweep, varied, seed_path, baseline, arms, runs:
[{run_id, value, seed, config_hash, source}], analysis, analysis_hash, imported_utc,
study_hash}``; ``study_hash`` is sha256 of the canonical JSON of every other key, verified
on every read. ``analysis`` (hashed alone as ``analysis_hash``) is what the report tests:
``metrics`` (``TAG:REDUCTION`` TensorBoard scalars and ``FILE:KEY`` JSON values, see
:mod:`ablate.trainers.metrics`), ``baseline``, ``alpha``, ``alternative`` and
``registered: "after the runs"``: an imported study's analysis is never pre-registered.

A directory no adapter recognises whose subdirectories one does (a Hydra multirun's
sweep folder, a ``wandb/`` folder) stands for those subdirectories. Import finds the one
varied field: every run is diffed with the first (and, when two runs
differ from the first in different fields, with each other); the seed is not a varied
field; a set whose pairs differ in more than one field is refused with the diff. Arms are
the varied field's values (baseline: ``--baseline`` or the first run's), seeds the values
at each run's ``seed_path``. Nothing is written unless every run is accepted: the study is
built in a temporary folder beside its place and renamed into it.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from ablate.errors import UserError
from ablate.io import atomic_write_text
from ablate.spec.loading import read_json_file, validate_model
from ablate.spec.paths import ABSENT
from ablate.spec.record import RunInfo, Varied, canonical_json
from ablate.trainers.diff import ForeignDiff, diff_foreign, diff_lines, kinds_refusal
from ablate.trainers.record import (
    ForeignRecord,
    as_dump,
    make_foreign_record,
    read_foreign_record,
    subtree,
    without_paths,
    write_foreign_record,
)

__all__ = [
    "STUDY_FILE",
    "STUDY_VERSION",
    "ImportRefused",
    "Study",
    "StudyAnalysis",
    "StudyRun",
    "held_view",
    "import_runs",
    "is_study_dir",
    "read_study",
    "study_records",
]

STUDY_VERSION = 1
STUDY_FILE = "study.json"
REGISTERED: Literal["after the runs"] = "after the runs"


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class StudyAnalysis(_Frozen):
    metrics: tuple[str, ...] = Field(
        description="TAG:REDUCTION (TensorBoard) or FILE:KEY (JSON, given by --metric-json)"
    )
    json_metrics: tuple[str, ...] = Field(default=(), description="which of metrics are FILE:KEY")
    baseline: Any = Field(description="the arm (varied value) the others are compared with")
    alpha: float = Field(0.05, gt=0.0, lt=1.0)
    alternative: Literal["two-sided", "greater", "less"] = "two-sided"
    # "before the runs": a sweep ablate launched (ablate.trainers.sweep), its analysis
    # written in its plan before anything trained
    registered: Literal["after the runs", "before the runs"] = REGISTERED


class StudyRun(_Frozen):
    run_id: str
    value: Any
    seed: int
    config_hash: str
    source: str


class Study(_Frozen):
    study_version: int = STUDY_VERSION
    kind: str
    sweep: str
    varied: str
    seed_path: str
    baseline: Any
    arms: tuple[Any, ...]
    runs: tuple[StudyRun, ...]
    analysis: StudyAnalysis
    analysis_hash: str
    imported_utc: str
    plan_hash: str | None = None  # a launched sweep's: the plan.json it ran
    study_hash: str


def _sha(data: Any) -> str:
    return hashlib.sha256(canonical_json(data).encode("utf-8")).hexdigest()


def study_hash(data: dict[str, Any]) -> str:
    """sha256 of the canonical JSON of a study's content without ``study_hash``."""
    return _sha({k: v for k, v in data.items() if k != "study_hash"})


def analysis_hash(analysis: StudyAnalysis) -> str:
    return _sha(analysis.model_dump(mode="json"))


def is_study_dir(path: Path) -> bool:
    return (Path(path) / STUDY_FILE).is_file()


def read_study(study_dir: Path) -> Study:
    """Read and verify ``<records>/<sweep>/study.json``; tampering -> UserError."""
    file = Path(study_dir) / STUDY_FILE
    data = read_json_file(file, what="study record")
    if not isinstance(data, dict) or "study_hash" not in data:
        raise UserError("is not an imported study's record (no study_hash)", file=str(file))
    try:
        computed = study_hash(data)
    except ValueError as exc:
        raise UserError(f"cannot be hashed: {exc}", file=str(file)) from None
    if computed != data["study_hash"]:
        raise UserError(
            f"does not match the study's content (recorded {str(data['study_hash'])[:12]}, "
            f"computed {computed[:12]}): the study was changed after import; refusing it",
            file=str(file),
            field="study_hash",
        )
    study: Study = validate_model(Study, data, file=str(file))
    if analysis_hash(study.analysis) != study.analysis_hash:
        raise UserError(
            "does not match the analysis; refusing it", file=str(file), field="analysis_hash"
        )
    return study


def study_records(study_dir: Path, study: Study) -> list[ForeignRecord]:
    """Each run's record, verified, and bound to the study (its config hash and kind)."""
    out = []
    for run in study.runs:
        rec = read_foreign_record(Path(study_dir) / run.run_id)
        if rec.config_hash != run.config_hash or rec.kind != study.kind:
            raise UserError(
                f"is {rec.config_hash[:12]} ({rec.kind}), but the study imported "
                f"{run.config_hash[:12]} ({study.kind}); refusing it",
                file=str(Path(study_dir) / run.run_id / "record.json"),
                field="config_hash",
            )
        out.append(rec)
    return out


def bound_to_study(rec: ForeignRecord, file: Path) -> None:
    """An imported record (``<records>/<sweep>/<run_id>/record.json``) is its study's run:
    the study verifies and names this run id with this config hash."""
    study_dir = Path(file).parent.parent
    if rec.run is None:
        return
    if not is_study_dir(study_dir):
        raise UserError(
            f"is an imported run of study {rec.run.sweep!r}, but {study_dir} holds no {STUDY_FILE}",
            file=str(file),
        )
    study = read_study(study_dir)
    entry = next((r for r in study.runs if r.run_id == rec.run.run_id), None)
    if entry is None or entry.config_hash != rec.config_hash:
        raise UserError(
            f"is no run of the study in {study_dir / STUDY_FILE} (run id and config hash)",
            file=str(file),
        )


# --------------------------------------------------------------------------- import


@dataclass(frozen=True)
class ImportRefused(Exception):
    """A set of runs that is no single-field study: the lines to print, exit code 1."""

    lines: tuple[str, ...]


def _seed_free(result: ForeignDiff) -> list[str]:
    return [d.path for d in result.differences if not result.is_seed(d)]


def _refuse_pair(result: ForeignDiff, a: str, b: str, why: str) -> ImportRefused:
    return ImportRefused((why, *diff_lines(result, a, b)))


def find_varied(records: list[ForeignRecord], names: list[str]) -> str:
    """The one field the runs vary (the seed aside); ImportRefused with the diff otherwise."""
    first = records[0]
    varied: dict[str, int] = {}
    for i, rec in enumerate(records[1:], start=1):
        result = diff_foreign(first, rec)
        fields = _seed_free(result)
        if len(fields) > 1:
            raise _refuse_pair(
                result,
                names[0],
                names[i],
                f"refused: {names[i]} differs from {names[0]} in {len(fields)} fields besides "
                "the seed; an imported study varies one field",
            )
        for f in fields:
            varied.setdefault(f, i)
    if not varied:
        raise UserError(
            f"all {len(records)} runs hold the same config but for the seed: nothing is varied, "
            "so there are no arms to compare",
            file="ablate import",
        )
    if len(varied) > 1:
        (fa, ia), (fb, ib) = list(varied.items())[:2]
        result = diff_foreign(records[ia], records[ib])
        raise _refuse_pair(
            result,
            names[ia],
            names[ib],
            f"refused: the runs vary {len(varied)} fields ({', '.join(varied)}); "
            f"{names[ia]} and {names[ib]} differ in {fa} and {fb}",
        )
    path = next(iter(varied))
    if path.startswith(("provenance.", "derived.")) or path in ("provenance", "derived"):
        raise UserError(
            f"the runs differ in {path} alone (what ran or what the trainer completed, not a "
            "config field); an imported study varies one config field",
            file="ablate import",
        )
    return path


def parse_value(text: str) -> Any:
    """A --baseline VALUE as YAML reads it (``0.1`` a float, ``true`` a bool, else a string)."""
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def import_runs(
    dirs: list[Path],
    *,
    sweep: str,
    records: Path,
    metrics: list[str],
    json_metrics: list[str],
    baseline: str | None = None,
    alpha: float = 0.05,
    alternative: str = "two-sided",
) -> Path:
    """Import ``dirs`` as sweep ``sweep`` under ``records``; returns the study's folder.

    UserError for bad input (exit 2), ImportRefused for a set that is no one-field study
    (exit 1); in both cases nothing is written.
    """
    from ablate.spec.record import run_id_for
    from ablate.trainers.lookup import read_foreign_dir
    from ablate.trainers.metrics import parse_json_metric, parse_tb_metric

    if not sweep or not all(c.isalnum() or c in "-_." for c in sweep) or sweep.startswith("."):
        raise UserError(
            f"is {sweep!r}; a sweep name is letters, digits, '-', '_' and '.'", file="--sweep"
        )
    for m in metrics:
        parse_tb_metric(m)
    for m in json_metrics:
        parse_json_metric(m)
    if not metrics and not json_metrics:
        raise UserError(
            "names no metric; give --metric TAG:REDUCTION or --metric-json FILE:KEY (the "
            "analysis is registered at import)",
            file="ablate import",
        )
    out_dir = Path(records) / sweep
    if out_dir.exists():
        raise UserError(
            "already exists; an imported study is written once (remove it to re-import)",
            file=str(out_dir),
        )
    for d in dirs:
        if (Path(d) / "record.json").is_file():
            raise UserError(
                "holds a record.json: it is a run of ablate or one already imported, not a "
                "foreign run directory",
                file=str(d),
            )
    dirs = expand_runs(dirs)
    if len(dirs) < 2:
        raise UserError(f"names {len(dirs)} run(s); a study needs runs of two arms", file="DIR")
    read = [read_foreign_dir(Path(d)) for d in dirs]
    names = [str(d) for d in dirs]
    kinds = sorted({r.kind for r in read})
    if len(kinds) > 1:
        first = read[0].kind
        other = next(r.kind for r in read if r.kind != first)
        raise ImportRefused((kinds_refusal(first, other),))
    for name, rec in zip(names, read, strict=True):
        seed = rec.seed
        if rec.seed_path is None or not isinstance(seed, int) or isinstance(seed, bool):
            where = rec.seed_path or "no field named seed"
            raise UserError(
                f"has no integer seed ({where}: {seed!r}); an imported study groups runs by seed",
                file=name,
            )
    seed_paths = {r.seed_path for r in read}
    if len(seed_paths) > 1:
        raise UserError(
            f"the runs keep their seed in different fields ({', '.join(sorted(map(str, seed_paths)))})",
            file="ablate import",
        )
    varied = find_varied(read, names)
    values = [subtree(r.config, varied) for r in read]
    arms: list[Any] = []
    for v in values:
        if v is ABSENT:
            raise UserError(f"a run has no field {varied}", file="ablate import")
        if all(canonical_json(v) != canonical_json(a) for a in arms):
            arms.append(v)
    base = arms[0] if baseline is None else parse_value(baseline)
    if all(canonical_json(base) != canonical_json(a) for a in arms):
        raise UserError(
            f"is {baseline!r}, which is no arm; the arms ({varied}): "
            + ", ".join(repr(a) for a in arms),
            file="--baseline",
        )
    arms = [base, *(a for a in arms if canonical_json(a) != canonical_json(base))]
    seen: dict[str, str] = {}
    for name, rec, v in zip(names, read, values, strict=True):
        key = canonical_json([v, rec.seed])
        if key in seen:
            raise UserError(
                f"is arm {v!r} at seed {rec.seed}, as {seen[key]} is; a study holds each seed "
                "of an arm once",
                file=name,
            )
        seen[key] = name
    analysis = StudyAnalysis(
        metrics=tuple([*metrics, *json_metrics]),
        json_metrics=tuple(json_metrics),
        baseline=base,
        alpha=alpha,
        alternative=alternative,  # type: ignore[arg-type]
    )
    labelled = []
    runs = []
    for name, rec, v in zip(names, read, values, strict=True):
        run_id = run_id_for(sweep, v, rec.seed, rec.config_hash)
        info = RunInfo(run_id=run_id, sweep=sweep, varied=Varied(path=varied, value=v))
        labelled.append(make_foreign_record(as_dump(rec), source=Path(name), run=info))
        runs.append(
            StudyRun(
                run_id=run_id,
                value=v,
                seed=rec.seed,
                config_hash=rec.config_hash,
                source=rec.provenance.source,
            )
        )
    content = {
        "study_version": STUDY_VERSION,
        "kind": read[0].kind,
        "sweep": sweep,
        "varied": varied,
        "seed_path": read[0].seed_path,
        "baseline": base,
        "arms": arms,
        "runs": [r.model_dump(mode="json") for r in runs],
        "analysis": analysis.model_dump(mode="json"),
        "analysis_hash": analysis_hash(analysis),
        "imported_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    content["study_hash"] = study_hash(content)
    Study.model_validate(content)
    Path(records).mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{sweep}.importing-", dir=records))
    try:
        for rec in labelled:
            assert rec.run is not None
            (tmp / rec.run.run_id).mkdir()
            write_foreign_record(tmp / rec.run.run_id, rec)
        atomic_write_text(
            tmp / STUDY_FILE,
            json.dumps(content, indent=2, sort_keys=True, allow_nan=False) + "\n",
        )
        os.rename(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir


def expand_runs(dirs: list[Path]) -> list[Path]:
    """Each directory no adapter recognises but whose subdirectories one does (a Hydra
    multirun's sweep folder, a ``wandb/`` folder) stands for those subdirectories, sorted;
    symbolic links (``wandb/latest-run``) are skipped so that no run counts twice."""
    from ablate.trainers import detect_kind

    out: list[Path] = []
    for d in map(Path, dirs):
        if d.is_dir() and not (d / "record.json").exists() and detect_kind(d) is None:
            kids = sorted(
                c for c in d.iterdir() if c.is_dir() and not c.is_symlink() and detect_kind(c)
            )
            if kids:
                out.extend(kids)
                continue
        out.append(d)
    return out


# --------------------------------------------------------------------------- drift gate


def held_view(rec: ForeignRecord, varied: str) -> dict[str, Any]:
    """What nobody varied: the hashed view without the varied field, the seed, and the
    derived values restating either (the drift gate's lock holds it)."""
    view = rec.hashed_view()
    drop = [varied] + ([rec.seed_path] if rec.seed_path else [])
    view["config"] = without_paths(view["config"], drop)
    tails = {p.rsplit(".", 1)[-1] for p in drop}
    view["derived"] = {
        path: value
        for path, value in _flat_derived(rec.derived)
        if path.rsplit(".", 1)[-1].split("[")[0] not in tails
    }
    view["provenance"] = {"git": rec.provenance.git, "versions": rec.provenance.versions}
    return view


def _flat_derived(derived: dict[str, Any]) -> list[tuple[str, Any]]:
    from ablate.spec.paths import flatten

    return list(flatten(derived)) if derived else []
