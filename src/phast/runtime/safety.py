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

from phast.arith.stages import bound_command
from phast.geometry import Pose
from phast.scene.model import SafetyLimits

_new = tuple.__new__


class SafetyStage:
    """Bounds on steps, speeds and the workspace for one tick period ``dt``."""

    __slots__ = (
        "_max_half",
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
        self._max_half = 0.5 * self.max_angle_rad
        self.lo = limits.workspace_min_m
        self.hi = limits.workspace_max_m
        self.rejected = 0
        self.limited = 0

    def contains(self, position: tuple[float, float, float]) -> bool:
        lo, hi = self.lo, self.hi
        return all(lo[i] <= position[i] <= hi[i] for i in range(3))

    def apply(self, command: Pose, current: Pose) -> Pose:
        """The bounded command for a robot now at ``current``
        (:func:`phast.arith.stages.bound_command`)."""
        try:
            pose, refused, limited = bound_command(command, current, self.lo, self.hi,
                                                   self.max_step_m, self._max_half)
        except (TypeError, ValueError):  # not a pose of numbers (a user's SCAN's return)
            pose, refused, limited = current, True, False
        if refused:
            self.rejected += 1
            return current
        if limited:
            self.limited += 1
        return _new(Pose, pose)
