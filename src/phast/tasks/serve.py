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

The simulated operator (docs/design.md §8) sees the cup and where it is on the path
(:class:`ServeObservation`) and wants what :class:`ServingPlan` says: follow the path (the way
it would take around the vase) at a steady pace, slow down towards its end and set the cup
down there, and right the cup if it sees it tilted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar, NamedTuple

from phast.palette.scans import NOMINAL_SPEED_M_S
from phast.paths import PathCurve
from phast.robots.base import Marker
from phast.scene.model import Cylinder, Scene
from phast.sim.liquid import BottleShape, LiquidModel
from phast.tasks.base import Intent, Metric, Series, Task, TaskError, object_table
from phast.tasks.collisions import ObstacleWatch
from phast.tasks.views import Distribution, Figure, Line, Panel, Reference, SummaryColumn, TaskViews
from phast.world import World

_NUM = {"type": "number"}
PATH_RGBA = (0.15, 0.65, 0.3, 0.7)
"""The colour of the path's dots in rendered frames."""
_PLAN_STATE = {"path"}


class ServeObservation(NamedTuple):
    """One look at the cup (world frame, SI; volumes in ml)."""

    position: tuple[float, float, float]
    axis: tuple[float, float, float]
    spilled_ml: float


class ServeTask(Task):
    """Carry the grasped cup along the path to the tray (see the module docstring)."""

    NAME = "serve"
    TITLE = "Serving"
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

    __slots__ = ("_cup", "_end", "_hint", "_max_err", "_max_tilt", "_place_d", "_progress",
                 "_tol", "fill_ml", "liquid", "max_spill_fraction", "obstacles", "path")

    def __init__(self, scene: Scene, world: World) -> None:
        super().__init__(scene, world)
        self.check_scene(scene)
        settings = scene.task_settings
        cup = scene.object(world.controlled)
        c = cup.cylinder()
        self.path = scene.paths[0]
        self.fill_ml = cup.fill_ml
        self.max_spill_fraction = float(settings["max_spill_fraction"])
        self._tol = float(settings.get("place_tolerance_m", 0.02))
        self.liquid = LiquidModel(
            BottleShape(c.radius_m, c.height_m, c.radius_m), cup.fill_ml, None,
            discharge_coefficient=float(settings["discharge_coefficient"]),
            base_offset=(0.0, 0.0, c.bottom_z_m))
        self.obstacles = ObstacleWatch(scene, world)
        self._cup = world.get(world.controlled)
        self._end = self.path.end
        self._hint = -1
        self._max_err = 0.0
        self._progress = 0.0
        self._place_d = math.inf
        self._max_tilt = 0.0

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
        if scene.grasped is not None and not problems and scene.object(scene.grasped).fill_ml <= 0:
            problems.append(f"{object_table(scene.grasped)} fill_ml is 0: serving carries a full "
                            "cup")
        if problems:
            raise TaskError(f"{where}: " + "; ".join(problems))

    # --- the trial ---------------------------------------------------------------------
    def start(self, seed: int = 0) -> None:
        self.liquid.look(self._cup.pose)
        self.obstacles.step()
        self._measure()

    def _measure(self) -> None:
        p = self._cup.pose.position
        cp = self.path.closest(p, self._hint)
        self._hint = cp.segment
        if cp.distance_m > self._max_err:
            self._max_err = cp.distance_m
        self._progress = cp.s_m / self.path.length_m
        e = self._end
        self._place_d = math.sqrt((p[0] - e[0]) ** 2 + (p[1] - e[1]) ** 2 + (p[2] - e[2]) ** 2)

    def step(self, dt: float) -> bool:
        self.liquid.step(self._cup.pose, dt)
        if self.liquid.tilt_deg > self._max_tilt:
            self._max_tilt = self.liquid.tilt_deg
        hit = self.obstacles.step()
        self._measure()
        return hit or self._place_d <= self._tol

    def outcome(self, time_s: float) -> tuple[bool, str]:
        if self.obstacles.collided:
            return False, f"the cup hit the {self.obstacles.hit}"
        within = time_s <= self.scene.time_limit_s + 1e-9
        spill_ok = self.liquid.spilled_ml <= self.max_spill_fraction * self.fill_ml + 1e-9
        success = within and spill_ok
        return success, ("set down on the tray" if success else
                         "set down, but too much spilled" if within else
                         "set down after the time limit")

    def metrics(self) -> dict[str, Any]:
        spilled = round(self.liquid.spilled_ml, 3)
        return {
            "place_error_m": round(self._place_d, 4),
            "spilled_ml": spilled,
            "spill_pct": round(100.0 * spilled / self.fill_ml if self.fill_ml else 0.0, 4),
            "collision": int(self.obstacles.collided),
            "min_clearance_m": self.obstacles.min_clearance(),
            "progress": round(self._progress, 4),
            "max_path_error_m": round(self._max_err, 4),
            "max_tilt_deg": round(self._max_tilt, 3),
            "fill_ml": self.fill_ml,
            "closest_obstacle": self.obstacles.closest,
        }

    def sample(self) -> tuple[float, ...]:
        return (self._progress, self._place_d, self.obstacles.now_m, self.liquid.tilt_deg,
                self.liquid.spilled_ml)

    def state(self) -> dict[str, Any]:
        return {"progress": self._progress, "clearance_m": self.obstacles.now_m,
                "spilled_ml": self.liquid.spilled_ml, "tilt_deg": self.liquid.tilt_deg,
                "place_distance_m": self._place_d}

    # --- the simulated operator --------------------------------------------------------
    def perceive(self) -> ServeObservation:
        pose = self._cup.pose
        w, x, y, z = pose.quat
        return ServeObservation(
            pose.position,
            (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
            self.liquid.spilled_ml)

    def operator_plan(self, settings: Mapping[str, float] | None = None) -> ServingPlan:
        known = {f.name for f in fields(ServingPlan)
                 if f.init and not f.name.startswith("_") and f.name not in _PLAN_STATE}
        extra = sorted(set(settings or {}) - known)
        if extra:
            raise TaskError(f"the serving plan has no setting {', '.join(map(repr, extra))} "
                            f"(settings: {', '.join(sorted(known))})")
        plan = ServingPlan(self.path)
        for key, value in (settings or {}).items():
            setattr(plan, key, float(value))
        return plan

    # --- views -------------------------------------------------------------------------
    def markers(self) -> Sequence[Marker]:
        return path_markers(self.path)

    @classmethod
    def describe(cls, values: Mapping[str, Any]) -> str:
        parts = []
        if "progress" in values:
            parts.append(f"{100.0 * float(values['progress']):.0f} % along the path")
        if "place_error_m" in values:
            parts.append(f"{100.0 * float(values['place_error_m']):.1f} cm from the set-down "
                         "point")
        if "spilled_ml" in values:
            parts.append(f"spilled {float(values['spilled_ml']):.1f} ml")
        if values.get("min_clearance_m") is not None:
            parts.append(f"closest {100.0 * float(values['min_clearance_m']):.1f} cm to an "
                         "obstacle")
        if values.get("collision"):
            parts.append("collided")
        return ", ".join(parts)

    @classmethod
    def report_rows(cls, metrics: Mapping[str, Any]) -> list[tuple[str, str]]:
        clear = metrics.get("min_clearance_m")
        return [
            ("set down", f"{100.0 * float(metrics.get('place_error_m', 0)):.1f} cm from the "
                         "point"),
            ("spilled", f"{float(metrics.get('spilled_ml', 0)):.1f} ml of "
                        f"{float(metrics.get('fill_ml', 0)):.0f} ml"),
            ("closest to an obstacle", "—" if clear is None else
             f"{100.0 * float(clear):.1f} cm ({metrics.get('closest_obstacle', '')})"),
            ("collision", "yes" if metrics.get("collision") else "no"),
        ]

    @classmethod
    def views(cls, scene: Scene) -> TaskViews:
        timeline = Figure(
            "timeline.png",
            "{controller} with the {operator} operator: progress and clearance, shaded by "
            "the active phase",
            "Progress along the path, the clearance to the nearest obstacle and the cup's "
            "tilt over time. The background shows which phase of the tree was active.",
            (Panel("progress along the path", (Line("progress", "progress"),),
                   feature="progress", ylim=(0.0, 1.05)),
             Panel("clearance [m]", (Line("clearance_m", "clearance"),), feature="clearance",
                   feature_unit=" m", references=(Reference(0.0, "contact", "#d62728"),)),
             Panel("cup tilt [deg]", (Line("tilt_deg", "tilt"),), feature="tilt",
                   feature_unit="°")),
            height_in=6.4,
        )
        goal = scene.goals[0] if scene.goals else ""
        typical = (
            Panel("progress", (Line("progress", "progress", width=1.4),), ylim=(0.0, 1.05)),
            Panel("clearance (m)", (Line("clearance_m", "clearance (m)", "#1f77b4", width=1.0),),
                  colour="#1f77b4"),
        )
        limit = 100.0 * float(scene.task_settings.get("max_spill_fraction", 0.05))
        spill = Distribution("spill_pct", "spill", "spill (% of the fill)", "Spill, all trials",
                             Reference(limit, f"{limit:g} % limit", "#d62728", "--"))
        clearance = Distribution("min_clearance_m", "clearance", "smallest clearance (m)",
                                 "Smallest clearance to an obstacle, all trials",
                                 Reference(0.0, "contact", "#d62728", "--"))
        summary = (SummaryColumn("collision_rate", "collisions (share of trials)", "coll."),
                   SummaryColumn("mean_spilled_ml", "mean spill (ml)", "spill ml"),
                   SummaryColumn("median_min_clearance_m", "median smallest clearance (m)",
                                 "clear. m", 3))
        return TaskViews((timeline,), goal, typical, (spill, clearance), summary)

    @classmethod
    def aggregate(cls, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        return collision_summary(rows) | {
            "mean_spilled_ml": _mean([float(r["spilled_ml"]) for r in rows], 3)}


def collision_summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The share of trials with a collision and the median smallest clearance."""
    hits = [int(r["collision"]) for r in rows if r.get("collision") not in (None, "")]
    clear = sorted(float(r["min_clearance_m"]) for r in rows
                   if r.get("min_clearance_m") not in (None, ""))
    median = None
    if clear:
        mid = len(clear) // 2
        median = clear[mid] if len(clear) % 2 else 0.5 * (clear[mid - 1] + clear[mid])
    return {"collision_rate": round(sum(hits) / len(hits), 4) if hits else None,
            "median_min_clearance_m": None if median is None else round(median, 4)}


def _mean(xs: Sequence[float], nd: int) -> float | None:
    return round(sum(xs) / len(xs), nd) if xs else None


def path_markers(path: PathCurve, spacing_m: float = 0.04) -> list[Marker]:
    """Small spheres along ``path`` every ``spacing_m``, to draw it into rendered frames."""
    n = max(2, int(path.length_m / spacing_m) + 1)
    return [(path.at(path.length_m * k / (n - 1))[0], 0.004, PATH_RGBA) for k in range(n)]


# --- what the operator wants ----------------------------------------------------------------


@dataclass
class ServingPlan:
    """The operator's policy for serving (world terms only): pursue a point ``lookahead_m``
    ahead on the path at ``speed`` (a fraction of full deflection), aiming straight at the
    path's end once within ``lookahead_m`` of it and slowing down within ``slow_m`` of it;
    right the cup (``lean_gain``) whenever it sees it tilted.

    A person carrying a full cup walks a steady, unhurried pace and slows down to set it down;
    pure pursuit is the usual model of steering along a path (Coulter, "Implementation of the
    pure pursuit path tracking algorithm", CMU-RI-TR-92-01, 1992).
    """

    path: PathCurve
    speed: float = 0.8
    lookahead_m: float = 0.06
    slow_m: float = 0.08
    lean_gain: float = 2.0
    _hint: int = -1
    _toward: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def decide(self, seen: ServeObservation, now_s: float) -> tuple[Intent, float]:
        p = seen.position
        cp = self.path.closest(p, self._hint)
        self._hint = cp.segment
        end = self.path.end
        to_end = math.dist(p, end)
        if to_end <= self.lookahead_m or cp.s_m + self.lookahead_m >= self.path.length_m:
            target = end
        else:
            target = self.path.at(cp.s_m + self.lookahead_m)[0]
        ex, ey, ez = target[0] - p[0], target[1] - p[1], target[2] - p[2]
        err = math.sqrt(ex * ex + ey * ey + ez * ez)
        speed = self.speed * NOMINAL_SPEED_M_S * min(1.0, to_end / self.slow_m)
        k = speed / err if err > 1e-9 else 0.0
        v = (ex * k, ey * k, ez * k)
        h = math.hypot(v[0], v[1])
        if h > 1e-9:
            self._toward = (v[0] / h, v[1] / h, 0.0)
        a = seen.axis
        lean = (0.0, 0.0, 0.0)
        if a[2] < math.cos(math.radians(1.0)):
            # a × ẑ turns the axis upright, its magnitude the sine of the tilt.
            lean = (self.lean_gain * a[1], -self.lean_gain * a[0], 0.0)
        return Intent(v, 0.0, lean, self._toward), 0.95 * err / max(speed, 1e-9)
