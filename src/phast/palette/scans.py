"""Built-in SCANs: ``Direct``, ``ProjectToLine`` and ``RotateAbout`` (docs/design.md §5, paper §4).

Each states its maths; the arithmetic is :mod:`phast.arith.nodes` (the batch kernels'
too): a compiled node reads the world and calls it.

All three turn the normalized input ``u`` (components in [-1, 1], world frame) into motion
with their ``speed`` (m/s at full input) or ``rate`` (deg/s at full input) times ``dt``. The
defaults, :data:`NOMINAL_SPEED_M_S` and :data:`NOMINAL_RATE_DEG_S`, are what an operator
expects at full deflection of its input device. A ``target`` may be a blackboard entry
(``target="{goal}"``), read every tick; while it is empty the SCAN leaves the pose as it is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from phast.arith.nodes import direct_step, project_step, rotate_step
from phast.geometry import Pose
from phast.palette.base import Scan, ScanFn
from phast.palette.blackboard import Blackboard, object_entry
from phast.palette.ports import Port
from phast.palette.registry import register
from phast.world import World

NOMINAL_SPEED_M_S = 0.10
"""The SCANs' default linear speed at full input (m/s): what full deflection means."""
NOMINAL_RATE_DEG_S = 30.0
"""The SCANs' default angular rate at full input (deg/s)."""

_OBJECT = Port("object", "object", "the controlled object (the grasped object, else ee)")
_SPEED = Port(
    "speed", "float", "linear speed at full input", unit="m/s", default=NOMINAL_SPEED_M_S,
    low=0.0, high=2.0, low_open=True,
)
_RATE = Port(
    "rate", "float", "angular rate at full input", unit="deg/s", default=NOMINAL_RATE_DEG_S,
    low=0.0, high=360.0, low_open=True,
)
_new = tuple.__new__


@register
class Direct(Scan):
    """Plain teleoperation: translate by ``u[0:3]``, rotate by ``u[3:6]`` if present.

    Translation is ``speed·dt·u[0:3]`` metres in the world frame; rotation is the rotation
    vector ``rate·dt·u[3:6]`` (degrees → radians) about the object's origin, world frame.
    """

    ID = "Direct"
    PORTS = (_OBJECT, _SPEED, _RATE)

    def compile(self, world: World, board: Blackboard | None = None) -> ScanFn:
        self._object(world)
        speed = float(self.params["speed"])
        rate = math.radians(float(self.params["rate"]))

        def direct(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            moved = direct_step(pose, u, len(u), dt, speed, rate)
            return moved if moved is pose else _new(Pose, moved)

        return direct


@register
class ProjectToLine(Scan):
    """The paper's *project-to*: move ``object`` only along the line from it to ``target``.

    With ``L̂ = (l_t − l_o)/|l_t − l_o|`` and the user's displacement ``δ = speed·dt·u[0:3]``,
    the new position is ``l_o + (δ·L̂) L̂`` (paper Eq. 2, corrected). The orientation is kept.
    The step never passes through the target, and does nothing when object and target coincide.
    """

    ID = "ProjectToLine"
    PORTS = (
        _OBJECT,
        Port("target", "object", "the object to move towards or away from (e.g. the cup)"),
        _SPEED,
    )

    def compile(self, world: World, board: Blackboard | None = None) -> ScanFn:
        self._object(world)
        target = object_entry(world, board if board is not None else Blackboard(),
                              str(self.params["target"]))
        speed = float(self.params["speed"])

        def project_to_line(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            goal = target.value
            if goal is None:
                return pose
            moved = project_step(pose, u, dt, goal.pose.position, speed)
            return moved if moved is pose else _new(Pose, moved)

        return project_to_line


@register
class RotateAbout(Scan):
    """The paper's *rotation*: rotate ``object`` about its keypoint ``point`` to pour into ``target``.

    Axis (paper Eq. 3): ``r = L1 × L2`` with ``L1 = l_t − p_t`` and ``L2 = l_o − p_t``, where
    ``p_t`` is the target's pouring point (the rim point facing the object). ``r`` is normalized
    and oriented along ``ẑ × ĥ`` (``ĥ`` the horizontal unit vector object→target) so that a
    positive angle tips the object's top towards the target; when the points are collinear
    (``r`` ≈ 0) the axis is ``ẑ × ĥ`` itself, the horizontal axis perpendicular to
    object→target. Angle: ``rate·dt·(u·ĥ)``, so pushing towards the target pours and pulling
    back undoes it. The rotation (paper Eq. 4 as the standard Rodrigues rotation) keeps
    ``point`` fixed. Pulling back stops at upright, pushing stops at ``max_tilt``.
    """

    ID = "RotateAbout"
    PORTS = (
        _OBJECT,
        Port("point", "keypoint", "keypoint of object kept fixed (e.g. base, neck)",
             keypoint_of="object"),
        Port("target", "object", "the object poured into (e.g. the cup)"),
        _RATE,
        Port("max_tilt", "float", "tilt at which pushing further has no effect", unit="deg",
             default=150.0, low=0.0, high=180.0, low_open=True),
    )

    def compile(self, world: World, board: Blackboard | None = None) -> ScanFn:
        name = self._object(world)
        obj = world.get(name)
        point_local = obj.keypoints[self.params["point"]]
        target = object_entry(world, board if board is not None else Blackboard(),
                              str(self.params["target"]))
        rate = math.radians(float(self.params["rate"]))
        max_tilt = math.radians(float(self.params["max_tilt"]))

        def rotate_about(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            goal = target.value
            if goal is None:
                return pose
            moved = rotate_step(pose, u, dt, goal.pose.position, goal.radius_m, point_local,
                                rate, max_tilt)
            return moved if moved is pose else _new(Pose, moved)

        return rotate_about
