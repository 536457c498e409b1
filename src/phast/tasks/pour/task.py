"""The pouring task: its scene, its records, its outcome and metrics (docs/design.md §7).

The scene: a cup (an open cylinder whose origin is the centre of its opening) and the grasped
bottle (a cylinder with a neck, holding ``fill_ml``); the settings ``target_ml``,
``max_spill_fraction`` and the liquid's ``discharge_coefficient``. The task owns the liquid
(:class:`~phast.sim.liquid.LiquidModel`) and a collision watch
(:class:`~phast.tasks.collisions.ObstacleWatch`); its records hold theirs
(:mod:`phast.tasks.pour.records`), its step is :func:`~phast.tasks.pour.step.pour_step`, the
operator's perception and plan :mod:`phast.tasks.pour.plan`.

Success: the cup holds ``target_ml`` within the scene's time limit, and what was spilled is at
most ``max_spill_fraction`` of what left the bottle; nothing collides. The trial also ends
when the bottle is empty.

Metrics (besides the loop's): the volumes poured, spilled and left; the largest tilt, the
distance from the cup at which it happened, and the largest tilt while the bottle was too far
from the cup for its neck to reach over the opening (farther than the cup's radius plus the
bottle's height); the smallest gap between the bottle's body and the cup's rim
(:func:`~phast.tasks.pour.step.rim_clearance`; negative: the kinematic world let the bottle
pass through the rim, which a physical simulation would not; ``None`` if the bottle never came
near the cup); the collisions, the smallest clearance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

from phast.arith.clearance import WATCH, WATCH_STATE
from phast.arith.liquid import LIQUID, LIQUID_STATE
from phast.arith.tasks import implement_hooks
from phast.geometry import Pose
from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S
from phast.robots.base import Marker
from phast.scene.model import Cylinder, Scene
from phast.shapes import footprint
from phast.sim.liquid import (
    BottleShape,
    CupOpening,
    LiquidModel,
    onset_table,
    stream_points,
    surface_table_flat,
)
from phast.tasks.base import Metric, Series, Task, TaskError, TaskTable, pour_problems
from phast.tasks.collisions import ObstacleWatch
from phast.tasks.pour import plan
from phast.tasks.pour.records import OBS_FIELDS, PARAMS, STATE
from phast.tasks.pour.step import pour_step, rim_clearance
from phast.tasks.pour.views import PourViews
from phast.world import World

WATER_RGBA = (0.25, 0.5, 1.0, 0.85)
"""The colour of the liquid's stream in rendered frames."""
_NUM = {"type": "number"}

implement_hooks(STATE, pour_step, plan.pour_perceive, plan.pour_decide)


def rim_clearance_m(pose: Pose, half_height_m: float, radius_m: float,
                    cup_centre: tuple[float, float, float], cup_radius_m: float) -> float:
    """Smallest distance from the cup's rim to the bottle's body (negative: the rim is
    inside; :func:`~phast.tasks.pour.step.rim_clearance`)."""
    return rim_clearance(pose, half_height_m, radius_m, cup_centre, cup_radius_m)


def bottle_problems(scene: Scene) -> list[str]:
    """What keeps the scene's grasped object from being a bottle to pour from (every pouring
    task checks it)."""
    if scene.grasped is None:
        return ["pouring needs a bottle in the gripper (no object is grasped)"]
    b = scene.object(scene.grasped).shape
    if not (isinstance(b, Cylinder) and 0.0 < b.opening_radius_m < b.radius_m):
        return [f"the grasped object {scene.grasped!r} is not a bottle (a cylinder with a neck)"]
    return []


