"""How the training's final conditions compare with the evaluation protocol's, per mode.

From the records alone: each run's resolved curriculum levels, its start level and the
last level it reached (the final ``curriculum_level`` of its telemetry; without
telemetry, the last configured level), against ``config.evaluation``. A mode whose
condition no run trained on, the walking mode of runs that never saw a velocity
command, measures something the arms were not built for; its metrics are reported with
that reason and left out of the confirmatory family. A mode counts as trained only where
the runs' own curricula covered it: a frozen parent branch that saw velocity commands does
not make the children's walking trained (the children's arms never moved under them).
The parent's own conditions (its supports, whether it saw commands, the level it ended on)
are shown beside the children's, as the parent's (:class:`ParentConditions`). Other
differences (a support the training never went down to, a looser reach threshold) are
stated beside the verdict: they change what a number means, not whether it can differ
between the arms. Per run, whether some level it trained on was at least as demanding as
the protocol on every condition (:func:`short_of`): a run that stopped on an early level is
evaluated on conditions it never met, and the report counts those runs per arm.

Plain dicts in, plain dicts out (JSON of the record's config), no numpy.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from ablate.spec.schema import PROTOCOL_TARGET_MODE

MODES = ("standing", "walking")
_ZERO = {"vx": [0.0, 0.0], "vy": [0.0, 0.0], "vyaw": [0.0, 0.0]}


@dataclass(frozen=True)
class RunLevels:
    arm: str
    config: dict[str, Any]  # the record's config, as JSON
    final_level: int | None  # None: no telemetry


@dataclass(frozen=True)
class ParentConditions:
    """What a sweep's parent stage trained on, from its own record and telemetry."""

    run_id: str
    branch: str
    frozen: bool
    supports: tuple[float, ...]  # the supports of the levels it trained on, in order
    commanded: bool  # whether any of those levels drew a velocity command
    final_level: int | None  # None: no telemetry
    levels: int  # how many levels it has configured
    frozen_actions: str = "sample"  # transfer.frozen_actions: how a frozen branch acts

    def line(self) -> str:
        """One sentence for the report."""
        how = "frozen" if self.frozen else "fine-tuned"
        if self.frozen and self.frozen_actions == "mean":
            how += ", acting on its mean,"
        ended = "?" if self.final_level is None else f"L{self.final_level}"
        support = ", ".join(f"{s:g}" for s in self.supports)
        return (
            f"parent {self.run_id} ({self.branch} branch, {how} in the children): trained at "
            f"support {support} with {'velocity commands' if self.commanded else 'commands 0'}, "
            f"ended on {ended} of L0-L{self.levels - 1}"
        )


def parent_conditions(
    run_id: str,
    config: dict[str, Any],
    final_level: int | None,
    *,
    branch: str,
    frozen: bool,
    frozen_actions: str = "sample",
) -> ParentConditions:
    """The parent's conditions from its config JSON and its final curriculum level."""
    trained = _trained_levels(RunLevels("parent", config, final_level))
    return ParentConditions(
        run_id=run_id,
        branch=branch,
        frozen=frozen,
        supports=tuple(float(lv["support"]) for lv in trained),
        commanded=any(_moves(_conditions(lv)["commands"]) for lv in trained),
        final_level=final_level,
        levels=len(config["curriculum"]["levels"]),
        frozen_actions=frozen_actions,
    )


@dataclass(frozen=True)
class ModeConditions:
    mode: str
    protocol: dict[str, Any]
    last_configured: dict[str, Any]
    last_configured_index: int
    reached: dict[str, list[int | None]]  # arm -> the final level of each run
    last_reached: dict[str, Any] | None  # conditions of the highest level any run reached
    last_reached_index: int | None
    trained: bool  # whether some run trained on this mode's condition
    why_untrained: str | None
    differences: tuple[str, ...]  # protocol vs the last level reached (or configured)
    # arm -> per run (in ``reached``'s order): the conditions on which no level the run
    # trained on was as demanding as the protocol (empty: the run trained on the protocol's)
    short: dict[str, list[list[str]]]
    parent: ParentConditions | None = None  # the parent stage's own conditions, if any

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _conditions(level: dict[str, Any]) -> dict[str, Any]:
    return {
        "support": level["support"],
        "commands": {k: list(level["commands"][k]) for k in ("vx", "vy", "vyaw")},
        "pos_threshold": level["pos_threshold"],
        "displacement_threshold": level["displacement_threshold"],
        "timeout_steps": level["timeout_steps"],
        "target_radius": list(level["target"]["radius"]),
        # relative targets are offsets from the hand, absolute ones on the shoulder's shell
        "target_mode": level["target"]["mode"],
    }


def _protocol(protocol: dict[str, Any], mode: str) -> dict[str, Any]:
    commands = protocol["walking_command"] if mode == "walking" else _ZERO
    return {
        "support": protocol["support"],
        "commands": {k: list(commands[k]) for k in ("vx", "vy", "vyaw")},
        "pos_threshold": protocol["pos_threshold"],
        "displacement_threshold": protocol["displacement_threshold"],
        "timeout_steps": protocol["timeout_steps"],
        "target_radius": list(protocol["target_radius"]),
        "target_mode": PROTOCOL_TARGET_MODE,
    }


