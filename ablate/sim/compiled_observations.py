"""Both branches' observations in one compiled pass, the bits of ``observations.observe``.

``observations.py`` defines each term as numpy; ``observe`` writes them one column block
at a time, each a slice assignment whose dispatch outweighs its few hundred bytes. Here one numba call writes every block of both branches: the same float64
values (``joint_vel_step``'s product, ``target_delta``'s difference and ``reach_time``'s
quotient formed as the definitions form them), each rounded to float32 as numpy's cast
rounds, then clipped in float32. A test holds the two to the same bits.
"""

from __future__ import annotations

import numba
import numpy as np

from ablate.sim.terms import TermInputs
from ablate.spec.schema import BranchName
from ablate.spec.terms import OBS_TERM_CODES

# one code per observation term: the table's (ablate.spec.terms)
CODES: dict[str, int] = OBS_TERM_CODES
# the codes the pass dispatches on, as module constants (numba freezes them when compiling)
BASE_LIN_VEL = CODES["base_lin_vel"]
BASE_ANG_VEL = CODES["base_ang_vel"]
PROJECTED_GRAVITY = CODES["projected_gravity"]
BASE_HEIGHT = CODES["base_height"]
COMMANDS = CODES["commands"]
GAIT_PHASE = CODES["gait_phase"]
JOINT_POS = CODES["joint_pos"]
JOINT_VEL = CODES["joint_vel"]
JOINT_VEL_STEP = CODES["joint_vel_step"]
LOCO_JOINT_POS = CODES["loco_joint_pos"]
LOCO_JOINT_VEL = CODES["loco_joint_vel"]
ARM_JOINT_POS = CODES["arm_joint_pos"]
ARM_JOINT_VEL = CODES["arm_joint_vel"]
LAST_ACTION = CODES["last_action"]
EE_POS = CODES["ee_pos"]
TARGET_POS = CODES["target_pos"]
TARGET_DELTA = CODES["target_delta"]
TARGET_PALM_DIR = CODES["target_palm_dir"]
REACH_TIME = CODES["reach_time"]


@numba.njit(cache=True, inline="always")
def _put(out: np.ndarray, i: int, col: int, src: np.ndarray) -> int:  # pragma: no cover
    for j in range(src.shape[0]):
        out[i, col + j] = np.float32(src[j])
    return col + src.shape[0]


@numba.njit(cache=True)
def _observe(  # pragma: no cover - compiled
    codes, arm_branch, lin_vel, ang_vel, gravity, height, commands, gait_sin, gait_cos,
    joint_pos, arm_joint_pos, joint_vel, arm_joint_vel, act, arm_act, ee, target, palm_cmd,
    steps, timeout_steps, policy_dt, clip, out,
):  # fmt: skip
    """Write the (m, d) float32 observation of one branch, ``codes`` in order, into ``out``.

    ``joint_pos``/``joint_vel``/``act`` are the loco branch's, ``arm_*`` the arm's; the
    branch's own (``JOINT_POS``, ``JOINT_VEL``, ``JOINT_VEL_STEP``, ``LAST_ACTION``) are picked by ``arm_branch``.
    """
    m = out.shape[0]
    lo, hi = np.float32(-clip), np.float32(clip)
    own_pos = arm_joint_pos if arm_branch else joint_pos
    own_vel = arm_joint_vel if arm_branch else joint_vel
    own_act = arm_act if arm_branch else act
    for i in range(m):
        col = 0
        for k in range(codes.shape[0]):
            c = codes[k]
            if c == BASE_LIN_VEL:
                col = _put(out, i, col, lin_vel[i])
            elif c == BASE_ANG_VEL:
                col = _put(out, i, col, ang_vel[i])
            elif c == PROJECTED_GRAVITY:
                col = _put(out, i, col, gravity[i])
            elif c == BASE_HEIGHT:
                out[i, col] = np.float32(height[i])
                col += 1
            elif c == COMMANDS:
                col = _put(out, i, col, commands[i])
            elif c == GAIT_PHASE:
                out[i, col] = np.float32(gait_sin[i])
                out[i, col + 1] = np.float32(gait_cos[i])
                col += 2
            elif c == JOINT_POS:
                col = _put(out, i, col, own_pos[i])
            elif c == JOINT_VEL:
                col = _put(out, i, col, own_vel[i])
            elif c == JOINT_VEL_STEP:
                for j in range(own_vel.shape[1]):
                    out[i, col + j] = np.float32(own_vel[i, j] * policy_dt)
                col += own_vel.shape[1]
            elif c == LOCO_JOINT_POS:
                col = _put(out, i, col, joint_pos[i])
            elif c == LOCO_JOINT_VEL:
                col = _put(out, i, col, joint_vel[i])
            elif c == ARM_JOINT_POS:
                col = _put(out, i, col, arm_joint_pos[i])
            elif c == ARM_JOINT_VEL:
                col = _put(out, i, col, arm_joint_vel[i])
            elif c == LAST_ACTION:
                col = _put(out, i, col, own_act[i])
            elif c == EE_POS:
                col = _put(out, i, col, ee[i])
            elif c == TARGET_POS:
                col = _put(out, i, col, target[i])
            elif c == TARGET_DELTA:
                for j in range(3):
                    out[i, col + j] = np.float32(target[i, j] - ee[i, j])
                col += 3
            elif c == TARGET_PALM_DIR:
                col = _put(out, i, col, palm_cmd[i])
            else:  # REACH_TIME
                out[i, col] = np.float32(np.float64(steps[i]) / np.float64(timeout_steps))
                col += 1
        for j in range(out.shape[1]):
            v = out[i, j]
            if v < lo:
                out[i, j] = lo
            elif v > hi:
                out[i, j] = hi


class CompiledObservations:
    """Both branches' observations of one record: ``terms`` branch -> the record's term names."""

    def __init__(self, terms: dict[BranchName, tuple[str, ...]], clip: float) -> None:
        self.codes = {
            br: np.array([CODES[t] for t in names], dtype=np.int64) for br, names in terms.items()
        }
        self.clip = float(clip)

    def __call__(self, t: TermInputs, branch: BranchName, out: np.ndarray) -> None:
        """Write ``branch``'s (m, d) float32 observation of ``t`` into ``out``."""
        f = t.frame
        sin, cos = t.gait_sin_cos
        _observe(
            self.codes[branch],
            branch == "arm",
            f.lin_vel,
            f.ang_vel,
            f.gravity,
            f.height,
            t.commands,
            sin,
            cos,
            f.joint_pos["loco"],
            f.joint_pos["arm"],
            f.joint_vel["loco"],
            f.joint_vel["arm"],
            t.actions["loco"],
            t.actions["arm"],
            f.ee,
            t.target,
            t.palm_cmd,
            t.steps_since_spawn,
            float(t.level.timeout_steps),
            float(t.policy_dt),
            self.clip,
            out,
        )
