"""A part's visible geometry from its MJCF model, as Rerun primitives.

The recording draws each robot and helicopter with the geoms MuJoCo renders (groups 0–2)
and the collision geoms (group 3) the model gives a colour of its own (an e-puck's shell
and wheels; not an mCX2's grey crash volumes), logged once as static children of an
entity whose pose is logged every tick: the 3-D view shows an e-puck as its body, board,
marker and wheels and an mCX2 as its fuselage, rotor discs and marker bar, in the model's
own colours and sizes (one source of truth: the model file).
"""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

VISIBLE_GROUPS = (0, 1, 2)  # what MuJoCo's viewer shows by default
DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)  # a geom given no colour


def _quat_xyzw(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(mat).reshape(9))
    return np.roll(q, -1)  # MuJoCo's w, x, y, z → Rerun's x, y, z, w


def part_shapes(model: mujoco.MjModel, frame: int) -> dict[str, rr.AsComponents]:
    """The visible geoms of the part attached at body `frame` (every body under its root),
    posed in that body's frame at the model's reference configuration: a Rerun archetype
    per geom type present ("boxes", "cylinders", "capsules", "ellipsoids", "mesh")."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    origin, rot = data.xpos[frame], data.xmat[frame].reshape(3, 3)
    root = model.body_rootid[frame]
    rows: dict[int, list] = {}
    for g in range(model.ngeom):
        b = model.geom_bodyid[g]
        if b == 0 or model.body_rootid[b] != root or not _shown(model, g):
            continue
        pos = rot.T @ (data.geom_xpos[g] - origin)
        mat = rot.T @ data.geom_xmat[g].reshape(3, 3)
        rows.setdefault(int(model.geom_type[g]), []).append((g, pos, mat))
    out: dict[str, rr.AsComponents] = {}
    for kind, geoms in rows.items():
        colours = [np.round(255 * _rgba(model, g)).astype(np.uint8) for g, _, _ in geoms]
        sizes = np.array([model.geom_size[g] for g, _, _ in geoms])
        pos = np.array([p for _, p, _ in geoms])
        quats = np.array([_quat_xyzw(m) for _, _, m in geoms])
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            out["boxes"] = rr.Boxes3D(half_sizes=sizes, centers=pos, quaternions=quats,
                                      colors=colours, fill_mode="solid")  # fmt: skip
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            out["cylinders"] = rr.Cylinders3D(lengths=2 * sizes[:, 1], radii=sizes[:, 0],
                                              centers=pos, quaternions=quats, colors=colours,
                                              fill_mode="solid")  # fmt: skip
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            # Rerun's capsule runs from its translation along +z; MuJoCo's is centred.
            ends = pos - np.array([m[:, 2] for _, _, m in geoms]) * sizes[:, 1:2]
            out["capsules"] = rr.Capsules3D(lengths=2 * sizes[:, 1], radii=sizes[:, 0],
                                            translations=ends, quaternions=quats,
                                            colors=colours, fill_mode="solid")  # fmt: skip
        elif kind in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID):
            half = sizes if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID else sizes[:, :1].repeat(3, 1)
            out["ellipsoids"] = rr.Ellipsoids3D(half_sizes=half, centers=pos, quaternions=quats,
                                                colors=colours, fill_mode="solid")  # fmt: skip
        elif kind == mujoco.mjtGeom.mjGEOM_MESH:
            out["mesh"] = _meshes(model, geoms)
    return out


def _shown(model: mujoco.MjModel, g: int) -> bool:
    group, rgba = model.geom_group[g], model.geom_rgba[g]
    if rgba[3] == 0.0:
        return False
    return group in VISIBLE_GROUPS or (group == 3 and not np.allclose(rgba, DEFAULT_RGBA))


def _rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    """A geom's colour as MuJoCo draws it: its material's where it has one."""
    m = model.geom_matid[g]
    return model.mat_rgba[m] if m >= 0 else model.geom_rgba[g]


def _meshes(model: mujoco.MjModel, geoms: list) -> rr.Mesh3D:
    """Mesh geoms merged into one triangle mesh in the part's frame."""
    verts, faces, colours, base = [], [], [], 0
    for g, pos, mat in geoms:
        k = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[k], model.mesh_vertnum[k]
        f0, nf = model.mesh_faceadr[k], model.mesh_facenum[k]
        verts.append(model.mesh_vert[v0 : v0 + nv] @ mat.T + pos)
        faces.append(model.mesh_face[f0 : f0 + nf] + base)
        colours.append(np.tile(np.round(255 * _rgba(model, g)).astype(np.uint8), (nv, 1)))
        base += nv
    return rr.Mesh3D(vertex_positions=np.concatenate(verts), triangle_indices=np.concatenate(faces),
                     vertex_colors=np.concatenate(colours))  # fmt: skip


def log_part_shapes(recorder, entity: str, model: mujoco.MjModel, frame: int) -> None:
    """`part_shapes` logged as static children of `entity` (whose pose the bed logs)."""
    for name, shapes in part_shapes(model, frame).items():
        recorder.log(f"{entity}/{name}", shapes, static=True)
