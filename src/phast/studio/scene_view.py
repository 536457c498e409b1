"""What the run view's 3D scene is drawn from: the scene's objects as shapes, and the arm.

:func:`scene_json` describes a :class:`~phast.scene.Scene` once, at the start of a run: the
table top, every object with its shape in its body frame (cylinders with their opening,
cuboids), its keypoints and its start pose; frames then carry the poses. World frame: x
forward, y left, z up, metres; poses are ``[x, y, z, qw, qx, qy, qz]``.

:func:`arm_reader` gives, for a simulated arm that has links, a function returning the
points of its kinematic chain now (the base, each joint's body, the hand), read from the
simulation in the trial's thread; for an arm without links (the kinematic end effector) it
gives ``None`` and the page draws a schematic arm from the base to the end effector.

:func:`arm_meshes` gives, for the MuJoCo arm, the JACO drawn as MuJoCo draws it: the meshes
of the compiled model (loaded by MuJoCo from the installed ``dm_control`` package, as the
demo's frames are rendered from them; nothing is copied), each mesh geom of the arm's bodies
with its place in its body and its colour — and a function returning every such body's pose
now, for the frames.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from phast.geometry import Pose, Vec3
from phast.robots.base import Robot
from phast.scene.model import Cuboid, Cylinder, Scene


def pose_list(pose: Pose) -> list[float]:
    """``[x, y, z, qw, qx, qy, qz]`` (metres; unit quaternion)."""
    return [*pose.position, *pose.quat]


def scene_json(scene: Scene) -> dict[str, Any]:
    """The scene as the 3D view draws it (see the module docstring)."""
    objects = []
    for obj in scene.objects:
        shape: dict[str, Any] | None = None
        if isinstance(obj.shape, Cylinder):
            shape = {"type": "cylinder", "radius_m": obj.shape.radius_m,
                     "height_m": obj.shape.height_m, "bottom_z_m": obj.shape.bottom_z_m,
                     "opening_radius_m": obj.shape.opening_radius_m}
        elif isinstance(obj.shape, Cuboid):
            shape = {"type": "cuboid", "size_m": list(obj.shape.size_m)}
        objects.append({"name": obj.name, "pose": pose_list(obj.pose), "shape": shape,
                        "keypoints": {k: list(v) for k, v in obj.keypoints.items()},
                        "fill_ml": obj.contents_ml})
    table = scene.table
    return {"name": scene.name, "task": scene.task, "time_limit_s": scene.time_limit_s,
            "table": {"center_m": list(table.center_m), "size_m": list(table.size_m),
                      "top_z_m": table.top_z_m},
            "objects": objects, "grasped": scene.grasped,
            "workspace": {"min_m": list(scene.safety.workspace_min_m),
                          "max_m": list(scene.safety.workspace_max_m)}}


def arm_reader(robot: Robot) -> Callable[[], list[Vec3]] | None:
    """The points of the arm's chain, base first, or ``None`` (see the module docstring)."""
    from phast.sim.mujoco_robot import MujocoRobot  # the studio draws the JACO's links

    if not isinstance(robot, MujocoRobot):
        return None
    from phast.sim.mujoco_scene import ARM_JOINTS, HAND_BODY

    model, data = robot.model, robot.data
    bodies = [int(model.jnt_bodyid[model.joint(name).id]) for name in ARM_JOINTS]
    bodies.append(int(model.body(HAND_BODY).id))
    chain = [bodies[0]]
    for b in bodies[1:]:
        if b != chain[-1]:
            chain.append(b)
    rows = tuple(chain)
    base = int(model.body_parentid[rows[0]])

    def read() -> list[Vec3]:
        xpos = data.xpos
        points: list[Vec3] = [(float(xpos[base][0]), float(xpos[base][1]),
                               float(xpos[base][2]))]
        for r in rows:
            p = xpos[r]
            points.append((float(p[0]), float(p[1]), float(p[2])))
        return points

    return read


MESH_DIGITS = 5
"""Decimals of the mesh vertices sent to the page (0.01 mm)."""


def arm_meshes(robot: Robot) -> tuple[dict[str, Any], Callable[[], list[list[float]]]] | None:
    """The arm's meshes and a reader of its bodies' poses, or ``None`` (see the module
    docstring). Meshes: ``{name, vertices: [x, y, z, ...], faces: [i, j, k, ...]}`` in the
    geom's frame (metres); geoms: ``{body, mesh, pos, quat, rgba}``, ``body`` an index into
    ``bodies`` and ``mesh`` into ``meshes``; the reader gives ``[x, y, z, qw, qx, qy, qz]`` per
    body, world frame."""
    from phast.sim.mujoco_robot import MujocoRobot

    if not isinstance(robot, MujocoRobot):
        return None
    import mujoco

    from phast.interop.foxglove.mujoco_view import VISIBLE_GROUPS, geom_rgba
    from phast.sim.mujoco_scene import ARM_JOINTS

    model, data = robot.model, robot.data
    base = int(model.body_parentid[int(model.jnt_bodyid[model.joint(ARM_JOINTS[0]).id])])

    def in_arm(body: int) -> bool:
        while body > 0:
            if body == base:
                return True
            body = int(model.body_parentid[body])
        return False

    bodies: list[int] = []
    meshes: list[dict[str, Any]] = []
    mesh_index: dict[int, int] = {}
    geoms: list[dict[str, Any]] = []
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if int(model.geom_type[g]) != int(mujoco.mjtGeom.mjGEOM_MESH) or not in_arm(body) \
                or int(model.geom_group[g]) >= VISIBLE_GROUPS:
            continue
        rgba = geom_rgba(model, g)
        if rgba[3] <= 0.0:
            continue
        mesh = int(model.geom_dataid[g])
        if mesh not in mesh_index:
            va, vn = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
            fa, fn = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
            mesh_index[mesh] = len(meshes)
            meshes.append({"name": model.mesh(mesh).name,
                           "vertices": [round(float(v), MESH_DIGITS)
                                        for v in model.mesh_vert[va:va + vn].reshape(-1)],
                           "faces": [int(i) for i in model.mesh_face[fa:fa + fn].reshape(-1)]})
        if body not in bodies:
            bodies.append(body)
        geoms.append({"body": bodies.index(body), "mesh": mesh_index[mesh],
                      "pos": [float(x) for x in model.geom_pos[g]],
                      "quat": [float(x) for x in model.geom_quat[g]],
                      "rgba": [round(float(x), 3) for x in rgba]})
    if not geoms:
        return None
    rows = tuple(bodies)

    def read() -> list[list[float]]:
        xpos, xquat = data.xpos, data.xquat
        return [[*(float(v) for v in xpos[b]), *(float(v) for v in xquat[b])] for b in rows]

    description = {"bodies": [model.body(b).name for b in bodies], "meshes": meshes,
                   "geoms": geoms, "source": "dm_control's Kinova JACO, as MuJoCo loads it"}
    return description, read
