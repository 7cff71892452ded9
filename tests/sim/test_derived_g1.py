"""The shipped mesh-free G1 against Unitree's original, where the original is present."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.spec.contacts import CONTACT_MODES
from ablate.spec.robots import BUNDLED_G1
from tests.helpers import REPO
from tests.sim.configs import make_config
from tests.sim.test_model import _hold_still

# what must be the original's exactly: the tree, the joints, the inertials, the motors
SAME_FIELDS = (
    "body_parentid",
    "body_pos",
    "body_quat",
    "body_mass",
    "body_inertia",
    "body_ipos",
    "body_iquat",
    "jnt_type",
    "jnt_bodyid",
    "jnt_axis",
    "jnt_pos",
    "jnt_range",
    "jnt_limited",
    "jnt_actfrcrange",
    "jnt_actfrclimited",
    "dof_armature",
    "dof_damping",
    "dof_frictionloss",
    "actuator_trnid",
    "actuator_gear",
    "actuator_ctrlrange",
    "actuator_forcerange",
    "geom_bodyid",
    "geom_contype",
    "geom_conaffinity",
    "geom_group",
)


def _names(m: mujoco.MjModel, kind: str, n: int) -> list[str]:
    return [getattr(m, kind)(i).name for i in range(n)]


@pytest.mark.slow
def test_the_derived_g1_has_the_originals_bodies_joints_inertias_and_limits(g1_mjcf: Path) -> None:
    original = mujoco.MjModel.from_xml_path(str(g1_mjcf))
    derived = mujoco.MjModel.from_xml_path(str(BUNDLED_G1))
    assert _names(derived, "body", derived.nbody) == _names(original, "body", original.nbody)
    assert _names(derived, "joint", derived.njnt) == _names(original, "joint", original.njnt)
    assert _names(derived, "actuator", derived.nu) == _names(original, "actuator", original.nu)
    assert (derived.nq, derived.nv, derived.ngeom) == (original.nq, original.nv, original.ngeom)
    for field in SAME_FIELDS:
        np.testing.assert_array_equal(getattr(derived, field), getattr(original, field), field)
    assert derived.nmesh == 0
    meshes = original.geom_type == mujoco.mjtGeom.mjGEOM_MESH
    assert (original.geom_type[~meshes] == derived.geom_type[~meshes]).all()
    np.testing.assert_array_equal(derived.geom_size[~meshes], original.geom_size[~meshes])


def test_the_script_regenerates_the_shipped_file(g1_mjcf: Path) -> None:
    path = REPO / "scripts" / "derive_g1.py"
    module_spec = importlib.util.spec_from_file_location("derive_g1", path)
    assert module_spec is not None and module_spec.loader is not None
    derive_g1 = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(derive_g1)
    shipped = BUNDLED_G1.read_text()
    if f"MuJoCo {mujoco.__version__}." not in shipped:
        pytest.skip(f"the shipped file was derived under another MuJoCo than {mujoco.__version__}")
    text, _ = derive_g1.derive(g1_mjcf)
    assert text == shipped


def test_the_bundled_g1_stands_on_a_fresh_clone(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("ABLATE_G1_MJCF", raising=False)
    config = make_config("unitree_g1_23dof", **{"robot.mjcf": None})
    assert config.robot.mjcf == str(BUNDLED_G1)
    env = LocoManipBatchEnv(config, seed=0, n_envs=2, n_threads=1)
    env.reset()
    for _ in range(50):  # 1 s under the first level's full support
        env.step(np.zeros((2, env.n_actions)))
    assert env.counters["falls"] == 0 and env.counters["diverged"] == 0


@pytest.mark.parametrize("mode", CONTACT_MODES)
def test_the_bundled_g1_stands_five_seconds_in_every_contact_mode(mode: str) -> None:
    falls, min_height = _hold_still(
        "unitree_g1_23dof", support=1.0, contacts=mode, mjcf=str(BUNDLED_G1)
    )
    assert falls == 0 and min_height > 0.8 * 0.78
