"""The verdict of a sequential study, from its journalled looks (``looks_journal.json``).

The decision is the journal's: the look that decided (efficacy or futility) or the last
look. Beside it the report gives:

* the **repeated p-value** (Jennison and Turnbull 2000, sec. 9.1): the smallest alpha at
  which the same design (looks, boundary) would have stopped for a difference at or before
  the look it stopped at; at most alpha exactly when the decision is a difference;
* the **repeated confidence interval** at that look: Welch's interval at the look's
  nominal level, ``1 - nominal_k`` confidence. Repeated intervals at the design's nominal
  levels cover the true difference at every look at once with probability ``1 - alpha``
  (for normal statistics), so stopping at any look leaves the stopping look's interval
  valid;
* what a fixed-n analysis of the same data would have said (the permutation p and Welch
  ``1 - alpha`` interval of the seeds used), labelled as not the verdict: it ignores that
  the study looked before it stopped.

Every journalled look's runs must still hold the eval.json the look read (its
``content_sha256``): a finished look is never recomputed with other data.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ablate.errors import UserError
from ablate.report import stats
from ablate.report.sequential import decide_look, nominal_levels
from ablate.spec.analysis import Analysis


def repeated_p(
    x: np.ndarray,
    y: np.ndarray,
    looks: tuple[int, ...],
    boundary: Any,
    alternative: Any,
    upto: int,
) -> float:
    """Smallest alpha in (0, 1) at which the design stops for a difference by look ``upto`` (1-based).

    The levels of looks 1..upto are the full design's (spending is over all its looks).
    """
    sign = -1.0 if alternative == "less" else 1.0

    def stops(alpha: float) -> bool:
        levels = nominal_levels(looks, boundary, alpha, alternative)
        for k in range(upto):
            n = looks[k]
            efficacy, _, _ = decide_look(
                x[None, :n],
                y[None, :n],
                level=levels[k],
                last=k + 1 == len(looks),
                n_tests=1,
                alternative=alternative,
                futility=None,
                sign=sign,
            )
            if efficacy[0]:
                return True
        return False

    lo, hi = 1e-8, 0.999
    if not stops(hi):
        return 1.0
    if stops(lo):
        return lo
    for _ in range(40):  # bisection on log alpha: ~1e-6 relative
        mid = math.sqrt(lo * hi)
        if stops(mid):
            hi = mid
        else:
            lo = mid
    return hi


def sequential_section(
    sweep_dir: Path,
    analysis: Analysis,
    eval_sha: dict[str, str],
) -> dict[str, Any]:
    """report.json's ``sequential`` section. ``eval_sha``: run id -> its eval.json content_sha256 now."""
    from ablate.report.looks_journal import read_looks
    from ablate.spec.analysis import analysis_hash

    seq = analysis.sequential
    assert seq is not None
    journal = read_looks(sweep_dir, analysis_hash(analysis))
    if not journal:
        raise UserError(
            "holds no look: a sequential study is reported from the looks `ablate launch` "
            "journalled; launch it",
            file=str(sweep_dir / "looks_journal.json"),
        )
    for entry in journal:
        for run_id, sha in entry["runs"].items():
            if eval_sha.get(run_id) != sha:
                raise UserError(
                    f"look {entry['look']} read {run_id}'s eval.json with content "
                    f"{sha[:12]}, which is no longer what the run holds "
                    f"({str(eval_sha.get(run_id, 'absent'))[:12]}): a finished look is never "
                    "recomputed with other data",
                    file=str(sweep_dir / "looks_journal.json"),
                )
    last = journal[-1]
    base, other = last["baseline"], last["other"]
    x = np.asarray(last["values"][base], dtype=float)
    y = np.asarray(last["values"][other], dtype=float)
    k = last["look"]
    decided = last["decision"] != "continue"
    rep_p = repeated_p(x, y, seq.looks, seq.boundary, analysis.alternative, k)
    level = float(last["level"])
    rci = stats.welch(x, y, alpha=level)
    naive_p = stats.permutation_test(x, y, analysis.alternative)
    naive_ci = stats.welch(x, y, alpha=analysis.alpha)
    naive_established = naive_p <= analysis.alpha and (naive_ci.ci_low > 0 or naive_ci.ci_high < 0)
    decision = last["decision"]
    metric = last["metric"]
    if not decided:
        verdict = (
            f"{metric}: the sequential study is still running: {k} of {len(seq.looks)} looks "
            f"taken ({last['seeds_per_arm']} of {seq.looks[-1]} seeds per arm); no verdict yet."
        )
    elif decision == "efficacy":
        direction = "higher" if rci.difference > 0 else "lower"
        verdict = (
            f"{metric}: {other} is {direction} than {base} by {abs(rci.difference):.4g} "
            f"(repeated {1 - level:.1%} CI [{rci.ci_low:.4g}, {rci.ci_high:.4g}]; repeated p = "
            f"{rep_p:.3g}): established at look {k} of {len(seq.looks)}, "
            f"{last['seeds_per_arm']} of at most {seq.looks[-1]} seeds per arm."
        )
    else:
        why = "stopped for futility" if decision == "futility" else "reached its last look"
        verdict = (
            f"{metric}: not established; the sequential study {why} at look {k} of "
            f"{len(seq.looks)} ({last['seeds_per_arm']} seeds per arm; observed difference "
            f"{rci.difference:.4g}, repeated {1 - level:.1%} CI [{rci.ci_low:.4g}, "
            f"{rci.ci_high:.4g}], repeated p = {rep_p:.3g})."
        )
    return {
        "design": seq.model_dump(mode="json"),
        "decision": decision,
        "decided": decided,
        "look": k,
        "looks_planned": len(seq.looks),
        "seeds_used_per_arm": last["seeds_per_arm"],
        "max_seeds_per_arm": seq.looks[-1],
        "looks": [{key: v for key, v in e.items() if key not in ("runs",)} for e in journal],
        "repeated_p": rep_p,
        "repeated_ci": [rci.ci_low, rci.ci_high],
        "repeated_ci_level": 1 - level,
        "ci_method": "repeated confidence interval (Welch at the look's nominal level)",
        "verdict": verdict,
        "naive_fixed_n": {
            "label": "a fixed-n analysis of the same data, ignoring the interim looks: not the verdict",
            "permutation_p": naive_p,
            "ci": [naive_ci.ci_low, naive_ci.ci_high],
            "ci_level": 1 - analysis.alpha,
            "established": bool(naive_established),
        },
    }


