"""The term table: one source for the spec's names, the definitions and the compiled codes."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ablate.errors import UserError
from ablate.spec import terms
from tests.helpers import REPO


def test_codes_are_unique_and_names_unique_per_branch() -> None:
    codes = [t.code for t in terms.REWARD_TERM_TABLE]
    assert len(set(codes)) == len(codes)
    for branch in ("loco", "arm"):
        rows = [t for t in terms.REWARD_TERM_TABLE if t.branch == branch]
        assert len({t.name for t in rows}) == len(rows) == len(terms.REWARD_TERMS[branch])


def test_the_table_imports_without_numpy_or_numba() -> None:
    code = "import sys, ablate.spec.terms; print(sorted({'numpy', 'numba', 'mujoco'} & set(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "[]"


def test_the_definitions_and_compiled_codes_follow_the_table() -> None:
    from ablate.sim.compiled_observations import CODES as OBS_CODES
    from ablate.sim.compiled_rewards import _EXP_CODES, CODES
    from ablate.sim.observations import OBS_TERMS
    from ablate.sim.rewards import REWARDS

    for branch, rows in terms.REWARD_TERM_ROWS.items():
        assert tuple(REWARDS[branch]) == tuple(rows)
        assert CODES[branch] == {name: row.code for name, row in rows.items()}
    assert _EXP_CODES == {t.code for t in terms.REWARD_TERM_TABLE if t.exponential}
    assert tuple(OBS_TERMS) == tuple(terms.OBS_TERM_SIZES) == tuple(OBS_CODES)


def test_a_definition_missing_from_the_table_is_refused() -> None:
    from ablate.sim.terms import bind_to_table

    with pytest.raises(ImportError, match=r"missing \['b'\], not in the table \['c'\]"):
        bind_to_table("loco reward", {"a": len, "c": len}, ("a", "b"))


@pytest.mark.parametrize(
    ("check", "message", "field"),
    [
        (
            lambda: terms.check_observation_term("arm", 2, "hand_speed"),
            "unknown observation term 'hand_speed'; allowed: arm_joint_pos, ",
            "observations.arm[2]",
        ),
        (
            lambda: terms.check_reward_term("loco", "distance"),
            "unknown loco reward term 'distance'; allowed: action_rate, ",
            "rewards.loco.distance",
        ),
    ],
)
def test_one_message_per_unknown_term(check, message: str, field: str) -> None:
    with pytest.raises(UserError) as err:
        check()
    assert err.value.message.startswith(message) and err.value.field == field
