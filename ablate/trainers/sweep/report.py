"""What ``ablate report NAME`` checks of a launched foreign sweep before its statistics.

Every planned run must be ``done``: a ``drifted`` run (its dump showed a field its plan or
its pair did not), a ``failed`` one, or one not run yet refuses the report, one line per
run with its reason (``ReportRefused``, exit 1). The study record must be the plan's (its
plan hash and analysis hash), so the analysis reported is the one registered before the
runs. The report states the adapter's determinism finding (``DETERMINISM``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.trainers.sweep.launch import read_status
from ablate.trainers.sweep.plan import read_plan

__all__ = ["DETERMINISM", "ReportRefused", "check_launched"]

#: Measured by the tests on this CPU (tests/trainers/test_rl_zoo3.py, test_mjlab.py,
#: tests/trainers/sweep/): same record and seed, twice.
DETERMINISM = {
    "rl_zoo3": "bitwise on one CPU machine: the same record and seed gave identical policy "
    "and optimizer bytes and identical evaluations (measured in the tests)",
    "mjlab": "bitwise on one CPU machine for the weights and the logged scalars other than "
    "timing (measured in the tests); not measured on a GPU",
    "isaaclab": "not measured (Isaac Lab needs Isaac Sim and a GPU; its layout and command "
    "are tested by format); its rsl_rl train script sets torch.backends.cudnn.deterministic "
    "= False, so runs of one record and seed are not expected to repeat bit for bit",
    "command": "the trainer's own: ablate runs its command twice alike, and the tests' "
    "script repeats bit for bit; a trainer that draws without its seed does not",
    "hydra": "the app's own: ablate runs its command twice alike, and the tests' app "
    "repeats bit for bit; an app that draws without its seed does not",
}


class ReportRefused(UserError):
    """A launched sweep whose runs are not all done: exit 1, the lines say which and why."""

    exit_code = 1


def check_launched(study_dir: Path) -> dict[str, Any]:
    """The launch's facts for the report; ReportRefused unless every run is done."""
    plan = read_plan(study_dir)
    bad = []
    for run in plan["runs"]:
        st = read_status(Path(study_dir) / run["run_id"])
        if st.get("state") != "done":
            bad.append(f"{run['run_id']} is {st.get('state')}: {st.get('reason') or 'not run yet'}")
    if bad:
        raise ReportRefused(
            f"refused: {len(bad)} of {len(plan['runs'])} runs are not done, so the "
            "pre-registered comparison cannot be made: " + " | ".join(bad),
            file=str(study_dir),
        )
    if not (Path(study_dir) / "study.json").is_file():
        raise ReportRefused(
            "has every run done but no study.json: launch it again to write it",
            file=str(study_dir),
        )
    from ablate.trainers.study import read_study

    study = read_study(study_dir)
    if study.plan_hash != plan["plan_hash"] or study.analysis_hash != plan["analysis_hash"]:
        raise ReportRefused(
            "study.json is not the plan's (plan or analysis hash differs); refusing it",
            file=str(study_dir),
        )
    return {
        "plan_hash": plan["plan_hash"],
        "budget": plan["budget"],
        "resolved_before_run": plan["resolved_before_run"],
        "determinism": DETERMINISM[plan["kind"]],
        "audit_ignore": plan.get("audit_ignore") or [],
    }
