"""mjlab and Isaac Lab run directories: ``params/env.yaml`` + ``params/agent.yaml``, ``git/``.

Both train scripts (mjlab's ``train``, Isaac Lab's
``scripts/reinforcement_learning/rsl_rl/train.py``) write one run as::

    LOG_ROOT/EXPERIMENT/YYYY-mm-dd_HH-MM-SS[_RUN_NAME]/
        params/env.yaml     the whole env config, defaults and overrides (yaml.dump)
        params/agent.yaml   the whole rsl_rl runner config
        params/*.pkl        Isaac Lab 2.x: the same configs pickled (never read)
        git/REPO.diff       rsl_rl's git state of the repository the script ran from
        events.out.tfevents.*, model_N.pt

``config`` is ``{"env": env.yaml, "agent": agent.yaml}``. mjlab dumps ``dataclasses.asdict``
of its configs: tuples, functions (``!!python/name:``), slices and mjlab enums
(``!!python/object/apply:``) appear as tags, read as plain data (``dump_yaml``). Isaac Lab's
``class_to_dict`` turns callables into ``module:name`` strings first, so its dump holds
only tuples among the Python tags (slices and its own enums are allowed as for mjlab).

The seed is ``agent.seed``; both scripts copy it into ``env.seed``, and mjlab's scene copies
``scene.num_envs`` and ``scene.env_spacing`` into its terrain before the dump: a copy equal to
its source is ignored as that copy (compared when the two differ).
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.spec.loading import read_text_file
from ablate.trainers.base import ForeignDump, IgnoredField
from ablate.trainers.dump_yaml import MAX_DUMP_BYTES, load_dump_yaml

__all__ = ["ISAACLAB", "MJLAB", "ManagerBasedAdapter"]

_TAGS = ("python/tuple", "python/name")

#: rsl_rl's git state files are diffs of a working tree: kept whole up to this size.
MAX_GIT_DIFF_BYTES = 1 << 20

_COMMON_IGNORED: tuple[tuple[str, str], ...] = (
    ("agent.experiment_name", "names the log folder (LOG_ROOT/EXPERIMENT/), a label"),
    ("agent.run_name", "a suffix of the run folder's name, a label"),
    ("agent.logger", "which service the metrics are written to, not what is trained"),
    ("agent.wandb_project", "a W&B label"),
    ("agent.wandb_tags", "W&B labels"),
    ("agent.neptune_project", "a Neptune label"),
    ("agent.upload_model", "whether checkpoints are uploaded to W&B"),
    ("agent.save_interval", "how often checkpoints are written, not what is learned"),
)

_RESUME_IGNORED: tuple[tuple[str, str], ...] = (
    ("agent.load_run", "read only when agent.resume is true, and it is false"),
    ("agent.load_checkpoint", "read only when agent.resume is true, and it is false"),
)

_MJLAB_IGNORED: tuple[tuple[str, str], ...] = (
    ("env.viewer", "the interactive viewer's camera and rendering, not the simulation"),
    ("env.sim.nan_guard.output_dir", "where NaN dumps would be written, a location"),
)

_ISAACLAB_IGNORED: tuple[tuple[str, str], ...] = (
    ("env.log_dir", "the run's own folder (with its timestamp), set by the train script"),
    ("env.sim.device", "where the simulation ran, not what; results can differ across devices"),
    ("agent.device", "where the networks ran, not what; results can differ across devices"),
    ("env.viewer", "the viewer's camera, not the simulation"),
)

#: (copy, source, reason): values the train script or the scene copies from another field
#: before the dump; a copy equal to its source is ignored (compared when the two differ), so
#: that one setting is one field.
_COPIES: tuple[tuple[str, str, str], ...] = (
    ("env.seed", "agent.seed", "the train script's copy of agent.seed (env.seed = agent.seed)"),
    (
        "env.scene.terrain.num_envs",
        "env.scene.num_envs",
        "the scene's copy of env.scene.num_envs into its terrain",
    ),
    (
        "env.scene.terrain.env_spacing",
        "env.scene.env_spacing",
        "the scene's copy of env.scene.env_spacing into its terrain",
    ),
)

#: Isaac Lab's sim config names its device; mjlab's is chosen at run time, never dumped.
_SIM_DEVICE = re.compile(r"^sim:\n(?:[ \t].*\n|\n)*?  device:", re.M)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _mapping(data: Any, path: Path) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise UserError("is not a mapping of config names to values", file=str(path))
    return {str(k): v for k, v in data.items()}


_MISSING = object()


def _get(tree: dict[str, Any], dotted: str) -> Any:
    """The value at a dotted path of dict keys, or ``_MISSING``."""
    node: Any = tree
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return _MISSING
        node = node[part]
    return node


def _has(tree: dict[str, Any], dotted: str) -> bool:
    return _get(tree, dotted) is not _MISSING


def _git_files(run_dir: Path) -> dict[str, str]:
    """``git/*.diff`` as {relative path: text}: the commit, status and diff rsl_rl wrote."""
    git_dir = run_dir / "git"
    if not git_dir.is_dir():
        return {}
    found: dict[str, str] = {}
    for diff in sorted(git_dir.glob("*.diff")):
        name = str(diff.relative_to(run_dir))
        found[name] = read_text_file(diff, what="git state file", limit=MAX_GIT_DIFF_BYTES)
    return found


def _git_commit(text: str) -> str | None:
    """The commit under rsl_rl's ``--- git commit ---`` header, if one is there."""
    match = re.search(r"--- git commit ---\s*\n\s*([0-9a-f]{7,40})\b", text)
    return match.group(1) if match else None


def _looks_like_isaaclab(run_dir: Path) -> bool:
    params = run_dir / "params"
    if (params / "env.pkl").is_file() or (params / "agent.pkl").is_file():
        return True
    try:
        with (params / "env.yaml").open("rb") as f:
            head = f.read(MAX_DUMP_BYTES).decode("utf-8", "replace")
    except OSError:
        return False
    return _SIM_DEVICE.search(head) is not None


@dataclass(frozen=True)
class ManagerBasedAdapter:
    """The reader of one manager-based trainer's run directory (``kind``: mjlab or isaaclab)."""

    kind: str
    apply: tuple[str, ...]
    ignored: tuple[tuple[str, str], ...]

    def detect(self, run_dir: Path) -> bool:
        params = run_dir / "params"
        if not ((params / "env.yaml").is_file() and (params / "agent.yaml").is_file()):
            return False
        return _looks_like_isaaclab(run_dir) == (self.kind == "isaaclab")

    def read(self, run_dir: Path) -> ForeignDump:
        run_dir = Path(run_dir)
        params = run_dir / "params"
        env_path, agent_path = params / "env.yaml", params / "agent.yaml"
        for path in (env_path, agent_path):
            if not path.is_file():
                raise UserError(
                    f"is not a {self.kind} run directory: no params/{path.name} "
                    "(the train script writes params/env.yaml and params/agent.yaml)",
                    file=str(run_dir),
                )
        what = f"{self.kind} config dump"
        env = _mapping(load_dump_yaml(env_path, tags=_TAGS, apply=self.apply, what=what), env_path)
        agent = _mapping(
            load_dump_yaml(agent_path, tags=_TAGS, apply=self.apply, what=what), agent_path
        )
        config = {"env": env, "agent": agent}

        ignored = [IgnoredField(p, why) for p, why in self.ignored if _has(config, p)]
        if agent.get("resume") is False:
            ignored += [IgnoredField(p, why) for p, why in _RESUME_IGNORED if _has(config, p)]
        for copy, source, why in _COPIES:
            value = _get(config, copy)
            if value is not _MISSING and value == _get(config, source):
                ignored.append(IgnoredField(copy, why))

        git = _git_files(run_dir)
        provenance: dict[str, Any] = {
            "dump_sha256": {
                str(p.relative_to(run_dir)): _sha256(p) for p in (env_path, agent_path)
            },
        }
        if git:
            # compared by diff: two runs of different code are not one config
            provenance["git"] = {
                name: {
                    "commit": _git_commit(text),
                    "sha256": hashlib.sha256(text.encode("utf-8")).hexdigest(),
                }
                for name, text in git.items()
            }
        return ForeignDump(
            kind=self.kind,
            config=config,
            seed_path="agent.seed",
            ignored=tuple(ignored),
            provenance=provenance,
        )


MJLAB = ManagerBasedAdapter(
    kind="mjlab",
    apply=("builtins.slice", "mjlab."),
    ignored=_COMMON_IGNORED + _MJLAB_IGNORED,
)
ISAACLAB = ManagerBasedAdapter(
    kind="isaaclab",
    apply=("builtins.slice", "isaaclab."),
    ignored=_COMMON_IGNORED + _ISAACLAB_IGNORED,
)

ADAPTER = MJLAB
