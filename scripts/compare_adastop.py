"""ablate's sequential rule against AdaStop on the same per-seed values, look by look.

Prints a Markdown table for docs/report.md. Each case is a seeded draw of per-seed values;
both rules see the same values in the same order, in groups of ``GROUP`` seeds per arm.
AdaStop (PyPI ``adastop``) must be installed: ``pip install adastop``.
"""

from __future__ import annotations

import numpy as np

from ablate.report.sequential import apply_looks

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


def adastop_looks(x: np.ndarray, y: np.ndarray, seed: int) -> tuple[str, int]:
    from adastop import MultipleAgentsComparator

    comparator = MultipleAgentsComparator(n=GROUP, K=LOOKS_K, B=10_000, alpha=ALPHA, seed=seed)
    values: dict[str, list[float]] = {"baseline": [], "other": []}
    for k in range(LOOKS_K):
        values["baseline"] += list(x[k * GROUP : (k + 1) * GROUP])
        values["other"] += list(y[k * GROUP : (k + 1) * GROUP])
        comparator.partial_compare({a: np.asarray(v) for a, v in values.items()}, verbose=False)
        if comparator.is_finished:
            break
    decision = next(iter(comparator.decisions.values()))
    return str(decision), len(values["baseline"])


def main() -> None:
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


if __name__ == "__main__":
    main()
