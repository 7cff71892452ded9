"""rl-zoo3 run directories: ``config.yml`` + ``args.yml``, completed from the saved model.

``python -m rl_zoo3.train --algo ALGO --env ENV -f LOG`` saves one run in
``LOG/ALGO/ENV_N/`` (ENV with ``/`` as ``-``)::

    ENV_N/ENV/config.yml    the zoo's hyperparameters (overrides applied), an OrderedDict tag
    ENV_N/ENV/args.yml      every command-line argument, an OrderedDict tag
    ENV_N/ENV/command.txt   the command line
    ENV_N/ENV.zip           the saved model; its ``data`` entry is JSON: the algorithm's
                            whole parameter set, SB3 defaults included

``config`` is ``{"hyperparams": config.yml, "args": args.yml}``. ``config.yml`` shows the
yaml's ``n_timesteps`` even when ``-n`` replaced it: the budget that ran is
``args.n_timesteps`` when set (> 0), and ``hyperparams.n_timesteps`` is then ignored.

``derived`` is the model's ``data`` parameters that neither yaml holds (SB3's defaults:
``vf_coef``, ``max_grad_norm``, ``normalize_advantage``, ...), so every number the trainer
used is in the record. Values SB3 could not write as JSON are base64 cloudpickles there:
they are never decoded; only the JSON attributes SB3 wrote beside them (a schedule's
``val``, a space's ``low``/``high``) are kept, with the ``:type:`` string.
Left out of ``derived``: what restates a yaml field (``_total_timesteps``, the budget;
``lr_schedule``, built from ``learning_rate``) and the learner's state at save time
(counters, the last observation, episode buffers, the start time).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import zipfile
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.trainers.base import ForeignDump, IgnoredField
from ablate.trainers.dump_yaml import MAX_DUMP_BYTES, load_dump_yaml

__all__ = ["ADAPTER", "RlZoo3Adapter"]

#: The tags rl-zoo3's yaml.dump writes: the OrderedDicts, and tuples of hyperparameters
#: such as ``train_freq: (1, "episode")``.
_TAGS = ("python/object/apply:collections.OrderedDict", "python/tuple")

#: A string SB3 wrote as ``str(obj)`` that carries a memory address changes every run.
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")

_ARGS_IGNORED: tuple[tuple[str, str], ...] = (
    ("log_folder", "where the run was saved (-f), a location"),
    ("tensorboard_log", "where TensorBoard events were written (-tb), a location"),
    ("uuid", "adds a random suffix to the run directory's name, a label"),
    ("hyperparams", "the -params overrides, already applied in config.yml (hyperparams.*)"),
    ("conf_file", "where the hyperparameters were read from; their values are hyperparams.*"),
    ("device", "where the networks were computed, not what; results can differ across devices"),
    ("verbose", "console output only"),
    ("progress", "a progress bar only"),
    ("track", "W&B tracking on or off, a label"),
    ("wandb_project_name", "a W&B label"),
    ("wandb_entity", "a W&B label"),
    ("wandb_group", "a W&B label"),
    ("wandb_tags", "W&B labels"),
)

#: ``data`` entries that restate a yaml field: the budget that ran (args.n_timesteps, else
#: hyperparams.n_timesteps) and the schedule SB3 builds from hyperparams.learning_rate.
_RESTATED = frozenset({"_total_timesteps", "lr_schedule"})

#: ``data`` entries that are the learner's state when it was saved, not its parameters
#: (counters, the last observation, episode buffers, the start time): left out of ``derived``.
_TRAINING_STATE = frozenset(
    {
        "num_timesteps",
        "_num_timesteps_at_start",
        "start_time",
        "_episode_num",
        "_current_progress_remaining",
        "_n_updates",
        "_last_obs",
        "_last_episode_starts",
        "_last_original_obs",
        "ep_info_buffer",
        "ep_success_buffer",
    }
)


#: The package lines of the model's system_info.txt kept in provenance (not OS, GPU).
_VERSIONED = frozenset(
    {"Python", "Stable-Baselines3", "PyTorch", "Numpy", "Cloudpickle", "Gymnasium"}
)


def _params_dir(run_dir: Path) -> Path | None:
    """The one ``ENV/`` subdirectory holding both yamls, beside its ``ENV.zip``."""
    try:
        found = [
            d
            for d in run_dir.iterdir()
            if d.is_dir() and (d / "config.yml").is_file() and (d / "args.yml").is_file()
        ]
    except OSError:
        return None
    return found[0] if len(found) == 1 else None


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _finite(value: Any) -> Any:
    """JSON values with non-finite floats as their names (ablate hashes finite numbers only)."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def _json_part(value: Any) -> Any:
    """A ``data`` value without its cloudpickle: the ``:type:`` and the JSON attributes SB3
    wrote beside it, less dunders (but ``__module__``) and address-bearing reprs."""
    if not (isinstance(value, dict) and ":serialized:" in value):
        return _finite(value)
    kept: dict[str, Any] = {}
    for key, item in value.items():
        if key == ":serialized:":
            continue
        if key.startswith("__") and key.endswith("__") and key != "__module__":
            continue
        if isinstance(item, str) and _ADDRESS.search(item):
            continue
        kept[key] = _finite(item)
    return kept