def markdown_lines(section: dict[str, Any]) -> list[str]:
    """The report.md lines of a sequential study's section."""
    d = section["design"]
    lines = [
        "## Sequential design",
        "",
        f"Looks at {', '.join(map(str, d['looks']))} seeds per arm, {d['boundary']} spending"
        + (f", non-binding futility above p {d['futility']:g}" if d.get("futility") else "")
        + f". Decision: **{section['decision']}** at look {section['look']} of "
        f"{section['looks_planned']} ({section['seeds_used_per_arm']} of at most "
        f"{section['max_seeds_per_arm']} seeds per arm).",
        "",
        "| look | seeds per arm | difference | permutation p | nominal level | decision |",
        "|---|---|---|---|---|---|",
    ]
    for e in section["looks"]:
        lines.append(
            f"| {e['look']} | {e['seeds_per_arm']} | {e['difference']:+.4g} | {e['p']:.3g} | "
            f"{e['level']:.3g} | {e['decision']} |"
        )
    naive = section["naive_fixed_n"]
    lines += [
        "",
        f"Repeated p-value {section['repeated_p']:.3g}; {section['ci_method']}: "
        f"[{section['repeated_ci'][0]:.4g}, {section['repeated_ci'][1]:.4g}] at "
        f"{section['repeated_ci_level']:.1%}.",
        "",
        f"Not the verdict ({naive['label']}): permutation p {naive['permutation_p']:.3g}, "
        f"Welch {naive['ci_level']:.0%} CI [{naive['ci'][0]:.4g}, {naive['ci'][1]:.4g}]"
        + (", which would call it established." if naive["established"] else "."),
        "",
    ]
    return lines
