"""What the run view's 3D scene is drawn from: the scene's objects as shapes, and the arm.

:func:`scene_json` describes a :class:`~phast.scene.Scene` once, at the start of a run: the
table top, every object with its shape in its body frame (cylinders with their opening,
cuboids), its keypoints and its start pose; frames then carry the poses. World frame: x
forward, y left, z up, metres; poses are ``[x, y, z, qw, qx, qy, qz]``.

:func:`arm_reader` gives, for a simulated arm that has links, a function returning the
points of its kinematic chain now (the base, each joint's body, the hand), read from the
simulation in the trial's thread; for an arm without links (the kinematic end effector) it
gives ``None`` and the page draws a schematic arm from the base to the end effector.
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
