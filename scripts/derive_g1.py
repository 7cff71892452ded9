"""Derive the mesh-free G1 that ablate ships from Unitree's MJCF.

    python scripts/derive_g1.py /path/to/unitree_g1_23dof/g1_23dof.xml \
        ablate/robots/unitree_g1_23dof/g1_23dof_nomesh.xml

Same bodies, joints, inertials, actuators, sensors and sites as the original: only the
mesh geoms change. Each becomes a primitive fitted to the mesh's vertices (an oriented
box on the vertices' principal axes, or a capsule along the longest one where that axis is
over 1.6 times the next), keeping its contype/conaffinity, group, density and colour; the
mesh assets and meshdir are dropped, so the file compiles on its own in milliseconds. The
feet's collision spheres are primitives already and are kept as they are.

Fitted primitives are fatter than the meshes they replace, so neighbouring bodies'
collision geoms may overlap at the task's nominal pose (ablate's G1 preset), where the
meshes did not touch: each such body pair gets a ``<contact><exclude>`` (only the
``full`` contact mode sees self-collision at all), listed in the file's header.

The output is deterministic for a given MuJoCo version.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ablate.spec.robots import G1_23DOF  # noqa: E402

CAPSULE_RATIO = 1.6  # longest half-extent over the next: above it, a capsule
TRIM = 2.0  # percent of the vertices left outside the fit at each end of each axis


def _mat_to_quat(rot: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    return quat


def _body_frame_vertices(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """(nv, 3) vertices of a mesh geom in its body's frame."""
    mesh = int(model.geom_dataid[geom])
    start, count = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    verts = model.mesh_vert[start : start + count].astype(np.float64)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[geom])
    return verts @ rot.reshape(3, 3).T + model.geom_pos[geom]


def fit_primitive(verts: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """(mjtGeom type, size, pos, quat) of a box or capsule fitted to (nv, 3) vertices."""
    centre = verts.mean(axis=0)
    _, _, vt = np.linalg.svd(verts - centre, full_matrices=False)
    axes = vt.T  # columns: principal axes, longest spread first
    local = (verts - centre) @ axes
    # the central 96% of the vertices on each axis: a few outlying ones (cable lugs, screw
    # heads) would otherwise fatten the primitive into its neighbours
    lo, hi = np.percentile(local, TRIM, axis=0), np.percentile(local, 100.0 - TRIM, axis=0)
    half = (hi - lo) / 2.0
    centre = centre + axes @ ((hi + lo) / 2.0)
    order = np.argsort(half)  # shortest first, so the longest becomes z
    axes, half = axes[:, order], half[order]
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    quat = _mat_to_quat(axes)
    if half[2] > CAPSULE_RATIO * half[1]:
        radius = float(np.sqrt(half[0] * half[1]))
        length = max(float(half[2]) - radius, 1e-4)
        return int(mujoco.mjtGeom.mjGEOM_CAPSULE), np.array([radius, length, 0.0]), centre, quat
    return int(mujoco.mjtGeom.mjGEOM_BOX), np.maximum(half, 1e-4), centre, quat


def derive(source: Path) -> tuple[str, list[tuple[str, str]]]:
    """The derived MJCF text and the body pairs it excludes from self-collision."""
    spec = mujoco.MjSpec.from_file(str(source))
    model = spec.compile()
    for body in spec.bodies:
        bid = model.body(body.name).id
        for k, geom in enumerate(body.geoms):
            g = int(model.body_geomadr[bid]) + k
            if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            gtype, size, pos, quat = fit_primitive(_body_frame_vertices(model, g))
            geom.type = mujoco.mjtGeom(gtype)
            geom.meshname = ""
            geom.size = size
            geom.pos = pos
            geom.quat = quat
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    spec.compiler.meshdir = ""
    excluded = _overlapping_pairs(spec.compile())
    for a, b in excluded:
        spec.add_exclude(bodyname1=a, bodyname2=b)
    text = spec.to_xml()
    digest = hashlib.sha256(source.read_bytes()).hexdigest()
    pairs = "\n".join(f"       {a} / {b}" for a, b in excluded) or "       none"
    header = (
        "<!-- Derived by ablate's scripts/derive_g1.py from Unitree's g1_23dof.xml\n"
        f"     (sha256 {digest}; BSD 3-Clause, see LICENSE beside this file).\n"
        "     Same bodies, joints, inertials, actuators, sensors and sites; every mesh geom is\n"
        "     a fitted box or capsule (same contype/conaffinity/group). Body pairs whose fitted\n"
        "     collision geoms overlap at the task's nominal pose, excluded from self-collision:\n"
        f"{pairs}\n"
        f"     MuJoCo {mujoco.__version__}. -->\n"
    )
    return header + text, excluded


def _overlapping_pairs(model: mujoco.MjModel) -> list[tuple[str, str]]:
    """Robot body pairs with penetrating collision geoms at the task's nominal pose, in the air."""
    data = mujoco.MjData(model)
    for joint, angle in G1_23DOF.nominal_qpos.items():
        data.qpos[model.joint(joint).qposadr[0]] = angle
    data.qpos[2] += 1.0  # clear of the floor: only self-contacts remain
    mujoco.mj_forward(model, data)
    pairs = set()
    for c in data.contact[: data.ncon]:
        b1, b2 = int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])
        if b1 and b2 and c.dist < 0:
            pairs.add(tuple(sorted((model.body(b1).name, model.body(b2).name))))
    return sorted(pairs)


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    source, target = Path(argv[1]), Path(argv[2])
    text, excluded = derive(source)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(text)
    print(f"wrote {target} ({len(excluded)} excluded body pairs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
