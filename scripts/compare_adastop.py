"""ablate's sequential rule against AdaStop on the same per-seed values, look by look.

Prints Markdown tables for docs/report.md. Each synthetic case is a seeded draw of per-seed
values; both rules see the same values in the same order, in groups of ``GROUP`` seeds per
arm. ``--journal <records>/critic_only/looks_journal.json`` adds the main job's measured
per-seed values (the last journalled look's, seed order), fed to the shipped design's rule
look by look and to AdaStop with groups of its first look's size.
AdaStop (PyPI ``adastop``) must be installed: ``pip install adastop``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ablate.report.looks_journal import read_looks
from ablate.report.sequential import apply_looks
from ablate.spec.sweep import load_sweep

SWEEP = Path(__file__).resolve().parents[1] / "sweeps" / "critic_only.yaml"

GROUP, LOOKS_K, ALPHA = 3, 4, 0.05
LOOKS = tuple(GROUP * (k + 1) for k in range(LOOKS_K))

#: (name, baseline mean, other mean, per-seed sd): a null, a large effect, and the main job's
#: published summary (per_branch 62.6% vs unified 11.0% validated, per-seed sd ~0.15)
CASES = [
    ("null (0.30 vs 0.30, sd 0.10)", 0.30, 0.30, 0.10),
    ("large effect (0.30 vs 0.50, sd 0.10)", 0.30, 0.50, 0.10),
    ("main job's summary (0.110 vs 0.626, sd 0.15)", 0.110, 0.626, 0.15),
    ("smallest effect of interest (0.30 vs 0.40, sd 0.06)", 0.30, 0.40, 0.06),
]


def adastop_looks(
    x: np.ndarray, y: np.ndarray, seed: int, group: int = GROUP, looks_k: int = LOOKS_K
) -> tuple[str, int]:
    """AdaStop's decision and the seeds per arm it used: groups of ``group``, at most ``looks_k``
    (fewer when the values run out first)."""
    from adastop import MultipleAgentsComparator

    comparator = MultipleAgentsComparator(n=group, K=looks_k, B=10_000, alpha=ALPHA, seed=seed)
    values: dict[str, list[float]] = {"baseline": [], "other": []}
    for k in range(min(looks_k, x.size // group)):
        values["baseline"] += list(x[k * group : (k + 1) * group])
        values["other"] += list(y[k * group : (k + 1) * group])
        comparator.partial_compare({a: np.asarray(v) for a, v in values.items()}, verbose=False)
        if comparator.is_finished:
            break
    decision = next(iter(comparator.decisions.values()))  # "continue" while undecided
    return str(decision), len(values["baseline"])


def measured(journal: Path) -> None:
    """The main job's row: its journalled per-seed values, the shipped rule, and AdaStop."""
    last = read_looks(journal.parent)[-1]  # verified: its hash and the chain
    x = np.asarray(last["values"][last["baseline"]], dtype=float)
    y = np.asarray(last["values"][last["other"]], dtype=float)
    sweep = load_sweep(SWEEP)
    seq = sweep.analysis.sequential
    assert seq is not None
    decisions = apply_looks(x, y, seq.looks, seq.boundary, alpha=ALPHA, futility=seq.futility)
    group = seq.looks[0]
    looks_k = -(-seq.looks[-1] // group)  # AdaStop's equal groups covering the last look
    decision, used = adastop_looks(x, y, seed=0, group=group, looks_k=looks_k)
    looks = ", ".join(map(str, seq.looks))
    print(
        f"| case | ablate (looks {looks}, {seq.boundary}, futility {seq.futility}) "
        f"| AdaStop (n={group}, K={looks_k}) |"
    )
    print("|---|---|---|")
    by_look = "; ".join(
        f"look {d.look} ({d.seeds_per_arm} seeds/arm): p {d.p:.3g} vs {d.level:.3g}, {d.decision}"
        for d in decisions
    )
    print(
        f"| main job, measured ({x.size} seeds/arm: {last['baseline']} mean {x.mean():.3f}, "
        f"{last['other']} mean {y.mean():.3f}) | {by_look} | {decision} after {used} seeds/arm |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--journal", type=Path, help="a looks_journal.json of critic_only")
    args = parser.parse_args()
    print("| case | ablate (O'Brien-Fleming) | ablate (Pocock) | AdaStop |")
    print("|---|---|---|---|")
    for i, (name, mx, my, sd) in enumerate(CASES):
        rng = np.random.default_rng(1000 + i)
        x = rng.standard_normal(LOOKS[-1]) * sd + mx
        y = rng.standard_normal(LOOKS[-1]) * sd + my
        cells = []
        for boundary in ("obrien_fleming", "pocock"):
            last = apply_looks(x, y, LOOKS, boundary, alpha=ALPHA)[-1]
            cells.append(f"{last.decision} at look {last.look} ({last.seeds_per_arm} seeds/arm)")
        decision, used = adastop_looks(x, y, seed=i)
        cells.append(f"{decision} after {used} seeds/arm")
        print(f"| {name} | " + " | ".join(cells) + " |")
    if args.journal is not None:
        print()
        measured(args.journal)


if __name__ == "__main__":
    main()
