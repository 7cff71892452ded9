"""The reward terms of ``ablate.sim.rewards``, all of a step's in three calls, the same bits.

``rewards.py`` states each term as numpy over the envs; that is the definition, and a
test holds this module to it bit for bit. Term by term, numpy's per-call dispatch costs
more than the arithmetic (docs/task.md has the figures). Here one compiled pass (numba)
computes every term's value, or the argument of its exponential, for every env; numpy's
own ``exp`` then runs once over all the arguments; a second pass applies what follows
the exponential, the record's weights and each branch's sum. Which term a row is, and
whether it is exponential, comes from the term table (``ablate.spec.terms``); the passes
dispatch on its codes, one ``if`` per term: a plain branch that numba compiles and inlines
like any other, where a table of compiled functions would be an indirect call per term.

Why the exponential stays numpy's: with AVX-512, numpy evaluates ``exp`` with its own
vector code, which differs from the C library's (what compiled code calls) in the last bit
of some arguments; the same holds for ``tanh`` and ``arccos``, so those two stay numpy's
too. Each is lane-independent (an element's result does not depend on its neighbours), so
one call over all the arguments gives each the bits of the term's own call. The rest is
IEEE arithmetic in the definition's order, with no contraction into fused multiply-adds
(numba's default); sums over an axis follow numpy's order (``compiled_sums``).
"""

from __future__ import annotations

import numba
import numpy as np

from ablate.sim.compiled_sums import _envs_inner, _row_sum
from ablate.sim.reaching import palm_angle
from ablate.sim.terms import TermInputs
from ablate.spec.schema import BRANCHES, BranchName
from ablate.spec.terms import REWARD_TERM_ROWS, REWARD_TERM_TABLE

# one code per (branch, term), the rows' meaning in the compiled passes: the table's
CODES: dict[str, dict[str, int]] = {
    br: {name: row.code for name, row in rows.items()} for br, rows in REWARD_TERM_ROWS.items()
}
# the terms whose value is (a function of) an exponential, computed by numpy between the passes
_EXP_CODES = frozenset(t.code for t in REWARD_TERM_TABLE if t.exponential)

# the codes the passes dispatch on, as module constants (numba freezes them when compiling)
_L, _A = CODES["loco"], CODES["arm"]
VX, VY, VYAW, HEIGHT, ORIENTATION = _L["vx"], _L["vy"], _L["vyaw"], _L["height"], _L["orientation"]
GAIT, COM_STABILITY, LEG_POSTURE = _L["gait"], _L["com_stability"], _L["leg_posture"]
STANDING_STILL, FOOT_STABILITY, FOOT_SLIP = (
    _L["standing_still"],
    _L["foot_stability"],
    _L["foot_slip"],
)
ACTION_RATE, JERK, ENERGY, ALIVE = _L["action_rate"], _L["jerk"], _L["energy"], _L["alive"]
LIN_VEL_Z, ANG_VEL_XY, SWING_LIFT = _L["lin_vel_z"], _L["ang_vel_xy"], _L["swing_lift"]
HIP_POS, SWING_HEIGHT = _L["hip_pos"], _L["swing_height"]
DISTANCE, REACHING, FINAL_PUSH, SMOOTH = (
    _A["distance"],
    _A["reaching"],
    _A["final_push"],
    _A["smooth"],
)
PALM_ORIENT, ARM_ACTION_RATE, ARM_JERK = _A["palm_orient"], _A["action_rate"], _A["jerk"]
WORKSPACE_VIOLATION, ARM_ALIVE, GRIPPER = (
    _A["workspace_violation"],
    _A["alive"],
    _A["gripper"],
)

# indices into the per-step parameter vector (record fields and the level's thresholds)
(
    P_VELOCITY,
    P_HEIGHT,
    P_ORIENTATION,
    P_COM,
    P_LEG,
    P_STILL,
    P_SLIP,
    P_SWING_HEIGHT,
    P_NOMINAL_HEIGHT,
    P_MARGIN,
    P_THRESHOLD,
    P_SHARPNESS,
    P_PUSH_RADIUS,
    P_PUSH_PROGRESS,
    P_SMOOTH,
    P_PALM,
    P_WORKSPACE,
    N_PARAMS,
) = range(18)


@numba.njit(cache=True, inline="always")
def _f(flag: bool) -> float:  # pragma: no cover - compiled
    """A bool as numpy casts it to float64."""
    return 1.0 if flag else 0.0