def _moves(commands: dict[str, list[float]]) -> bool:
    return any(abs(v) > 0 for r in commands.values() for v in r)


def _contains(trained: list[float], protocol: list[float]) -> bool:
    return trained[0] <= protocol[0] and protocol[1] <= trained[1]


# per condition: whether the trained value is at least as demanding as the protocol's
_AT_LEAST_AS_DEMANDING: dict[str, Callable[[Any, Any], bool]] = {
    "support": lambda t, p: t <= p,  # less support holds less of the robot up
    "commands": lambda t, p: all(_contains(t[k], p[k]) for k in ("vx", "vy", "vyaw")),
    "pos_threshold": lambda t, p: t <= p,
    "displacement_threshold": lambda t, p: t >= p,  # the hand must move at least as far
    "timeout_steps": lambda t, p: t <= p,
    "target_radius": _contains,
    # a mixed level draws absolute targets too (half of them)
    "target_mode": lambda t, p: t == p or t == "mixed",
}


def short_of(trained: list[dict[str, Any]], protocol: dict[str, Any]) -> list[str]:
    """The protocol's conditions that no single trained level met or exceeded.

    ``trained``: the :func:`_conditions` of the levels a run trained on; ``protocol``: one
    mode's :func:`_protocol`. Empty where one level was at least as demanding on every
    condition; otherwise those the closest level (the first one short on fewest) fell short
    on, in the protocol's key order.
    """
    if not trained:
        return list(protocol)
    gaps = [
        [k for k, v in protocol.items() if not _AT_LEAST_AS_DEMANDING[k](lv[k], v)]
        for lv in trained
    ]
    return min(gaps, key=len)


def _trained_levels(run: RunLevels) -> list[dict[str, Any]]:
    levels = run.config["curriculum"]["levels"]
    start = run.config["curriculum"]["start_level"]
    end = len(levels) - 1 if run.final_level is None else run.final_level
    return levels[min(start, end) : end + 1]


def _differences(protocol: dict[str, Any], trained: dict[str, Any]) -> list[str]:
    out = []
    for key, value in protocol.items():
        if trained[key] != value:
            out.append(
                f"{key}: trained {show_condition(trained[key])}, protocol {show_condition(value)}"
            )
    return out


def show_condition(v: Any) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k} {show_condition(x)}" for k, x in v.items())
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:g}" for x in v) + "]"
    return f"{v:g}" if isinstance(v, float) else str(v)


def compare_conditions(
    runs: list[RunLevels],
    modes: tuple[str, ...] = MODES,
    parent: ParentConditions | None = None,
) -> list[ModeConditions]:
    """Per evaluated mode: the protocol's conditions against the last level configured and reached.

    ``parent``: the sweep's parent stage, shown beside each mode; it never makes a mode trained.
    """
    first = runs[0].config
    protocol = first["evaluation"]
    levels = first["curriculum"]["levels"]
    reached: dict[str, list[int | None]] = {}
    for r in runs:
        reached.setdefault(r.arm, []).append(r.final_level)
    known = [lv for lv in (r.final_level for r in runs) if lv is not None]
    # per run, the conditions of the levels it trained on: the same for every mode
    met = [[_conditions(lv) for lv in _trained_levels(r)] for r in runs]
    top = max(known) if known else None
    transfers = [t["branch"] for t in first.get("transfer") or []]
    out = []
    for mode in modes:
        proto = _protocol(protocol, mode)
        last = _conditions(levels[-1])
        at_top = _conditions(levels[top]) if top is not None else None
        trained_levels = [lv for r in runs for lv in _trained_levels(r)]
        why = None
        trained = True
        if mode == "walking" and _moves(proto["commands"]):
            trained = any(_moves(_conditions(lv)["commands"]) for lv in trained_levels)
            if not trained:
                span = "the configured levels" if top is None else f"levels up to L{top} reached"
                why = (
                    "no run trained with a velocity command (commands 0 in all "
                    f"{span}); the walking mode measures a condition the arms never trained on"
                )
                if parent is not None and parent.commanded:
                    why += " (only the parent stage saw commands, before the arm was trained)"
        diffs = _differences(proto, at_top if at_top is not None else last)
        supports = [_conditions(lv)["support"] for lv in trained_levels]
        if supports and proto["support"] < min(supports):
            diffs.append(
                f"no run trained at the protocol's support {proto['support']:g} "
                f"(lowest trained: {min(supports):g})"
            )
        if transfers and parent is None:
            diffs.append(
                f"branch(es) {', '.join(transfers)} start from a parent checkpoint; the parent's "
                "training conditions are in its own record"
            )
        short: dict[str, list[list[str]]] = {}
        for r, levels_met in zip(runs, met, strict=True):
            short.setdefault(r.arm, []).append(short_of(levels_met, proto))
        out.append(
            ModeConditions(
                mode=mode,
                protocol=proto,
                last_configured=last,
                last_configured_index=len(levels) - 1,
                reached=reached,
                last_reached=at_top,
                last_reached_index=top,
                trained=trained,
                why_untrained=why,
                differences=tuple(diffs),
                parent=parent,
                short=short,
            )
        )
    return out
