"""A MuJoCo model as Foxglove sees it: a frame per body, the geoms as scene entities.

Frames
    Every body is the frame ``body/<name>`` (``body/b_1``, ``body/hand/hand``,
    ``body/bottle``), a child of ``world`` (MuJoCo's world frame is PHAST's world frame):
    :meth:`MujocoView.transforms` copies ``MjData``'s ``xpos``/``xquat``, each tick, without
    arithmetic. (A kinematic tree of frames would need each body's pose relative to its parent,
    several times the work per tick for the same picture.)

Entities
    :meth:`MujocoView.scene_update` makes one ``SceneEntity`` per body that has visible geoms
    (groups 0-2, as MuJoCo's viewer shows by default), frame-locked to the body's frame, so
    Foxglove moves them with the transforms and the scene is sent once. The world body's geoms
    are split into entities by the first word of their names (``table_top`` and
    ``table_leg_0`` make the entity ``table``; ``floor``; ``pedestal``). Boxes, spheres,
    cylinders and planes become Foxglove's primitives of the same size; capsules a cylinder
    with two spheres; meshes (the JACO's links) triangle lists of the compiled model's mesh
    vertices and faces, in the geom's frame. Colours are the materials' (a textured material:
    its texture's mean colour), else the geom's ``rgba``.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import mujoco
import numpy as np
from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    FrameTransforms,
    JointStates,
    Point3,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TriangleListPrimitive,
    Vector3,
)
from foxglove.messages import Pose as FoxglovePose

from phast.interop.foxglove.finite import array_finite
from phast.interop.foxglove.messages import WORLD_FRAME, joint_states, timestamp

BODY_PREFIX = "body/"
VISIBLE_GROUPS = 3
"""Geoms in groups below this are drawn (MuJoCo's viewer shows groups 0, 1 and 2)."""
PLANE_SIZE_M = 4.0
"""Edge of the square drawn for an infinite plane."""


def body_frame(model: mujoco.MjModel, body: int) -> str:
    """The frame name of a body (``world`` for the world body)."""
    if body == 0:
        return WORLD_FRAME
    name = model.body(body).name or f"body_{body}"
    return BODY_PREFIX + name


def _pose(pos: np.ndarray, quat_wxyz: np.ndarray) -> FoxglovePose:
    return FoxglovePose(position=Vector3(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                        orientation=Quaternion(x=float(quat_wxyz[1]), y=float(quat_wxyz[2]),
                                               z=float(quat_wxyz[3]), w=float(quat_wxyz[0])))


def _color(rgba: np.ndarray) -> Color:
    return Color(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def geom_rgba(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """The colour MuJoCo draws a geom with (a texture counts with its mean colour)."""
    mat = int(model.geom_matid[geom])
    if mat < 0:
        return np.asarray(model.geom_rgba[geom], dtype=float)
    rgba = np.asarray(model.mat_rgba[mat], dtype=float).copy()
    tex = int(model.mat_texid[mat, int(mujoco.mjtTextureRole.mjTEXROLE_RGB)])
    if tex >= 0:
        n = int(model.tex_nchannel[tex])
        size = int(model.tex_width[tex]) * int(model.tex_height[tex]) * n
        adr = int(model.tex_adr[tex])
        pixels = np.asarray(model.tex_data[adr:adr + size], dtype=float).reshape(-1, n)
        rgba[:3] *= pixels[:, :3].mean(axis=0) / 255.0
    return rgba


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The vector ``v`` rotated by the unit quaternion ``q`` = (w, x, y, z)."""
    w, u = q[0], q[1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


@dataclass(frozen=True)
class _Group:
    entity: str
    frame: str
    geoms: tuple[int, ...]


class MujocoView:
    """Frames, entities and joint states of one compiled MuJoCo model (see module doc).

    ``joints``: the hinge or slide joints to report in :meth:`joint_states` (default: every
    hinge and slide joint of the model).
    """

    def __init__(self, model: mujoco.MjModel, joints: tuple[str, ...] | None = None) -> None:
        self.model = model
        nb = model.nbody
        self.frames = tuple(body_frame(model, b) for b in range(nb))
        self.child_frames = self.frames[1:]
        hinge_slide = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        if joints is None:
            ids = [j for j in range(model.njnt) if int(model.jnt_type[j]) in hinge_slide]
        else:
            ids = []
            for name in joints:
                j = model.joint(name).id
                if int(model.jnt_type[j]) not in hinge_slide:
                    raise ValueError(f"joint {name!r} is not a hinge or slide joint")
                ids.append(j)
        self.joint_names = tuple(model.joint(j).name for j in ids)
        self._qpos = np.asarray([model.jnt_qposadr[j] for j in ids], dtype=int)
        self._dof = np.asarray([model.jnt_dofadr[j] for j in ids], dtype=int)
        self.groups = self._groups()

    # --- static: the scene ---------------------------------------------------------------
    def _groups(self) -> tuple[_Group, ...]:
        m = self.model
        by_key: dict[tuple[str, str], list[int]] = defaultdict(list)
        for g in range(m.ngeom):
            if int(m.geom_group[g]) >= VISIBLE_GROUPS or geom_rgba(m, g)[3] <= 0.0:
                continue
            body = int(m.geom_bodyid[g])
            if body == 0:
                name = m.geom(g).name or f"geom_{g}"
                entity = name.split("_")[0]
            else:
                entity = m.body(body).name or f"body_{body}"
            by_key[(entity, self.frames[body])].append(g)
        return tuple(_Group(e, f, tuple(gs)) for (e, f), gs in by_key.items())

    def entity(self, group: _Group, t_ns: int) -> SceneEntity:
        m = self.model
        cubes: list[CubePrimitive] = []
        spheres: list[SpherePrimitive] = []
        cylinders: list[CylinderPrimitive] = []
        triangles: list[TriangleListPrimitive] = []
        for g in group.geoms:
            kind = int(m.geom_type[g])
            size = m.geom_size[g]
            pose = _pose(m.geom_pos[g], m.geom_quat[g])
            color = _color(geom_rgba(m, g))
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                cubes.append(CubePrimitive(pose=pose, color=color, size=Vector3(
                    x=2 * float(size[0]), y=2 * float(size[1]), z=2 * float(size[2]))))
            elif kind == mujoco.mjtGeom.mjGEOM_PLANE:
                sx = 2 * float(size[0]) or PLANE_SIZE_M
                sy = 2 * float(size[1]) or PLANE_SIZE_M
                cubes.append(CubePrimitive(pose=pose, color=color,
                                           size=Vector3(x=sx, y=sy, z=0.001)))
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                d = 2 * float(size[0])
                spheres.append(SpherePrimitive(pose=pose, color=color,
                                               size=Vector3(x=d, y=d, z=d)))
            elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
                spheres.append(SpherePrimitive(pose=pose, color=color, size=Vector3(
                    x=2 * float(size[0]), y=2 * float(size[1]), z=2 * float(size[2]))))
            elif kind in (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE):
                d, h = 2 * float(size[0]), 2 * float(size[1])
                cylinders.append(CylinderPrimitive(pose=pose, color=color, bottom_scale=1.0,
                                                   top_scale=1.0,
                                                   size=Vector3(x=d, y=d, z=h)))
                if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                    axis = _rotate(m.geom_quat[g], np.array([0.0, 0.0, 0.5 * h]))
                    for sign in (1.0, -1.0):
                        spheres.append(SpherePrimitive(
                            pose=_pose(m.geom_pos[g] + sign * axis, m.geom_quat[g]),
                            color=color, size=Vector3(x=d, y=d, z=d)))
            elif kind == mujoco.mjtGeom.mjGEOM_MESH:
                triangles.append(self._mesh(g, pose, color))
        return SceneEntity(timestamp=timestamp(t_ns), frame_id=group.frame, id=group.entity,
                           frame_locked=True, cubes=cubes, spheres=spheres, cylinders=cylinders,
                           triangles=triangles)

    def _mesh(self, geom: int, pose: FoxglovePose, color: Color) -> TriangleListPrimitive:
        m = self.model
        mesh = int(m.geom_dataid[geom])
        va, vn = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
        fa, fn = int(m.mesh_faceadr[mesh]), int(m.mesh_facenum[mesh])
        verts = m.mesh_vert[va:va + vn].tolist()
        faces = m.mesh_face[fa:fa + fn].reshape(-1).tolist()
        return TriangleListPrimitive(pose=pose, color=color,
                                     points=[Point3(x=v[0], y=v[1], z=v[2]) for v in verts],
                                     indices=faces)

    @property
    def entity_ids(self) -> tuple[str, ...]:
        return tuple(g.entity for g in self.groups)

    def scene_update(self, t_ns: int) -> SceneUpdate:
        """Every entity of the scene (static geometry; it moves with the body frames)."""
        return SceneUpdate(entities=[self.entity(g, t_ns) for g in self.groups])

    # --- per tick: frames and joints -----------------------------------------------------
    def transforms(self, data: mujoco.MjData, t_ns: int) -> FrameTransforms | None:
        """Every body's pose in ``world`` (``None`` if the state is not finite)."""
        xpos = data.xpos
        xquat = data.xquat
        if not (array_finite(xpos) and array_finite(xquat)):
            return None
        ts = timestamp(t_ns)
        return FrameTransforms(transforms=[
            FrameTransform(timestamp=ts, parent_frame_id=WORLD_FRAME, child_frame_id=child,
                           translation=Vector3(x=t[0], y=t[1], z=t[2]),
                           rotation=Quaternion(x=q[1], y=q[2], z=q[3], w=q[0]))
            for child, t, q in zip(self.child_frames, xpos[1:].tolist(), xquat[1:].tolist(),
                                   strict=True)])

    def joint_states(self, data: mujoco.MjData, t_ns: int) -> JointStates | None:
        """Angles (rad) and speeds (rad/s) of :attr:`joint_names` (``None`` if not finite)."""
        return joint_states(self.joint_names, data.qpos[self._qpos].tolist(),
                            data.qvel[self._dof].tolist(), t_ns)