class PourTask(PourViews, Task):
    """Pour ``target_ml`` from the grasped bottle into the cup (see the module docstring)."""

    NAME = "pour"
    TITLE = "Pouring"
    PARAMS = PARAMS
    STATE = STATE
    OBS_FIELDS = OBS_FIELDS
    PLAN_SETTINGS = plan.PLAN_SETTINGS
    METRICS: ClassVar[tuple[Metric, ...]] = (
        Metric("poured_ml", "volume that landed in the cup", "ml", place="outcome"),
        Metric("spilled_ml", "volume that missed the cup or overflowed", "ml", place="outcome"),
        Metric("left_bottle_ml", "volume that left the bottle", "ml", place="outcome"),
        Metric("spill_pct", "spilled, in percent of what left the bottle", "%",
               place="outcome"),
        Metric("collision", "1 if the bottle touched the cup, the table or an obstacle",
               kind="int", place="outcome"),
        Metric("min_clearance_m", "smallest clearance between the bottle and the cup, the "
               "table or an obstacle", "m", place="outcome"),
        Metric("target_ml", "the volume to pour", "ml", place="outcome", column=False),
        Metric("max_tilt_deg", "the bottle's largest tilt", "deg"),
        Metric("distance_at_max_tilt_m", "distance from the cup at the largest tilt", "m",
               column=False),
        Metric("max_tilt_far_deg", "the largest tilt too far from the cup to pour into it",
               "deg"),
        Metric("min_rim_clearance_m", "smallest gap between the bottle's body and the rim",
               "m", column=False),
    )
    SERIES = (
        Series("distance_m", "distance to the cup", "m", feature="distance"),
        Series("tilt_deg", "tilt", "deg", feature="tilt"),
        Series("poured_ml", "poured", "ml", live=True, fmt=".0f"),
        Series("spilled_ml", "spilled", "ml", live=True, fmt=".0f"),
        Series("in_bottle_ml", "in the bottle", "ml"),
    )
    CHANNEL = "/liquid"
    STATE_SCHEMA: ClassVar[dict[str, Any]] = {
        "type": "object",
        "properties": {"t": _NUM, "in_bottle_ml": _NUM, "poured_ml": _NUM, "spilled_ml": _NUM,
                       "flow_ml_s": _NUM, "head_m": _NUM, "tilt_deg": _NUM,
                       "into_cup": {"type": "boolean"},
                       "landing": {"type": ["array", "null"], "items": _NUM}},
    }

    def __init__(self, scene: Scene, world: World) -> None:
        super().__init__(scene, world)
        self.check_scene(scene)
        settings = scene.task_settings
        self.target_ml = float(settings["target_ml"])
        self.max_spill_fraction = float(settings["max_spill_fraction"])
        b = scene.object(world.controlled).cylinder()
        self.shape = BottleShape(b.radius_m, b.height_m, b.opening_radius_m)
        self.obstacles = ObstacleWatch(scene, world, table=True)
        self.aim(self.TARGET)

    def aim(self, target: str, others: Sequence[str] = ()) -> None:
        """Pour into the cup ``target`` (the liquid is made anew; ``others``: the cups whose
        volumes are counted apart)."""
        scene, world = self.scene, self.world
        bottle = scene.object(world.controlled)
        b = bottle.cylinder()
        c = scene.object(target).cylinder()
        cup = world.get(target)

        def opening(name: str) -> CupOpening:
            o = scene.object(name).cylinder()
            return CupOpening(world.get(name).pose.position, o.radius_m, o.height_m)

        self.liquid = LiquidModel(
            self.shape, bottle.contents_ml, opening(target),
            discharge_coefficient=float(scene.task_settings["discharge_coefficient"]),
            others=tuple(opening(o) for o in others))
        self.target = target
        half_h = 0.5 * b.height_m
        far = c.radius_m + b.height_m
        near = half_h + b.radius_m + c.radius_m + 0.02
        self.cup_pos: tuple[float, float, float] = cup.pose.position
        self._own: dict[str, Any] = {"target_ml": self.target_ml, "cup_pos": list(cup.pose.position),
                     "cup_r": c.radius_m, "half_h": half_h, "bottle_r": b.radius_m,
                     "far2": far * far, "near_h2": near * near}

    @classmethod
    def check_scene(cls, scene: Scene) -> None:
        where = scene.source or scene.name
        problems = bottle_problems(scene)
        names = [o.name for o in scene.objects]
        if cls.TARGET not in names:
            problems.append(f"pouring needs an object {cls.TARGET!r} to pour into")
        else:
            c = scene.object(cls.TARGET).shape
            if not (isinstance(c, Cylinder) and c.open_top):
                problems.append(f"{cls.TARGET!r} is not an open cylinder")
        missing = [k for k in ("target_ml", "max_spill_fraction", "discharge_coefficient")
                   if k not in scene.task_settings]
        if missing:
            problems.append(f"the pouring settings lack {', '.join(missing)}")
        if not problems:
            problems.extend(pour_problems(scene, [cls.TARGET]))
        if problems:
            raise TaskError(f"{where}: " + "; ".join(problems))

    @classmethod
    def random_scene(cls, base: Scene, seed: int, index: int) -> Scene:
        """A randomised scene of pouring into the cup meant, one of one to three
        (:mod:`phast.tasks.pour.scenes`)."""
        from phast.tasks.pour.scenes import random_pour_scene

        return random_pour_scene(base, seed, index)

    @classmethod
    def scene_summary(cls, scene: Scene) -> dict[str, Any]:
        from phast.tasks.pour.scenes import scene_summary

        return scene_summary(scene)

    # --- the records ---------------------------------------------------------------------
    def start(self, seed: int = 0) -> None:
        """The records: the liquid's and the watch's, the task's own; the liquid takes its
        first look and the watch its first measure (the plan's defaults until
        :meth:`operator_plan`)."""
        p, s = self.PARAMS.new(**self._own), self.STATE.new()
        LIQUID.put(self.liquid.params, p)
        WATCH.put(self.obstacles.params, p)
        s.toward = [1.0, 0.0, 0.0]
        self.params, self.state = p, s
        pose = self.controlled.pose
        self.liquid.look(pose)
        LIQUID_STATE.put(self.liquid.state, s)
        s.dist_at_max_m = math.dist(pose.position, self.cup_pos)
        self.obstacles.step()
        WATCH_STATE.put(self.obstacles.state, s)
        self.plan(dict(self.PLAN_SETTINGS))
        super().start(seed)

    def tables(self) -> list[TaskTable]:
        shape = self.shape
        boxes = self._obstacle_boxes()
        out: list[TaskTable] = [
            ("surface_at", ("surface", shape), lambda: surface_table_flat(shape)),
            ("onset_at", ("onset", shape), lambda: onset_table(shape))]
        if boxes:
            out.append(("obstacles_at", ("obstacles", tuple(boxes)), lambda: boxes))
        return out

    def plan(self, settings: Mapping[str, float]) -> None:
        p = self.params
        cup = self.cup_pos
        b = self.shape
        p.plan_cup = [cup[0] + settings["seen_offset_x_m"], cup[1] + settings["seen_offset_y_m"],
                      cup[2] + settings["seen_offset_z_m"]]
        p.miss_cup = list(cup)
        p.plan_target_ml = self.target_ml
        p.stance_back_m = 0.5 * b.height_m + settings["stance_margin_m"]
        for key in ("stance_up_m", "near_m", "far_m", "slow_m", "flow_low_ml_s",
                    "flow_high_ml_s", "tilt_fast", "tilt_slow", "caution_deg",
                    "margin_rate_deg_s", "track_deg", "lean_gain", "fill_error",
                    "onset_error_deg", "lift_margin_m"):
            setattr(p, key, settings[key])
        p.nominal_speed = NOMINAL_SPEED_M_S
        p.nominal_rate = math.radians(NOMINAL_RATE_DEG_S)
        p.step_rad = math.radians(2.0)
        p.plan_capacity_ml = b.capacity_ml
        p.lift_half_h = 0.5 * b.height_m
        p.lift_reach_m = b.radius_m + 0.03
        p.n_obstacles = len(self._obstacle_boxes())
        self.state.margin_deg = settings["margin_deg"]

    def _obstacle_boxes(self) -> list[tuple[float, float, float, float]]:
        """What the operator sees of what stands in the way: every obstacle but the cup it
        pours into, as (x, y, horizontal radius, top z) (m)."""
        return [footprint(o.shape, self.world.get(o.name).pose.position)
                for o in self.scene.obstacles() if o.name != self.target and o.shape is not None]

    # --- the outcome -------------------------------------------------------------------
    def _liquid(self) -> None:
        """The liquid's and the watch's records from the task's state (their owners report)."""
        LIQUID_STATE.take(self.state, self.liquid.state)
        WATCH_STATE.take(self.state, self.obstacles.state)

    def outcome(self, time_s: float) -> tuple[bool, str]:
        self._liquid()
        liquid = self.liquid
        if self.obstacles.collided:
            return False, f"the bottle hit the {self.obstacles.hit}"
        if liquid.poured_ml < self.target_ml:
            return False, "bottle empty"
        within = time_s <= self.scene.time_limit_s + 1e-9
        spill_ok = liquid.spilled_ml <= self.max_spill_fraction * liquid.left_ml + 1e-9
        success = within and spill_ok
        return success, ("target reached" if success else
                         "target reached, but too much spilled" if within else
                         "target reached after the time limit")

    def metrics(self) -> dict[str, Any]:
        self._liquid()
        liquid = self.liquid
        s = self.state
        spilled = round(liquid.spilled_ml, 3)
        left = round(liquid.left_ml, 3)
        return {
            "poured_ml": round(liquid.poured_ml, 3),
            "spilled_ml": spilled,
            "left_bottle_ml": left,
            "spill_pct": round(100.0 * spilled / left if left > 0.0 else 0.0, 4),
            "collision": int(self.obstacles.collided),
            "min_clearance_m": self.obstacles.min_clearance(),
            "target_ml": self.target_ml,
            "max_tilt_deg": round(float(s.max_tilt_deg), 3),
            "distance_at_max_tilt_m": round(float(s.dist_at_max_m), 4),
            "max_tilt_far_deg": round(float(s.max_tilt_far_deg), 3),
            "min_rim_clearance_m": (None if s.min_rim_m == math.inf
                                    else round(float(s.min_rim_m), 4)),
        }

    def sample(self) -> tuple[float, ...]:
        s = self.state
        return (math.dist(self.controlled.pose.position, self.cup_pos),
                s.tilt_deg, s.poured_ml, s.spilled_ml, s.in_bottle_ml)

    def channel_state(self) -> dict[str, Any]:
        self._liquid()
        return self.liquid.snapshot()

    # --- views -------------------------------------------------------------------------
    def markers(self) -> Sequence[Marker]:
        self._liquid()
        points = stream_points(self.liquid, self.controlled.pose, self.scene.table.top_z_m)
        return [(p, 0.005, WATER_RGBA) for p in points]

    def moment(self) -> str | None:
        return "liquid starts to flow" if self.state.flow_ml_s > 0.0 else None
