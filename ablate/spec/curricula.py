"""The named curriculum schedules, expanded into explicit levels.

``paper_table1`` is the dual run's 13-level schedule (Table I of the paper, as detailed in
NOTES.md); ``paper_s6u_40`` is a reconstruction of the unified run's 40-level schedule
from the paper's text. Numbers the sources leave open are chosen here, once, and every
one of them ends up in each run's record (docs/record.md lists the choices).

No torch, no mujoco: this module is on the plan/diff/lock/check/show path.
"""

from __future__ import annotations

from ablate.spec.schema import CommandRanges, CurriculumLevel, TargetSampling


def _r(x: float) -> float:
    """Round away binary noise (0.1 * 3 -> 0.3) so the record reads as the schedule was meant."""
    return round(x, 6)


def paper_table1() -> tuple[CurriculumLevel, ...]:
    """The dual run's 13 levels (L0-4 stand + reach, L5-6 walk, L7-8 fixed palm-down, L9-12 cone).

    Given by NOTES.md: velocity ranges, position and orientation thresholds, cone angles,
    success rates of L0-4, the target radius upper bound 0.28 -> 0.38 over L0-4, L12
    terminal. Chosen here: success rates of L5-11 (+0.02 per level from 0.40), target
    radius 0.18-0.40 from L5 (the paper's final task), target mode (relative L0-1, mixed
    L2-4, absolute from L5, the benchmark's mode), vy/vyaw of L7-12 held at L6's, support
    1.0 in L0-4 fading 0.6, 0.3 and 0 from L7, min_reaches 50/100/150 and min_steps
    20k/50k/100k in the stand/walk/orientation phases.
    """
    levels: list[CurriculumLevel] = []
    stand_threshold = (0.12, 0.10, 0.08, 0.07, 0.06)
    stand_success = (0.30, 0.32, 0.34, 0.36, 0.38)
    stand_radius = (0.28, 0.305, 0.33, 0.355, 0.38)
    for i in range(5):
        levels.append(
            CurriculumLevel(
                commands=CommandRanges(),
                target=TargetSampling(
                    radius=(0.18, stand_radius[i]),
                    mode="relative" if i < 2 else "mixed",
                ),
                pos_threshold=stand_threshold[i],
                support=1.0,
                success_rate=stand_success[i],
                min_reaches=50,
                min_steps=20_000,
            )
        )
    walk = ((0.2, 0.05, 0.10, 0.06, 0.6), (0.3, 0.07, 0.13, 0.05, 0.3))
    for j, (vx, vy, vyaw, threshold, support) in enumerate(walk):
        levels.append(
            CurriculumLevel(
                commands=CommandRanges(vx=(0.0, vx), vy=(-vy, vy), vyaw=(-vyaw, vyaw)),
                target=TargetSampling(radius=(0.18, 0.40), mode="absolute"),
                pos_threshold=threshold,
                support=support,
                success_rate=_r(0.40 + 0.02 * j),
                min_reaches=100,
                min_steps=50_000,
            )
        )
    walking = {"vy": (-0.07, 0.07), "vyaw": (-0.13, 0.13)}
    for j, (vx, orient) in enumerate(((0.35, 2.5), (0.4, 2.0))):
        levels.append(
            CurriculumLevel(
                commands=CommandRanges(vx=(0.0, vx), **walking),
                target=TargetSampling(radius=(0.18, 0.40), mode="absolute"),
                pos_threshold=0.05,
                use_orientation=True,
                orientation_threshold=orient,
                orientation_cone=None,
                support=0.0,
                success_rate=_r(0.44 + 0.02 * j),
                min_reaches=100,
                min_steps=50_000,
            )
        )
    cone = (
        (0.45, 0.35, 1.8, 0.05),
        (0.5, 0.7, 1.5, 0.05),
        (0.55, 1.05, 1.2, 0.04),
        (0.6, 1.4, 1.0, 0.04),
    )
    for j, (vx, half_angle, orient, threshold) in enumerate(cone):
        terminal = j == len(cone) - 1
        levels.append(
            CurriculumLevel(
                commands=CommandRanges(vx=(0.0, vx), **walking),
                target=TargetSampling(radius=(0.18, 0.40), mode="absolute"),
                pos_threshold=threshold,
                use_orientation=True,
                orientation_threshold=orient,
                orientation_cone=half_angle,
                support=0.0,
                success_rate=None if terminal else _r(0.48 + 0.02 * j),
                min_reaches=150,
                min_steps=100_000,
            )
        )
    return tuple(levels)


def paper_s6u_40() -> tuple[CurriculumLevel, ...]:
    """The unified run's 40 levels: reach (0-9), +orient (10-19), +gripper (20-29), +payload (30-39).

    Given by the paper: the four phases; the commanded velocity is reset to zero at each
    phase boundary and re-ramped; orientation is never variable (palm-down only); level 10
    is stand still, targets 0.18-0.28 m, threshold 0.05 m, palm down within 1.5 rad.
    Chosen here: within a phase, step k = 0..9 ramps vx to 0.05 k, vy to +-0.008 k, vyaw to
    +-0.015 k; phase 0's position threshold shrinks 0.12 -> 0.05 and stays 0.05 after; the
    orientation threshold shrinks 1.5 -> 0.6 over phase 1 and stays 1.0 in phases 2-3;
    phase 3 widens the target height by 0.02 k either side and adds a 0.1 (k + 1) kg
    payload; target radius 0.18-0.28 throughout; target mode relative for k < 5, mixed
    after; support 1.0 on levels 0-4, 0.5 on 5-9, 0 from 10; success rate 0.40 everywhere
    (level 39 terminal), min_reaches 50, min_steps 20k.
    """
    reach_threshold = (0.12, 0.11, 0.10, 0.09, 0.08, 0.07, 0.06, 0.06, 0.05, 0.05)
    levels: list[CurriculumLevel] = []
    for phase in range(4):
        for k in range(10):
            index = phase * 10 + k
            vx, vy, vyaw = _r(0.05 * k), _r(0.008 * k), _r(0.015 * k)
            # 0.0 - x, not -x: a -0.0 would read as a difference in canonical JSON
            height = 0.15 + (_r(0.02 * k) if phase == 3 else 0.0)
            if phase == 0:
                orient: float | None = None
            elif phase == 1:
                orient = _r(1.5 - 0.1 * k)
            else:
                orient = 1.0
            levels.append(
                CurriculumLevel(
                    commands=CommandRanges(
                        vx=(0.0, vx), vy=(0.0 - vy, vy), vyaw=(0.0 - vyaw, vyaw)
                    ),
                    target=TargetSampling(
                        radius=(0.18, 0.28),
                        height=(_r(0.0 - height), _r(height)),
                        mode="relative" if k < 5 else "mixed",
                    ),
                    pos_threshold=reach_threshold[k] if phase == 0 else 0.05,
                    use_orientation=phase >= 1,
                    orientation_threshold=orient,
                    orientation_cone=None,
                    gripper=phase >= 2,
                    payload_kg=_r(0.1 * (k + 1)) if phase == 3 else 0.0,
                    support=1.0 if index < 5 else (0.5 if index < 10 else 0.0),
                    success_rate=None if index == 39 else 0.40,
                    min_reaches=50,
                    min_steps=20_000,
                )
            )
    return tuple(levels)


SCHEDULES = {"paper_table1": paper_table1, "paper_s6u_40": paper_s6u_40}
