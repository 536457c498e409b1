"""Serving: carry a full cup along a path around an obstacle to a tray (docs/design.md §7).

The scene: the grasped cup (an open cylinder holding ``fill_ml``, origin at the centre of its
opening), a path (the scene's first: the way from the counter around the vase, ending where
the cup is set down on the tray), the obstacles (the vase; the tray, the goal, is one too)
and ``goals`` naming the tray. Settings: ``place_tolerance_m`` (0.02 by default),
``max_spill_fraction`` and the liquid's ``discharge_coefficient``.

The liquid is pouring's model (:class:`~phast.sim.liquid.LiquidModel`) with the cup as the
vessel: its opening is its whole top, so the liquid leaves over the rim as soon as the cup is
tilted past the angle its fill allows (about 15° for a cup nine tenths full), and all of it
is spilled.

Success: the cup's origin comes within ``place_tolerance_m`` of the path's end (the trial then
ends), having spilled at most ``max_spill_fraction`` of its fill and touched no obstacle. A
collision (the cup's shape overlapping an obstacle's, :mod:`phast.tasks.collisions`) ends the
trial as a failure.

The task's records are :mod:`phast.tasks.serve.records`, its step
:func:`~phast.tasks.serve.step.serve_step`, the simulated operator's perception and plan
(follow the path at a steady pace, slow down towards its end, right the cup if it sees it
tilted) :mod:`phast.tasks.serve.plan`, its views :mod:`phast.tasks.serve.views`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

from phast.arith.clearance import WATCH, WATCH_STATE
from phast.arith.liquid import LIQUID, LIQUID_STATE
from phast.arith.tasks import implement_hooks
from phast.palette.scans import NOMINAL_SPEED_M_S
from phast.robots.base import Marker
from phast.scene.model import Cylinder, Scene
from phast.sim.liquid import BottleShape, LiquidModel, surface_table_flat
from phast.tasks.base import Metric, Series, Task, TaskError, TaskTable, object_table
from phast.tasks.collisions import ObstacleWatch
from phast.tasks.serve import plan
from phast.tasks.serve.records import OBS_FIELDS, PARAMS, STATE
from phast.tasks.serve.step import measure, serve_step
from phast.tasks.serve.views import ServeViews, path_markers
from phast.world import World

_NUM = {"type": "number"}

implement_hooks(STATE, serve_step, plan.serve_perceive, plan.serve_decide)


class ServeTask(ServeViews, Task):
    """Carry the grasped cup along the path to the tray (see the module docstring)."""

    NAME = "serve"
    TITLE = "Serving"
    PARAMS = PARAMS
    STATE = STATE
    OBS_FIELDS = OBS_FIELDS
    PLAN_SETTINGS = plan.PLAN_SETTINGS
    METRICS = (
        Metric("place_error_m", "distance from the set-down point at the end", "m",
               place="outcome"),
        Metric("spilled_ml", "volume that left the cup", "ml", place="outcome"),
        Metric("spill_pct", "spilled, in percent of the fill", "%", place="outcome"),
        Metric("collision", "1 if the cup touched an obstacle", kind="int", place="outcome"),
        Metric("min_clearance_m", "smallest clearance between the cup and an obstacle", "m",
               place="outcome"),
        Metric("progress", "how far along the path the cup got (0-1)"),
        Metric("max_path_error_m", "largest distance of the cup from the path", "m"),
        Metric("max_tilt_deg", "the cup's largest tilt", "deg"),
        Metric("fill_ml", "the volume the cup held at the start", "ml", column=False),
        Metric("closest_obstacle", "the obstacle the cup came closest to", column=False),
    )
    SERIES = (
        Series("progress", "progress along the path", "", feature="progress", live=True),
        Series("place_distance_m", "distance to the set-down point", "m"),
        Series("clearance_m", "clearance to the nearest obstacle", "m", feature="clearance",
               live=True, fmt=".3f"),
        Series("tilt_deg", "tilt", "deg", feature="tilt"),
        Series("spilled_ml", "spilled", "ml", live=True, fmt=".0f"),
    )
    CHANNEL = "/serve"
    STATE_SCHEMA: ClassVar[dict[str, Any]] = {
        "type": "object",
        "properties": {"progress": _NUM, "clearance_m": _NUM, "spilled_ml": _NUM,
                       "tilt_deg": _NUM, "place_distance_m": _NUM},
    }

    def __init__(self, scene: Scene, world: World) -> None:
        super().__init__(scene, world)
        self.check_scene(scene)
        settings = scene.task_settings
        cup = scene.object(world.controlled)
        c = cup.cylinder()
        self.path = scene.paths[0]
        self.contents_ml = cup.contents_ml
        self.max_spill_fraction = float(settings["max_spill_fraction"])
        self.place_tolerance_m = float(settings.get("place_tolerance_m", 0.02))
        self.liquid = LiquidModel(
            BottleShape(c.radius_m, c.height_m, c.radius_m), cup.contents_ml, None,
            discharge_coefficient=float(settings["discharge_coefficient"]),
            base_offset=(0.0, 0.0, c.bottom_z_m))
        self.obstacles = ObstacleWatch(scene, world, report_now=True)

    @classmethod
    def check_scene(cls, scene: Scene) -> None:
        where = scene.source or scene.name
        problems = []
        if scene.grasped is None:
            problems.append("serving needs a cup in the gripper (no object is grasped)")
        else:
            shape = scene.object(scene.grasped).shape
            if not (isinstance(shape, Cylinder) and shape.open_top):
                problems.append(f"the grasped object {scene.grasped!r} is not a cup (an open "
                                "cylinder)")
        if not scene.paths:
            problems.append("serving needs a path to carry the cup along ([paths.NAME])")
        if not scene.goals:
            problems.append("serving needs its goal, the tray, in goals")
        if "max_spill_fraction" not in scene.task_settings:
            problems.append("the serving settings lack max_spill_fraction")
        if scene.grasped is not None and not problems and scene.object(scene.grasped).contents_ml <= 0:
            problems.append(f"{object_table(scene.grasped)} fill_ml is 0: serving carries a full "
                            "cup")
        if problems:
            raise TaskError(f"{where}: " + "; ".join(problems))

    # --- the records ---------------------------------------------------------------------
    def start(self, seed: int = 0) -> None:
        """The records: the liquid's and the watch's, the path's; the liquid takes its first
        look, the watch its first measure, the cup's place on the path is found."""
        path = self.path
        p = self.PARAMS.new(path_n=len(path.points), path_length_m=path.length_m,
                            path_end=list(path.end), place_tolerance_m=self.place_tolerance_m,
                            nominal_speed=NOMINAL_SPEED_M_S,
                            upright_cos=math.cos(math.radians(1.0)))
        s = self.STATE.new()
        LIQUID.put(self.liquid.params, p)
        WATCH.put(self.obstacles.params, p)
        self.params, self.state = p, s
        self.plan(dict(self.PLAN_SETTINGS))
        super().start(seed)
        pose = self.controlled.pose
        self.liquid.look(pose)
        LIQUID_STATE.put(self.liquid.state, s)
        self.obstacles.step()
        WATCH_STATE.put(self.obstacles.state, s)
        measure(p, s, pose, self.data)

    def tables(self) -> list[TaskTable]:
        shape = self.liquid.shape
        path = self.path
        return [("surface_at", ("surface", shape), lambda: surface_table_flat(shape)),
                ("path_at", ("path", path.name, path.points), lambda: path.table)]

    def plan(self, settings: Mapping[str, float]) -> None:
        p = self.params
        p.plan_speed = settings["speed"]
        p.lookahead_m = settings["lookahead_m"]
        p.plan_slow_m = settings["slow_m"]
        p.lean_gain = settings["lean_gain"]

    # --- the outcome -------------------------------------------------------------------
    def _owners(self) -> None:
        """The liquid's and the watch's records from the task's state (their owners report)."""
        LIQUID_STATE.take(self.state, self.liquid.state)
        WATCH_STATE.take(self.state, self.obstacles.state)

    def outcome(self, time_s: float) -> tuple[bool, str]:
        self._owners()
        if self.obstacles.collided:
            return False, f"the cup hit the {self.obstacles.hit}"
        within = time_s <= self.scene.time_limit_s + 1e-9
        spill_ok = self.liquid.spilled_ml <= self.max_spill_fraction * self.contents_ml + 1e-9
        success = within and spill_ok
        return success, ("set down on the tray" if success else
                         "set down, but too much spilled" if within else
                         "set down after the time limit")

    def metrics(self) -> dict[str, Any]:
        self._owners()
        s = self.state
        spilled = round(self.liquid.spilled_ml, 3)
        return {
            "place_error_m": round(float(s.place_d), 4),
            "spilled_ml": spilled,
            "spill_pct": round(100.0 * spilled / self.contents_ml if self.contents_ml else 0.0, 4),
            "collision": int(self.obstacles.collided),
            "min_clearance_m": self.obstacles.min_clearance(),
            "progress": round(float(s.progress), 4),
            "max_path_error_m": round(float(s.max_path_error_m), 4),
            "max_tilt_deg": round(float(s.max_tilt_deg), 3),
            "fill_ml": self.contents_ml,
            "closest_obstacle": self.obstacles.closest,
        }

    def sample(self) -> tuple[float, ...]:
        s = self.state
        return (s.progress, s.place_d, s.now_m, s.tilt_deg, s.spilled_ml)

    def channel_state(self) -> dict[str, Any]:
        s = self.state
        return {"progress": s.progress, "clearance_m": s.now_m, "spilled_ml": s.spilled_ml,
                "tilt_deg": s.tilt_deg, "place_distance_m": s.place_d}

    # --- views -------------------------------------------------------------------------
    def markers(self) -> Sequence[Marker]:
        return path_markers(self.path)