def _system_info(archive: zipfile.ZipFile) -> dict[str, str]:
    """``system_info.txt``'s ``- Name: version`` lines (SB3, PyTorch, Numpy, Gymnasium, ...)."""
    try:
        info = archive.getinfo("system_info.txt")
    except KeyError:
        return {}
    if info.file_size > 64 << 10:
        return {}
    versions: dict[str, str] = {}
    for line in archive.read(info).decode("utf-8", "replace").splitlines():
        name, sep, value = line.removeprefix("- ").partition(": ")
        if sep and name in _VERSIONED:
            versions[name] = value.strip()
    return versions


def _model_data(zip_path: Path) -> tuple[dict[str, Any], dict[str, str]]:
    """The saved model's ``data`` JSON and the package versions the zip names."""
    name = str(zip_path)
    try:
        with zipfile.ZipFile(zip_path) as archive:
            try:
                info = archive.getinfo("data")
            except KeyError:
                raise UserError(
                    "holds no 'data' entry; expected a model saved by stable-baselines3",
                    file=name,
                ) from None
            if info.file_size > MAX_DUMP_BYTES:
                raise UserError(
                    f"'data' is {info.file_size:,} bytes; a model's parameters are at most "
                    f"{MAX_DUMP_BYTES:,} bytes",
                    file=name,
                )
            raw = archive.read(info)
            versions = _system_info(archive)
    except FileNotFoundError:
        raise UserError(
            "no such saved model (rl-zoo3 writes ENV.zip beside ENV/)", file=name
        ) from None
    except (zipfile.BadZipFile, OSError) as exc:
        raise UserError(f"is not a readable zip ({exc})", file=name) from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise UserError(f"'data' is not JSON ({exc})", file=name) from None
    if not isinstance(data, dict):
        raise UserError("'data' is not a JSON object of parameters", file=name)
    return data, versions


def _mapping(data: Any, path: Path) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise UserError("is not a mapping of names to values", file=str(path))
    return {str(k): v for k, v in data.items()}


class RlZoo3Adapter:
    """Reads one rl-zoo3 run directory (``LOG/ALGO/ENV_N``)."""

    kind = "rl_zoo3"

    def detect(self, run_dir: Path) -> bool:
        params = _params_dir(run_dir)
        return params is not None and (run_dir / f"{params.name}.zip").is_file()

    def read(self, run_dir: Path) -> ForeignDump:
        run_dir = Path(run_dir)
        params = _params_dir(run_dir)
        if params is None:
            raise UserError(
                "is not an rl-zoo3 run directory: expected one ENV/ folder holding config.yml "
                "and args.yml (LOG/ALGO/ENV_N/ENV/)",
                file=str(run_dir),
            )
        config_path, args_path = params / "config.yml", params / "args.yml"
        hyperparams = _mapping(
            load_dump_yaml(config_path, tags=_TAGS, what="rl-zoo3 config.yml"), config_path
        )
        args = _mapping(load_dump_yaml(args_path, tags=_TAGS, what="rl-zoo3 args.yml"), args_path)
        zip_path = run_dir / f"{params.name}.zip"
        data, versions = _model_data(zip_path)

        in_yaml = set(hyperparams) | set(args)
        derived = {
            k: _json_part(v)
            for k, v in data.items()
            if k not in in_yaml and k not in _TRAINING_STATE and k not in _RESTATED
        }

        ignored = [IgnoredField(f"args.{k}", why) for k, why in _ARGS_IGNORED if k in args]
        n_timesteps = args.get("n_timesteps")
        if isinstance(n_timesteps, int) and n_timesteps > 0 and "n_timesteps" in hyperparams:
            ignored.append(
                IgnoredField(
                    "hyperparams.n_timesteps",
                    "the zoo yaml's budget, replaced by -n: the budget that ran is args.n_timesteps",
                )
            )

        provenance: dict[str, Any] = {
            "dump_sha256": {
                str(config_path.relative_to(run_dir)): _sha256(config_path.read_bytes()),
                str(args_path.relative_to(run_dir)): _sha256(args_path.read_bytes()),
                zip_path.name: _sha256(zip_path.read_bytes()),
            },
        }
        if versions:
            provenance["versions"] = versions
        command = params / "command.txt"
        if command.is_file():
            provenance["command"] = command.read_text(encoding="utf-8", errors="replace")[:4096]
        return ForeignDump(
            kind=self.kind,
            config={"hyperparams": _finite(hyperparams), "args": _finite(args)},
            derived=derived,
            seed_path="args.seed",
            ignored=tuple(ignored),
            provenance=provenance,
        )


ADAPTER = RlZoo3Adapter()
