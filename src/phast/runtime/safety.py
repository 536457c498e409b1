"""The safety stage: every end-effector command is bounded before it reaches the robot.

Whatever the tree, a SCAN (built in or a user's) or a replayed file produced, the command that
leaves :meth:`SafetyStage.apply` is

* finite, with a unit quaternion: a command with a non-finite number or a degenerate
  quaternion (norm below 1e-6) is replaced by the current pose (hold; counted in
  ``rejected``);
* inside the workspace box (the target is clamped into it);
* at most ``max_speed_m_s · dt`` from the current end-effector position and at most
  ``max_rate_deg_s · dt`` of rotation from the current orientation (a longer step is cut
  back along the same line, or the same great circle); a command that had to be clamped or
  cut counts in ``limited``.

The bounds are relative to the *current* (measured) pose, so the robot is never asked to move
faster than the bounds however far a command points. The box holds for every command as long
as the robot is inside it, which the scene guarantees at the start (the step from a point
inside the box towards a point inside the box stays inside, the box being convex).
"""

from __future__ import annotations

import math

from phast.geometry import Pose
from phast.scene.model import SafetyLimits


class SafetyStage:
    """Bounds on steps, speeds and the workspace for one tick period ``dt``."""

    __slots__ = (
        "dt",
        "hi",
        "limited",
        "limits",
        "lo",
        "max_angle_rad",
        "max_step_m",
        "rejected",
    )

    def __init__(self, limits: SafetyLimits, dt: float) -> None:
        if not dt > 0.0:
            raise ValueError("dt must be positive")
        self.limits = limits
        self.dt = dt
        self.max_step_m = limits.max_speed_m_s * dt
        self.max_angle_rad = math.radians(limits.max_rate_deg_s) * dt
        self.lo = limits.workspace_min_m
        self.hi = limits.workspace_max_m
        self.rejected = 0
        self.limited = 0

    def contains(self, position: tuple[float, float, float]) -> bool:
        lo, hi = self.lo, self.hi
        return all(lo[i] <= position[i] <= hi[i] for i in range(3))

    def apply(self, command: Pose, current: Pose) -> Pose:
        """The bounded command for a robot now at ``current``."""
        try:
            px, py, pz = command.position
            qw, qx, qy, qz = command.quat
            n2 = qw * qw + qx * qx + qy * qy + qz * qz
            finite = math.isfinite(px + py + pz) and math.isfinite(n2)
        except (TypeError, ValueError):
            finite = False
        if not finite or n2 < 1e-12:
            self.rejected += 1
            return current
        n = math.sqrt(n2)
        qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
        limited = False
        lo, hi = self.lo, self.hi
        if px < lo[0] or px > hi[0] or py < lo[1] or py > hi[1] or pz < lo[2] or pz > hi[2]:
            px = lo[0] if px < lo[0] else (hi[0] if px > hi[0] else px)
            py = lo[1] if py < lo[1] else (hi[1] if py > hi[1] else py)
            pz = lo[2] if pz < lo[2] else (hi[2] if pz > hi[2] else pz)
            limited = True
        c = current.position
        dx, dy, dz = px - c[0], py - c[1], pz - c[2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        if d > self.max_step_m:
            k = self.max_step_m / d
            # Rounding could leave the step a hair above the bound; shrink by one part in 1e12.
            k *= 1.0 - 1e-12
            px, py, pz = c[0] + dx * k, c[1] + dy * k, c[2] + dz * k
            limited = True
        cw, cx, cy, cz = current.quat
        dot = cw * qw + cx * qx + cy * qy + cz * qz
        if dot < 0.0:
            qw, qx, qy, qz, dot = -qw, -qx, -qy, -qz, -dot
        half = math.acos(dot if dot < 1.0 else 1.0)  # half the rotation angle
        max_half = 0.5 * self.max_angle_rad
        if half > max_half:
            # Slerp from the current orientation by the allowed fraction of the way.
            s = math.sin(half)
            a = math.sin(half - max_half) / s
            b = math.sin(max_half) / s
            qw, qx, qy, qz = (a * cw + b * qw, a * cx + b * qx, a * cy + b * qy, a * cz + b * qz)
            n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
            qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
            limited = True
        if limited:
            self.limited += 1
        return Pose((px, py, pz), (qw, qx, qy, qz))
