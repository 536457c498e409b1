"""A trial's scene as the kernels' arrays: its :data:`~phast.eval.batch.layout.SCENE`
record, the world's objects and the liquid tables.

Every constant is taken from the reference engine's own objects built for the same scene
(the kinematic robot, the safety and input stages, the liquid model, the world), so the
two engines start from the same numbers. Scenes may differ from trial to trial; trials of
one batch share a :class:`~phast.eval.batch.program.Layout` (object and keypoint names).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from phast.eval.batch.layout import Record
from phast.eval.batch.program import Layout
from phast.geometry import Pose, pose_inverse
from phast.runtime.safety import SafetyStage
from phast.runtime.trial import make_liquid
from phast.scene import Scene
from phast.sim.kinematic import KinematicRobot
from phast.sim.liquid import BottleShape, _onset_table, _surface_table
from phast.world import World


def _pose7(p: Pose) -> tuple[float, ...]:
    return (*p.position, *p.quat)


class TableBank:
    """The liquid tables of every bottle shape in a batch (indexed by the ``shape`` field)."""

    def __init__(self) -> None:
        self._index: dict[BottleShape, int] = {}
        self._shapes: list[BottleShape] = []

    def index(self, shape: BottleShape) -> int:
        if shape not in self._index:
            self._index[shape] = len(self._shapes)
            self._shapes.append(shape)
        return self._index[shape]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface heights ``[shape, tilt, fill]`` (m) and onset tilts ``[shape, fill]`` (deg)."""
        tables = [_tables(s) for s in self._shapes]
        return np.stack([t[0] for t in tables]), np.stack([t[1] for t in tables])


@lru_cache(maxsize=64)
def _tables(shape: BottleShape) -> tuple[np.ndarray, np.ndarray]:
    return (np.asarray(_surface_table(shape), dtype=float),
            np.asarray(_onset_table(shape), dtype=float))


def trial_ticks(scene: Scene, rate_hz: float, duration_s: float | None) -> tuple[float, int, float]:
    """``(dt, n_ticks, duration)`` as ``run_trial`` derives them."""
    dt = 1.0 / rate_hz
    duration = scene.time_limit_s if duration_s is None else float(duration_s)
    return dt, max(1, round(duration / dt)), duration


def fill_scene(rec: Record, scene: Scene, world: World, layout: Layout, rate_hz: float,
               duration_s: float | None, bank: TableBank) -> None:
    """Write the scene record of one trial."""
    dt, n_ticks, duration = trial_ticks(scene, rate_hz, duration_s)
    rec["dt"] = dt
    rec["n_ticks"] = n_ticks
    rec["time_limit_s"] = scene.time_limit_s
    rec["limit_is_duration"] = duration >= scene.time_limit_s - 1e-9
    rec["target_ml"] = scene.target_ml
    rec["max_spill_fraction"] = scene.max_spill_fraction
    rec["controlled"] = layout.index(world.controlled)
    rec["grasped"] = world.grasped is not None
    rec["grasp"] = _pose7(world.grasp_offset)
    gi = pose_inverse(world.grasp_offset) if world.grasped is not None else None
    identity = gi is not None and tuple(gi.position) == (0.0, 0.0, 0.0) \
        and tuple(gi.quat) == (1.0, 0.0, 0.0, 0.0)
    rec["command_composed"] = gi is not None and not identity
    rec["grasp_inv"] = _pose7(gi) if gi is not None else (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    rec["ee_start"] = _pose7(world.ee_pose)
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
    liquid = make_liquid(scene, world)
    rec["shape"] = bank.index(liquid.shape)
    rec["bottle_h"] = liquid.shape.height_m
    rec["neck_r"] = liquid.shape.neck_radius_m
    rec["capacity_m3"] = liquid._cap
    rec["outflow_k"] = liquid._k
    rec["cup_capacity_ml"] = liquid._cup_cap_ml
    rec["cup_rim"] = liquid.cup.rim_centre
    rec["cup_r"] = liquid.cup.radius_m
    rec["cup_h"] = liquid.cup.height_m
    rec["base_offset"] = liquid.base_offset
    rec["gravity"] = liquid.gravity
    rec["volume0_m3"] = liquid.volume_m3
    rec["in_bottle0_ml"] = liquid.in_bottle_ml
    half_h = 0.5 * scene.bottle.height_m
    rec["far2"] = (scene.cup.radius_m + scene.bottle.height_m) ** 2
    rec["near_h2"] = (half_h + scene.bottle.radius_m + scene.cup.radius_m + 0.02) ** 2
    rec["half_h"] = half_h
    rec["bottle_r"] = scene.bottle.radius_m
    rec["cup_pos"] = world.get("cup").pose.position


def fill_objects(obj: np.ndarray, radius: np.ndarray, keypoints: np.ndarray, world: World,
                 layout: Layout) -> None:
    """The world's objects at the start: poses ``obj[o]``, radii, keypoints ``[o, k]``."""
    for o, name in enumerate(layout.objects):
        wo = world.get(name)
        obj[o] = _pose7(wo.pose)
        radius[o] = wo.radius_m
        for k, kp in enumerate(layout.keypoints[o]):
            keypoints[o, k] = wo.keypoints[kp]


def start_distance(world: World) -> float:
    """The bottle–cup distance at the start (the reference's initial ``distance_at_max``)."""
    return math.dist(world.pose_of(world.controlled).position, world.get("cup").pose.position)
