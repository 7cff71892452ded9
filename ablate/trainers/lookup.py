"""Which record a command's RUN argument names: ablate's own, or a foreign run's.

:func:`load_run` is what ``diff`` and ``show`` call: a run directory (a record.json in it:
an ablate or an imported foreign record, told apart by ``kind``; none: the first adapter
that recognises the directory reads it), a record.json, a run id under the records dir,
an ablate run-spec YAML (every top-level key a run-spec field; a sweep YAML, with ``vary``,
is refused as ablate refuses it) or, for any other YAML or JSON file, the ``plain`` adapter.
"""

from __future__ import annotations

from pathlib import Path

from ablate.errors import UserError
from ablate.spec.loading import MAX_RECORD_BYTES, read_json_file
from ablate.spec.record import RunRecord
from ablate.trainers.record import (
    RECORD_FILE,
    ForeignRecord,
    foreign_from_dict,
    is_foreign_data,
    make_foreign_record,
)

AnyRecord = RunRecord | ForeignRecord

__all__ = ["AnyRecord", "kind_of", "load_run", "read_any_record", "read_foreign_dir"]


def kind_of(record: AnyRecord) -> str:
    """The trainer a record is of: ``ablate`` for ablate's own."""
    return record.kind if isinstance(record, ForeignRecord) else "ablate"


def read_any_record(file: Path) -> AnyRecord:
    """A record.json, verified: foreign when it has ``kind``, else ablate's."""
    from ablate.spec.record import read_record

    if file.is_symlink():
        raise UserError(
            "is a symbolic link; a record is read only from a regular file in its run directory",
            file=str(file),
        )
    data = read_json_file(file, what="record.json", limit=MAX_RECORD_BYTES)
    if is_foreign_data(data):
        return foreign_from_dict(data, file=str(file))
    return read_record(file)


def read_foreign_dir(
    path: Path, *, kind: str | None = None, seed_path: str | None = None
) -> ForeignRecord:
    """A foreign run directory (or plain config file) read through its adapter, not written.

    ``seed_path``: where the seed is, as a record declared it (a plain dump's seed is the
    key its sweep names, not the plain adapter's guess); None: the adapter's own."""
    from ablate.trainers import ADAPTER_MODULES, adapter, detect_kind

    found = kind or detect_kind(path)
    if found is None:
        raise UserError(
            "is no run directory any adapter recognises (kinds: "
            f"{', '.join(ADAPTER_MODULES)}) and holds no record.json",
            file=str(path),
        )
    dump = adapter(found).read(path)
    if seed_path is not None:
        from dataclasses import replace

        dump = replace(dump, seed_path=seed_path)
    return make_foreign_record(dump, source=path)


def _is_run_spec(path: Path) -> bool:
    from ablate.spec.schema import RunSpec
    from ablate.trainers.dump_yaml import load_dump_yaml

    data = load_dump_yaml(path, what="YAML file")
    if isinstance(data, dict) and "vary" in data:  # an ablate sweep: load_comparable refuses it
        return True
    return isinstance(data, dict) and bool(data) and set(data) <= set(RunSpec.model_fields)


def load_run(target: str, *, records_dir: Path) -> AnyRecord:
    """The record ``target`` names (see the module docstring); UserError otherwise."""
    from ablate.spec.diff import load_comparable

    path = Path(target)
    if path.is_dir():
        if (path / RECORD_FILE).is_file():
            return read_any_record(path / RECORD_FILE)
        return read_foreign_dir(path)
    if path.is_file():
        if path.suffix in (".yaml", ".yml"):
            if _is_run_spec(path):
                return load_comparable(target, records_dir=records_dir)
            return read_foreign_dir(path, kind="plain")
        if path.suffix == ".json":
            data = read_json_file(path, what="JSON file", limit=MAX_RECORD_BYTES)
            if isinstance(data, dict) and {"config", "config_hash", "provenance"} <= set(data):
                return read_any_record(path)
            return read_foreign_dir(path, kind="plain")
        return read_any_record(path)
    if "/" not in target and target:
        matches = sorted(Path(records_dir).glob(f"*/{target}/{RECORD_FILE}"))
        if len(matches) == 1:
            return read_any_record(matches[0])
    return load_comparable(target, records_dir=records_dir)
