"""The contact model (``robot.contacts``): what each mode compiles to, and what the record says."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ablate.sim.model import TARGET_BODY, build_model
from ablate.spec.contacts import CONTACT_MODES
from ablate.spec.diff import diff_records
from ablate.spec.record import make_record
from tests.sim.configs import make_config
from tests.sim.test_model import _hold_still


def _bits(robot: str, mode: str):
    config = make_config(robot, **{"robot.contacts": mode})
    sim = build_model(config)
    m = sim.model
    bits = np.stack([m.geom_contype, m.geom_conaffinity], axis=1).astype(int)
    return config, sim, bits


def _robot_geoms(m: mujoco.MjModel) -> np.ndarray:
    """(ngeom,) bool: geoms on a robot body (not the world, not the target marker)."""
    target = m.body(TARGET_BODY).id
    return (m.geom_bodyid != 0) & (m.geom_bodyid != target)


def _descends(m: mujoco.MjModel, body: int, roots: set[int]) -> bool:
    while body > 0:
        if body in roots:
            return True
        body = int(m.body_parentid[body])
    return False


@pytest.mark.slow
def test_each_mode_changes_exactly_the_geoms_it_names(robot: str) -> None:
    _, sim, full = _bits(robot, "full")
    m = sim.model
    robot_geoms = _robot_geoms(m)
    colliding = robot_geoms & full.any(axis=1)
    feet = {int(f) for f in sim.foot_bodies}
    on_feet = np.array([_descends(m, int(b), feet) for b in m.geom_bodyid])
    assert colliding.sum() > (colliding & on_feet).sum() > 0

    _, _, floor_only = _bits(robot, "floor_only")
    changed = (floor_only != full).any(axis=1)
    # every geom that collided now touches the world only; nothing else moved
    assert not changed[~colliding].any()
    assert (floor_only[colliding] == [1, 0]).all()

    _, _, feet_only = _bits(robot, "feet_only")
    assert (feet_only[~colliding] == full[~colliding]).all()
    assert (feet_only[colliding & on_feet] == [1, 0]).all()
    assert (feet_only[colliding & ~on_feet] == [0, 0]).all()


@pytest.mark.parametrize("mode", CONTACT_MODES)
def test_the_record_says_what_the_compiled_model_does(robot: str, mode: str) -> None:
    config, sim, bits = _bits(robot, mode)
    m = sim.model
    capable = _robot_geoms(m) & bits.any(axis=1)
    summary = config.derived.contacts
    assert config.robot.contacts == mode
    assert summary.contact_geoms == int(capable.sum())
    bodies = tuple(dict.fromkeys(m.body(int(b)).name for b in m.geom_bodyid[capable]))
    assert summary.colliding_bodies == bodies
    # self-collision: two robot geoms on bodies that are not parent and child can touch
    robot_ids = np.flatnonzero(capable)
    touching = any(
        (bits[i, 0] & bits[j, 1]) or (bits[j, 0] & bits[i, 1])
        for k, i in enumerate(robot_ids)
        for j in robot_ids[k + 1 :]
    )
    assert summary.self_collision == touching == (mode == "full")


def test_the_diff_names_a_changed_contact_model() -> None:
    a = make_record(make_config("humanoid", **{"robot.contacts": "full"}))
    b = make_record(make_config("humanoid", **{"robot.contacts": "feet_only"}))
    result = diff_records(a, b)
    assert [d.path for d in result.differences] == ["robot.contacts"]
    derived = {d.path.split("[")[0] for d in result.derived}
    assert {"derived.contacts.contact_geoms", "derived.contacts.self_collision"} <= derived


@pytest.mark.parametrize("mode", CONTACT_MODES)
def test_a_supported_robot_stands_five_seconds_in_every_contact_mode(robot: str, mode: str) -> None:
    falls, min_height = _hold_still(robot, support=1.0, contacts=mode)
    assert falls == 0
    nominal = make_config(robot).robot.nominal_height
    assert nominal is not None and min_height > 0.8 * nominal


def test_a_record_without_a_contact_model_is_refused_not_guessed() -> None:
    from ablate.errors import UserError

    config = make_config("humanoid")
    old = config.model_copy(update={"robot": config.robot.model_copy(update={"contacts": None})})
    with pytest.raises(UserError, match=r"robot\.contacts: .*plan it again"):
        build_model(old)