@numba.njit(cache=True)
def _first_pass(  # pragma: no cover - compiled
    codes, exp_rows, p, lin_vel, ang_vel, commands, height, gravity, joint_pos, hip_index,
    contact, left_stance, standing, speed, lift, feet, com, act, prev, prev2, power,
    dist, prev_dist, tanh_dist, palm_angle, ee, arm_act, arm_prev, arm_prev2, values, exp_args,
):  # fmt: skip
    """values[k, i]: term k's value at env i, or exp_args[exp_rows[k], i]: its exponent."""
    n = values.shape[1]
    na, nl, nh = act.shape[1], joint_pos.shape[1], hip_index.shape[0]
    nr = arm_act.shape[1]
    scratch = np.empty(max(na, nl, nh, nr, 1))
    # the layouts numpy's temporaries would have: a ufunc's result takes its inputs' layout;
    # a column selection by an index array (hip_pos) puts the envs innermost
    seq_joint, seq_act, seq_arm = _envs_inner(joint_pos), _envs_inner(act), _envs_inner(arm_act)
    seq_hip = n > 1
    wanted = np.empty((n, 2), dtype=np.bool_)
    for i in range(n):
        wanted[i, 0] = left_stance[i] or standing[i]
        wanted[i, 1] = (not left_stance[i]) or standing[i]
    for k in range(codes.shape[0]):
        c = codes[k]
        out = exp_args[exp_rows[k]] if exp_rows[k] >= 0 else values[k]
        if c == VX:
            for i in range(n):
                d = lin_vel[i, 0] - commands[i, 0]
                out[i] = -(d * d) / p[P_VELOCITY]
        elif c == VY:
            for i in range(n):
                d = lin_vel[i, 1] - commands[i, 1]
                out[i] = -(d * d) / p[P_VELOCITY]
        elif c == VYAW:
            for i in range(n):
                d = ang_vel[i, 2] - commands[i, 2]
                out[i] = -(d * d) / p[P_VELOCITY]
        elif c == HEIGHT:
            for i in range(n):
                d = height[i] - p[P_NOMINAL_HEIGHT]
                out[i] = -(d * d) / p[P_HEIGHT]
        elif c == ORIENTATION:
            for i in range(n):
                g0, g1 = gravity[i, 0], gravity[i, 1]
                out[i] = -(g0 * g0 + g1 * g1) / p[P_ORIENTATION]
        elif c == GAIT:
            for i in range(n):
                both = _f(contact[i, 0] == wanted[i, 0]) + _f(contact[i, 1] == wanted[i, 1])
                out[i] = both / 2.0
        elif c == COM_STABILITY:
            for i in range(n):
                dx = com[i, 0] - (feet[i, 0, 0] + feet[i, 1, 0]) / 2.0
                dy = com[i, 1] - (feet[i, 0, 1] + feet[i, 1, 1]) / 2.0
                out[i] = -(dx * dx + dy * dy) / p[P_COM]
        elif c == LEG_POSTURE:
            for i in range(n):
                for j in range(nl):
                    scratch[j] = joint_pos[i, j] * joint_pos[i, j]
                out[i] = -_row_sum(scratch[:nl], seq_joint) / p[P_LEG]
        elif c == STANDING_STILL:  # times the standing mask after the exponential
            for i in range(n):
                v0, v1 = lin_vel[i, 0], lin_vel[i, 1]
                out[i] = -(v0 * v0 + v1 * v1) / p[P_STILL]
        elif c == FOOT_STABILITY or c == FOOT_SLIP:  # the feet in contact's speed^2
            for i in range(n):
                s0, s1 = speed[i, 0], speed[i, 1]
                slip = _f(contact[i, 0]) * (s0 * s0) + _f(contact[i, 1]) * (s1 * s1)
                out[i] = -slip / p[P_SLIP] if c == FOOT_STABILITY else slip
        elif c == ACTION_RATE or c == JERK or c == ARM_ACTION_RATE or c == ARM_JERK:
            loco = c == ACTION_RATE or c == JERK
            a, a1, a2 = (act, prev, prev2) if loco else (arm_act, arm_prev, arm_prev2)
            m = a.shape[1]
            seq = seq_act if loco else seq_arm
            for i in range(n):
                if c == ACTION_RATE or c == ARM_ACTION_RATE:
                    for j in range(m):
                        d = a[i, j] - a1[i, j]
                        scratch[j] = d * d
                else:
                    for j in range(m):
                        d = (a[i, j] - 2.0 * a1[i, j]) + a2[i, j]
                        scratch[j] = d * d
                out[i] = _row_sum(scratch[:m], seq)
        elif c == ENERGY:
            for i in range(n):
                out[i] = power[i]
        elif c == ALIVE or c == ARM_ALIVE:
            for i in range(n):
                out[i] = 1.0
        elif c == LIN_VEL_Z:
            for i in range(n):
                out[i] = lin_vel[i, 2] * lin_vel[i, 2]
        elif c == ANG_VEL_XY:
            for i in range(n):
                w0, w1 = ang_vel[i, 0], ang_vel[i, 1]
                out[i] = w0 * w0 + w1 * w1
        elif c == SWING_LIFT:
            for i in range(n):
                v = -0.0  # numpy's pairwise sum starts from -0.0
                for f in range(2):
                    r = lift[i, f] / p[P_MARGIN]
                    if r < 0.0:
                        r = 0.0
                    elif r > 1.0:
                        r = 1.0
                    v += _f(not wanted[i, f]) * r
                out[i] = v
        elif c == HIP_POS:
            for i in range(n):
                for j in range(nh):
                    q = joint_pos[i, hip_index[j]]
                    scratch[j] = q * q
                out[i] = _row_sum(scratch[:nh], seq_hip)
        elif c == SWING_HEIGHT:
            for i in range(n):
                v = -0.0
                for f in range(2):
                    d = lift[i, f] - p[P_SWING_HEIGHT]
                    v += _f(not contact[i, f]) * (d * d)
                out[i] = v
        elif c == DISTANCE:
            for i in range(n):
                out[i] = 1.0 - tanh_dist[i]
        elif c == REACHING:  # 1 / (1 + exp(.)) after the exponential
            for i in range(n):
                out[i] = (dist[i] - p[P_THRESHOLD]) / p[P_SHARPNESS]
        elif c == FINAL_PUSH:
            for i in range(n):
                r = (prev_dist[i] - dist[i]) / p[P_PUSH_PROGRESS]
                if r < 0.0:
                    r = 0.0
                elif r > 1.0:
                    r = 1.0
                out[i] = _f(dist[i] < p[P_PUSH_RADIUS]) * r
        elif c == SMOOTH:
            for i in range(n):
                for j in range(nr):
                    d = arm_act[i, j] - arm_prev[i, j]
                    scratch[j] = d * d
                out[i] = -_row_sum(scratch[:nr], seq_arm) / p[P_SMOOTH]
        elif c == PALM_ORIENT:  # its zero without orientation is the second pass's
            for i in range(n):
                out[i] = -(palm_angle[i] * palm_angle[i]) / p[P_PALM]
        elif c == WORKSPACE_VIOLATION:
            for i in range(n):
                e0, e1, e2 = ee[i, 0], ee[i, 1], ee[i, 2]
                r2 = ((-0.0 + e0 * e0) + e1 * e1) + e2 * e2
                out[i] = _f(np.sqrt(r2) > p[P_WORKSPACE])
        else:  # GRIPPER
            for i in range(n):
                out[i] = 0.0


