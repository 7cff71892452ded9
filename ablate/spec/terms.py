"""The catalogue of observation and reward terms: names, sizes and codes, no computation.

The one table of task terms: the spec's allowed names, the numpy definitions
(``ablate.sim.observations``, ``ablate.sim.rewards``, each checked against it when imported)
and the compiled passes' codes and row lists all derive from it. Sizes depend on the branch's
joint and action counts, so resolution can list every term with its size.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from ablate.errors import UserError


@dataclass(frozen=True)
class BranchCounts:
    """What a term's size may depend on."""

    joints: int  # joints this branch controls
    action: int  # this branch's actor outputs, extras included
    loco_joints: int
    arm_joints: int


OBS_TERM_SIZES: dict[str, Callable[[BranchCounts], int]] = {
    "base_lin_vel": lambda c: 3,  # body frame, m/s
    "base_ang_vel": lambda c: 3,  # body frame, rad/s
    "projected_gravity": lambda c: 3,
    "base_height": lambda c: 1,
    "commands": lambda c: 3,  # vx, vy, vyaw
    "gait_phase": lambda c: 2,  # sin, cos
    "joint_pos": lambda c: c.joints,  # own branch, relative to nominal
    "joint_vel": lambda c: c.joints,
    "joint_vel_step": lambda c: c.joints,  # joint_vel x derived.policy_dt, rad per control step
    "loco_joint_pos": lambda c: c.loco_joints,
    "loco_joint_vel": lambda c: c.loco_joints,
    "arm_joint_pos": lambda c: c.arm_joints,
    "arm_joint_vel": lambda c: c.arm_joints,
    "last_action": lambda c: c.action,
    "ee_pos": lambda c: 3,  # body frame, relative to the shoulder
    "target_pos": lambda c: 3,
    "target_delta": lambda c: 3,  # target - ee
    "target_palm_dir": lambda c: 3,  # commanded palm direction, body frame
    "reach_time": lambda c: 1,  # steps since the target spawned / timeout
}


@dataclass(frozen=True)
class RewardTerm:
    """One reward term of one branch: what every layer that knows the term derives from.

    ``code`` names the term to the compiled passes (``ablate.sim.compiled_rewards``), which
    freeze it when they compile; numba's cache does not notice a change in another module, so
    a code is permanent: a new term takes a new one. ``exponential``: the term's value is a
    function of ``exp(argument)``, whose exponential numpy evaluates between the passes.
    """

    branch: str
    name: str
    code: int
    exponential: bool


def _branch_terms(branch: str, first_code: int, rows: tuple[tuple[str, bool], ...]) -> tuple:
    return tuple(
        RewardTerm(branch, name, first_code + k, exponential)
        for k, (name, exponential) in enumerate(rows)
    )


# (name, exponential), in the order of the numpy definitions (ablate.sim.rewards)
REWARD_TERM_TABLE: tuple[RewardTerm, ...] = _branch_terms(
    "loco",
    0,
    (
        ("vx", True),
        ("vy", True),
        ("vyaw", True),
        ("height", True),
        ("orientation", True),
        ("gait", False),
        ("com_stability", True),
        ("leg_posture", True),
        ("standing_still", True),
        ("foot_stability", True),
        ("action_rate", False),
        ("jerk", False),
        ("energy", False),
        ("alive", False),
        ("lin_vel_z", False),
        ("ang_vel_xy", False),
        ("swing_lift", False),
        ("hip_pos", False),
        ("foot_slip", False),
        ("swing_height", False),
    ),
) + _branch_terms(
    "arm",
    100,
    (
        ("distance", False),
        ("reaching", True),
        ("final_push", False),
        ("smooth", True),
        ("palm_orient", True),
        ("action_rate", False),
        ("jerk", False),
        ("workspace_violation", False),
        ("alive", False),
        ("gripper", False),
    ),
)

# branch -> term name -> its row, in the table's order
REWARD_TERM_ROWS: dict[str, dict[str, RewardTerm]] = {
    branch: {t.name: t for t in REWARD_TERM_TABLE if t.branch == branch}
    for branch in ("loco", "arm")
}
REWARD_TERMS: dict[str, frozenset[str]] = {
    branch: frozenset(rows) for branch, rows in REWARD_TERM_ROWS.items()
}
LOCO_REWARD_TERMS: frozenset[str] = REWARD_TERMS["loco"]
ARM_REWARD_TERMS: frozenset[str] = REWARD_TERMS["arm"]
# one code per observation term, in the catalogue's order (ablate.sim.compiled_observations)
OBS_TERM_CODES: dict[str, int] = {name: code for code, name in enumerate(OBS_TERM_SIZES)}


def check_observation_term(branch: str, index: int, name: str) -> None:
    """Refuse a name that is no observation term (``observations.<branch>[index]``)."""
    if name not in OBS_TERM_SIZES:
        raise UserError(
            f"unknown observation term '{name}'; allowed: {', '.join(sorted(OBS_TERM_SIZES))}",
            field=f"observations.{branch}[{index}]",
        )


def check_reward_term(branch: str, name: str) -> None:
    """Refuse a name that is no reward term of ``branch`` (``rewards.<branch>.<name>``)."""
    allowed = REWARD_TERMS[branch]
    if name not in allowed:
        raise UserError(
            f"unknown {branch} reward term '{name}'; allowed: {', '.join(sorted(allowed))}",
            field=f"rewards.{branch}.{name}",
        )


def check_term_names(
    observations: dict[str, Sequence[str]], rewards: dict[str, Iterable[str]]
) -> None:
    """Refuse the first name that is no term of its branch; each: branch -> the record's names."""
    for branch, names in observations.items():
        for i, name in enumerate(names):
            check_observation_term(branch, i, name)
    for branch, reward_names in rewards.items():
        for name in reward_names:
            check_reward_term(branch, name)
