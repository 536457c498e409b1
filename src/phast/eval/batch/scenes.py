"""A trial's scene and configuration as the kernels' arrays: its
:data:`~phast.kernels.records.TRIAL` record and the world's objects.

Every constant is taken from the reference engine's own objects built for the same scene
(the kinematic arm, the safety stage, the world), so the two engines start from the same
numbers. Scenes may differ from trial to trial; trials of one batch share a
:class:`~phast.eval.batch.program.Layout` (object and keypoint names).
"""

from __future__ import annotations

import numpy as np

from phast.eval.batch.program import Layout
from phast.geometry import Pose, pose_inverse
from phast.kernels.records import Record
from phast.runtime.safety import SafetyStage
from phast.scene.model import Scene
from phast.sim.kinematic import KinematicRobot
from phast.world import World


def pose7(p: Pose) -> tuple[float, ...]:
    """A pose as the kernels hold it: ``(x, y, z, qw, qx, qy, qz)``."""
    return (*p.position, *p.quat)


def trial_ticks(scene: Scene, rate_hz: float, duration_s: float | None) -> tuple[float, int, float]:
    """``(dt, n_ticks, duration)`` as ``run_trial`` derives them."""
    dt = 1.0 / rate_hz
    duration = scene.time_limit_s if duration_s is None else float(duration_s)
    return dt, max(1, round(duration / dt)), duration


def fill_trial(rec: Record, scene: Scene, world: World, layout: Layout, rate_hz: float,
               duration_s: float | None) -> None:
    """Write the trial record of one trial."""
    dt, n_ticks, duration = trial_ticks(scene, rate_hz, duration_s)
    rec["dt"] = dt
    rec["n_ticks"] = n_ticks
    rec["time_limit_s"] = scene.time_limit_s
    rec["limit_is_duration"] = duration >= scene.time_limit_s - 1e-9
    rec["controlled"] = layout.index(world.controlled)
    rec["grasped"] = world.grasped is not None
    rec["grasp"] = pose7(world.grasp_offset)
    gi = pose_inverse(world.grasp_offset) if world.grasped is not None else None
    identity = gi is not None and tuple(gi.position) == (0.0, 0.0, 0.0) \
        and tuple(gi.quat) == (1.0, 0.0, 0.0, 0.0)
    rec["command_composed"] = gi is not None and not identity
    rec["grasp_inv"] = pose7(gi) if gi is not None else (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    rec["ee_start"] = pose7(world.ee_pose)
    robot = KinematicRobot.from_scene(scene)
    rec["max_speed"] = robot.max_speed
    rec["max_accel"] = robot.max_accel
    rec["max_rate"] = robot.max_rate
    rec["max_ang_accel"] = robot.max_ang_accel
    safety = SafetyStage(scene.safety, dt)
    rec["max_step_m"] = safety.max_step_m
    rec["max_half_rad"] = 0.5 * safety.max_angle_rad
    rec["ws_lo"] = safety.lo
    rec["ws_hi"] = safety.hi
    rec["deadband"] = float(scene.input.deadband)
    rec["timeout_s"] = float(scene.input.timeout_s)


def fill_objects(obj: np.ndarray, radius: np.ndarray, keypoints: np.ndarray, world: World,
                 layout: Layout) -> None:
    """The world's objects at the start: poses ``obj[o]``, radii, keypoints ``[o, k]``."""
    for o, name in enumerate(layout.objects):
        wo = world.get(name)
        obj[o] = pose7(wo.pose)
        radius[o] = wo.radius_m
        for k, kp in enumerate(layout.keypoints[o]):
            keypoints[o, k] = wo.keypoints[kp]