@numba.njit(cache=True)
def _second_pass(  # pragma: no cover - compiled
    codes, exp_rows, branch_of, coefs, standing, use_orientation, exp_values, values, rewards
):  # fmt: skip
    """Finish the exponential terms, weight every row, sum each branch in the record's order."""
    n = values.shape[1]
    for i in range(n):
        total0 = 0.0
        total1 = 0.0
        for k in range(codes.shape[0]):
            c = codes[k]
            row = exp_rows[k]
            if row >= 0:
                e = exp_values[row, i]
                if c == STANDING_STILL:
                    e = _f(standing[i]) * e
                elif c == REACHING:
                    e = 1.0 / (1.0 + e)
                elif c == PALM_ORIENT and not use_orientation:
                    e = 0.0
                values[k, i] = e
            w = values[k, i] * coefs[k]
            values[k, i] = w
            if branch_of[k] == 0:
                total0 = total0 + w
            else:
                total1 = total1 + w
        rewards[i, 0] = total0
        rewards[i, 1] = total1


class CompiledRewards:
    """Both branches' weighted reward terms of one record, in the record's order.

    ``weights``: branch -> term -> the record's weight (``config.rewards``); ``scale``: the
    factor every weight is multiplied by (``policy_dt`` under ``rewards.scale_by_dt``, else 1).
    """

    def __init__(self, weights: dict[BranchName, dict[str, float]], scale: float) -> None:
        names = [(br, name) for br in BRANCHES for name in weights[br]]
        self.codes = np.array([CODES[br][name] for br, name in names], dtype=np.int64)
        self.branch_of = np.array([0 if br == "loco" else 1 for br, _ in names], dtype=np.int64)
        self.coefs = np.array([weights[br][name] * scale for br, name in names])
        exp_rows = np.full(len(names), -1, dtype=np.int64)
        k_exp = 0
        for k, code in enumerate(self.codes):
            if int(code) in _EXP_CODES:
                exp_rows[k] = k_exp
                k_exp += 1
        self.exp_rows = exp_rows
        self.n_exp = k_exp
        self.n_loco = len(weights["loco"])
        self._needs_tanh = "distance" in weights["arm"]
        self._needs_palm = "palm_orient" in weights["arm"]
        self._params_for: object = None
        self._params = np.zeros(N_PARAMS)

    def _parameters(self, t: TermInputs) -> np.ndarray:
        if self._params_for is t.level:
            return self._params
        k, level = t.kernels, t.level
        p = np.zeros(N_PARAMS)
        p[P_VELOCITY] = k.velocity_sigma
        p[P_HEIGHT] = k.height_sigma
        p[P_ORIENTATION] = k.orientation_sigma
        p[P_COM] = k.com_stability_sigma
        p[P_LEG] = k.leg_posture_sigma
        p[P_STILL] = k.standing_still_sigma
        p[P_SLIP] = k.foot_slip_sigma
        p[P_SWING_HEIGHT] = k.swing_height
        p[P_NOMINAL_HEIGHT] = t.nominal_height
        p[P_MARGIN] = t.contact_margin
        p[P_THRESHOLD] = level.pos_threshold
        p[P_SHARPNESS] = k.reaching_sharpness
        # the products as the definitions form them (Python floats, so the same bits)
        p[P_PUSH_RADIUS] = k.final_push_radius * level.pos_threshold
        p[P_PUSH_PROGRESS] = level.pos_threshold * k.final_push_progress
        p[P_SMOOTH] = k.smooth_sigma
        p[P_PALM] = k.palm_orient_sigma
        p[P_WORKSPACE] = t.workspace_radius
        self._params, self._params_for = p, level
        return p

    def __call__(self, t: TermInputs) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(n, 2) rewards ``[loco, arm]`` and per branch its (terms, n) weighted terms."""
        frame = t.frame
        n = t.dist.shape[0]
        tanh_dist = np.tanh(t.dist / t.kernels.distance_scale) if self._needs_tanh else t.dist
        if self._needs_palm and t.level.use_orientation:
            angle = palm_angle(frame.palm_dir, t.palm_cmd)
        else:
            angle = t.dist  # unread: palm_orient is zero without orientation
        values = np.empty((self.codes.size, n))
        exp_args = np.empty((self.n_exp, n))
        _first_pass(
            self.codes,
            self.exp_rows,
            self._parameters(t),
            frame.lin_vel,
            frame.ang_vel,
            t.commands,
            frame.height,
            frame.gravity,
            frame.joint_pos["loco"],
            t.hip_index,
            t.foot_contact,
            t.gait_sin_cos[0] >= 0.0,
            t.standing,
            t.foot_speed,
            t.foot_lift,
            frame.feet_world,
            frame.com_world,
            t.actions["loco"],
            t.prev_actions["loco"],
            t.prev2_actions["loco"],
            frame.power,
            t.dist,
            t.prev_dist,
            tanh_dist,
            angle,
            frame.ee,
            t.actions["arm"],
            t.prev_actions["arm"],
            t.prev2_actions["arm"],
            values,
            exp_args,
        )
        np.exp(exp_args, out=exp_args)
        rewards = np.empty((n, 2))
        _second_pass(
            self.codes,
            self.exp_rows,
            self.branch_of,
            self.coefs,
            t.standing,
            bool(t.level.use_orientation),
            exp_args,
            values,
            rewards,
        )
        return rewards, {"loco": values[: self.n_loco], "arm": values[self.n_loco :]}
