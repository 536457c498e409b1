"""A kinematic arm for fast closed-loop trials: the end effector follows its command within
velocity and acceleration limits, the grasped bottle moves with it, nothing else moves.

It tracks a stream of setpoints, one per tick, as an arm's Cartesian setpoint interface does.
Per :meth:`KinematicRobot.step` of ``dt`` seconds, for the position (and likewise for the
orientation, with the rotation vector of the remaining rotation in the world frame), with
``d`` the remaining distance:

1. the desired speed is, for a setpoint that moved since the last tick (a stream), the one
   that reaches it in this step, ``d / dt``; for a setpoint that stayed (a goal), the fastest
   from which the arm can still stop on it, ``a (√(dt² + 2 d / a) − dt)`` (move this step,
   then brake); either capped by the speed limit;
2. the velocity changes towards it by at most ``a_max · dt``;
3. the pose advances by the velocity times ``dt`` and is written to the world
   (``world.set_ee_pose``), which carries the grasped bottle along.

So a steadily moving stream is followed at its own speed, a distant goal is reached at the
speed limit after an acceleration ramp and without overshoot, and a stream that stops
suddenly is overshot by at most ``v²/(2a)`` (2.5 mm from 0.1 m/s at 2 m/s²). The runtime's
safety stage keeps every setpoint within one bounded step of the current pose.

The law is :func:`phast.arith.arm.arm_step`, which the batch kernels compile too. A command
that is not finite or has a degenerate quaternion raises
:class:`~phast.robots.RobotFault` (a real controller would refuse it; the runtime's safety
stage never sends one).
"""

from __future__ import annotations

import math

from phast.arith.arm import arm_step
from phast.geometry import Pose
from phast.robots.base import RobotFault, RobotState
from phast.scene import RobotLimits, Scene
from phast.world import World

_new = tuple.__new__


class KinematicRobot:
    """End effector with linear/angular speed and acceleration limits (world frame, SI)."""

    name = "kinematic"

    def __init__(self, limits: RobotLimits | None = None) -> None:
        lim = limits or RobotLimits()
        self.max_speed = lim.max_speed_m_s
        self.max_accel = lim.max_accel_m_s2
        self.max_rate = math.radians(lim.max_rate_deg_s)
        self.max_ang_accel = math.radians(lim.max_ang_accel_deg_s2)
        self.world: World | None = None
        self.pose = Pose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
        self.target = self.pose
        self._previous = self.pose
        self.velocity = (0.0, 0.0, 0.0)
        self.angular_velocity = (0.0, 0.0, 0.0)
        self.time_s = 0.0

    @classmethod
    def from_scene(cls, scene: Scene) -> KinematicRobot:
        return cls(scene.robot)

    def connect(self, world: World) -> None:
        """Start at the world's end-effector pose, at rest."""
        self.world = world
        self.pose = world.ee_pose
        self.target = self.pose
        self._previous = self.pose
        self.velocity = (0.0, 0.0, 0.0)
        self.angular_velocity = (0.0, 0.0, 0.0)
        self.time_s = 0.0

    def state(self) -> RobotState:
        return RobotState(self.time_s, self.pose)

    def hold(self) -> None:
        self.target = self.pose

    def command(self, ee_pose: Pose) -> None:
        p = ee_pose.position
        q = ee_pose.quat
        n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
        if not (math.isfinite(p[0] + p[1] + p[2]) and math.isfinite(n2)) or n2 < 1e-12:
            raise RobotFault(f"refused a command that is not a valid pose: {ee_pose}")
        self.target = ee_pose

    def step(self, dt: float) -> None:
        if self.world is None:
            raise RobotFault("the robot was stepped before connect()")
        t = self.target
        streaming = t != self._previous
        self._previous = t
        pose, v, om, finite = arm_step(self.pose, t, streaming, self.velocity,
                                       self.angular_velocity, self.max_speed, self.max_accel,
                                       self.max_rate, self.max_ang_accel, dt)
        if not finite:
            raise RobotFault("the kinematic state became non-finite")
        self.velocity = v
        self.angular_velocity = om
        self.pose = _new(Pose, pose)
        self.time_s += dt
        self.world.set_ee_pose(self.pose)

    def close(self) -> None:
        self.world = None
