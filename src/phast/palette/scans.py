"""Built-in SCANs: ``Direct``, ``ProjectToLine`` and ``RotateAbout`` (docs/design.md §5, paper §4).

All three turn the normalized input ``u`` (components in [-1, 1], world frame) into motion
with their ``speed`` (m/s at full input) or ``rate`` (deg/s at full input) times ``dt``. The
defaults, :data:`NOMINAL_SPEED_M_S` and :data:`NOMINAL_RATE_DEG_S`, are what an operator
expects at full deflection of its input device. A ``target`` may be a blackboard entry
(``target="{goal}"``), read every tick; while it is empty the SCAN leaves the pose as it is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from phast.geometry import (
    Pose,
    quat_from_rotvec,
    quat_mul,
    quat_normalize,
    rotate_pose_about,
)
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
_EPS = 1e-9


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
            k = speed * dt
            p = pose.position
            pos = (p[0] + k * u[0], p[1] + k * u[1], p[2] + k * u[2])
            if len(u) < 6 or (u[3] == 0.0 and u[4] == 0.0 and u[5] == 0.0):
                return Pose(pos, pose.quat)
            a = rate * dt
            dq = quat_from_rotvec((a * u[3], a * u[4], a * u[5]))
            return Pose(pos, quat_normalize(quat_mul(dq, pose.quat)))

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
        sqrt = math.sqrt

        def project_to_line(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            goal = target.value
            if goal is None:
                return pose
            p = pose.position
            t = goal.pose.position
            lx = t[0] - p[0]
            ly = t[1] - p[1]
            lz = t[2] - p[2]
            n = sqrt(lx * lx + ly * ly + lz * lz)
            if n < _EPS:
                return pose
            lx /= n
            ly /= n
            lz /= n
            s = speed * dt * (u[0] * lx + u[1] * ly + u[2] * lz)
            if s > n:
                s = n
            return Pose((p[0] + s * lx, p[1] + s * ly, p[2] + s * lz), pose.quat)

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
        sqrt = math.sqrt
        atan2 = math.atan2
        px, py, pz = point_local

        def rotate_about(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            goal = target.value
            if goal is None:
                return pose
            lo = pose.position
            lt = goal.pose.position
            rim_radius = goal.radius_m
            hx = lt[0] - lo[0]
            hy = lt[1] - lo[1]
            hn = sqrt(hx * hx + hy * hy)
            if hn < _EPS:
                return pose
            hx /= hn
            hy /= hn
            push = u[0] * hx + u[1] * hy
            if push == 0.0:
                return pose
            # Pouring point: the rim point facing the object.
            pcx = lt[0] - rim_radius * hx
            pcy = lt[1] - rim_radius * hy
            pcz = lt[2]
            l1x, l1y, l1z = lt[0] - pcx, lt[1] - pcy, lt[2] - pcz
            l2x, l2y, l2z = lo[0] - pcx, lo[1] - pcy, lo[2] - pcz
            rx = l1y * l2z - l1z * l2y
            ry = l1z * l2x - l1x * l2z
            rz = l1x * l2y - l1y * l2x
            # Reference axis ẑ × ĥ = (−h_y, h_x, 0).
            fx, fy = -hy, hx
            rn = sqrt(rx * rx + ry * ry + rz * rz)
            if rn < 1e-6:
                rx, ry, rz = fx, fy, 0.0
            else:
                rx /= rn
                ry /= rn
                rz /= rn
                if rx * fx + ry * fy < 0.0:
                    rx, ry, rz = -rx, -ry, -rz
            # Signed tilt of the up axis about r (positive = top towards the target).
            w, x, y, z = pose.quat
            ux = 2.0 * (x * z + w * y)
            uy = 2.0 * (y * z - w * x)
            uz = 1.0 - 2.0 * (x * x + y * y)
            # (ẑ × up) · r = (−uy, ux, 0) · r
            signed = atan2(-uy * rx + ux * ry, uz)
            angle = rate * dt * push
            if angle < 0.0:
                lowest = -signed if signed > 0.0 else 0.0  # back to upright, no further
                if angle < lowest:
                    angle = lowest
            else:
                room = max_tilt - signed
                if angle > room:
                    angle = room if room > 0.0 else 0.0
            if angle == 0.0:
                return pose
            # Pivot: the keypoint in the world, for the composed pose.
            tx = 2.0 * (y * pz - z * py)
            ty = 2.0 * (z * px - x * pz)
            tz = 2.0 * (x * py - y * px)
            pivot = (
                lo[0] + px + w * tx + (y * tz - z * ty),
                lo[1] + py + w * ty + (z * tx - x * tz),
                lo[2] + pz + w * tz + (x * ty - y * tx),
            )
            return rotate_pose_about(pose, pivot, (rx, ry, rz), angle)

        return rotate_about
