"""Pouring: from the bottle in the gripper into the cup on the table (docs/design.md §7).

The scene: a cup (an open cylinder whose origin is the centre of its opening) and the grasped
bottle (a cylinder with a neck, holding ``fill_ml``); the settings ``target_ml``,
``max_spill_fraction`` and the liquid's ``discharge_coefficient``. The task owns the liquid
(:class:`~phast.sim.liquid.LiquidModel`, stepped with the bottle's pose each tick).

Success: the cup holds ``target_ml`` within the scene's time limit, and what was spilled is at
most ``max_spill_fraction`` of what left the bottle. The trial also ends when the bottle is
empty.

Metrics (besides the loop's): the volumes poured, spilled and left; the largest tilt, the
distance from the cup at which it happened, and the largest tilt while the bottle was too far
from the cup for its neck to reach over the opening (farther than the cup's radius plus the
bottle's height); the smallest gap between the bottle's body and the cup's rim,
:func:`rim_clearance_m` (negative: the kinematic world let the bottle pass through the rim,
which a physical simulation would not; ``None`` if the bottle never came near the cup).

The simulated operator (docs/design.md §8) sees the bottle's pose, the fill level, the stream
and where it lands (:class:`Observation`) and wants what :class:`PouringPlan` says: bring the
bottle beside the cup, tip it until the liquid comes, hold a moderate flow until the cup holds
the target, tip back if the stream misses. With a loop delay of half a second or more it works
by *move and wait*: one move planned from what it sees, then hands off until the result is
visible (Ferrell, "Remote manipulation with transmission delay", IEEE Trans. HFE 1965).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, NamedTuple

from phast.geometry import Pose
from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S
from phast.robots.base import Marker
from phast.scene.model import Cylinder, Scene
from phast.sim.liquid import BottleShape, CupOpening, LiquidModel, pour_onset_deg, stream_points
from phast.tasks.base import Intent, Metric, Series, Task, TaskError, pour_problems
from phast.tasks.collisions import ObstacleWatch, collision_summary
from phast.tasks.views import (
    Distribution,
    Figure,
    Line,
    Panel,
    Reference,
    SummaryColumn,
    TaskViews,
)
from phast.world import World

_RATE_RAD_S = math.radians(NOMINAL_RATE_DEG_S)
WATER_RGBA = (0.25, 0.5, 1.0, 0.85)
"""The colour of the liquid's stream in rendered frames."""
_RIM_ANGLES = tuple(math.radians(a) for a in (-30.0, -15.0, 0.0, 15.0, 30.0, 180.0))
_NUM = {"type": "number"}
_PLAN_STATE = {"cup_centre", "bottle", "target_ml", "in_position", "offset", "obstacles",
               "judged_fill_ml", "miss_centre"}
"""Fields of :class:`PouringPlan` that are its situation and state, not a person's settings."""


def rim_clearance_m(pose: Pose, half_height_m: float, radius_m: float,
                    cup_centre: tuple[float, float, float], cup_radius_m: float) -> float:
    """Smallest distance from the cup's rim to the bottle's body (negative: the rim is inside).

    The body is the cylinder of ``radius_m`` around the segment from base to neck centre
    (±``half_height_m`` along the bottle's axis from its origin). The rim is sampled where
    the bottle can touch it: the part facing the bottle (±30°, every 15°) and the far side.
    """
    w, x, y, z = pose.quat
    ax = 2.0 * (x * z + w * y)
    ay = 2.0 * (y * z - w * x)
    az = 1.0 - 2.0 * (x * x + y * y)
    p = pose.position
    face = math.atan2(p[1] - cup_centre[1], p[0] - cup_centre[0])
    bx, by, bz = p[0] - half_height_m * ax, p[1] - half_height_m * ay, p[2] - half_height_m * az
    length = 2.0 * half_height_m
    best = math.inf
    for off in _RIM_ANGLES:
        qx = cup_centre[0] + cup_radius_m * math.cos(face + off) - bx
        qy = cup_centre[1] + cup_radius_m * math.sin(face + off) - by
        qz = cup_centre[2] - bz
        s = qx * ax + qy * ay + qz * az
        s = 0.0 if s < 0.0 else (length if s > length else s)
        dx, dy, dz = qx - s * ax, qy - s * ay, qz - s * az
        d = dx * dx + dy * dy + dz * dz
        if d < best:
            best = d
    return math.sqrt(best) - radius_m


class Observation(NamedTuple):
    """One look at the table (world frame, SI; volumes in ml)."""

    centre: tuple[float, float, float]  # the bottle's origin
    axis: tuple[float, float, float]  # the bottle's up axis
    in_bottle_ml: float  # the fill level, visible in the bottle
    poured_ml: float
    spilled_ml: float
    head_m: float  # liquid surface above the neck's lip
    flow_ml_s: float
    into_cup: bool  # where the stream lands, if there is one
    landing: tuple[float, float] | None


def bottle_problems(scene: Scene) -> list[str]:
    """What keeps the scene's grasped object from being a bottle to pour from (every pouring
    task checks it)."""
    if scene.grasped is None:
        return ["pouring needs a bottle in the gripper (no object is grasped)"]
    b = scene.object(scene.grasped).shape
    if not (isinstance(b, Cylinder) and 0.0 < b.opening_radius_m < b.radius_m):
        return [f"the grasped object {scene.grasped!r} is not a bottle (a cylinder with a neck)"]
    return []


class PourTask(Task):
    """Pour ``target_ml`` from the grasped bottle into the cup (see the module docstring)."""

    NAME = "pour"
    TITLE = "Pouring"
    TARGET = "cup"
    """The object poured into."""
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

    __slots__ = (
        "_bottle",
        "_cup_pos",
        "_cup_r",
        "_dist_at_max",
        "_far2",
        "_half_h",
        "_max_tilt",
        "_max_tilt_far",
        "_min_clear",
        "_near_h2",
        "_radius",
        "liquid",
        "max_spill_fraction",
        "obstacles",
        "shape",
        "target",
        "target_ml",
    )

    def __init__(self, scene: Scene, world: World) -> None:
        super().__init__(scene, world)
        self.check_scene(scene)
        settings = scene.task_settings
        self.target_ml = float(settings["target_ml"])
        self.max_spill_fraction = float(settings["max_spill_fraction"])
        bottle = scene.object(world.controlled)
        b = bottle.cylinder()
        self.shape = BottleShape(b.radius_m, b.height_m, b.opening_radius_m)
        self._bottle = world.get(world.controlled)
        self._half_h = 0.5 * b.height_m
        self._radius = b.radius_m
        self._min_clear = math.inf
        self._max_tilt = 0.0
        self._max_tilt_far = 0.0
        self._dist_at_max = 0.0
        self.aim(self.TARGET)
        self.obstacles = ObstacleWatch(scene, world, table=True)

    def aim(self, target: str, others: Sequence[str] = ()) -> None:
        """Pour into the cup ``target`` (the liquid is made anew; ``others``: the cups whose
        volumes are counted apart)."""
        scene, world = self.scene, self.world
        bottle = scene.object(world.controlled)
        b = bottle.cylinder()
        c = scene.object(target).cylinder()
        cup = world.get(target)
        self.liquid = LiquidModel(
            self.shape, bottle.fill_ml, CupOpening(cup.pose.position, c.radius_m, c.height_m),
            discharge_coefficient=float(scene.task_settings["discharge_coefficient"]),
            others=tuple(CupOpening(world.get(o).pose.position, scene.object(o).cylinder().radius_m,
                                    scene.object(o).cylinder().height_m) for o in others),
        )
        self.target = target
        self._cup_pos = cup.pose.position
        self._far2 = (c.radius_m + b.height_m) ** 2
        self._cup_r = c.radius_m
        self._near_h2 = (self._half_h + b.radius_m + c.radius_m + 0.02) ** 2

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
        (:mod:`phast.tasks.pour_scenes`)."""
        from phast.tasks.pour_scenes import random_pour_scene

        return random_pour_scene(base, seed, index)

    @classmethod
    def scene_summary(cls, scene: Scene) -> dict[str, Any]:
        from phast.tasks.pour_scenes import scene_summary

        return scene_summary(scene)

    # --- the trial ---------------------------------------------------------------------
    def start(self, seed: int = 0) -> None:
        pose = self._bottle.pose
        self.liquid.look(pose)
        self._dist_at_max = math.dist(pose.position, self._cup_pos)
        self.obstacles.step()

    def step(self, dt: float) -> bool:
        liquid = self.liquid
        pose = self._bottle.pose
        liquid.step(pose, dt)
        p = pose.position
        cup = self._cup_pos
        hx, hy = p[0] - cup[0], p[1] - cup[1]
        if hx * hx + hy * hy < self._near_h2:
            clear = rim_clearance_m(pose, self._half_h, self._radius, cup, self._cup_r)
            if clear < self._min_clear:
                self._min_clear = clear
        tilt = liquid.tilt_deg
        if tilt > self._max_tilt_far:
            cx, cy, cz = p[0] - cup[0], p[1] - cup[1], p[2] - cup[2]
            d2 = cx * cx + cy * cy + cz * cz
            if tilt > self._max_tilt:
                self._max_tilt = tilt
                self._dist_at_max = math.sqrt(d2)
            if d2 > self._far2:
                self._max_tilt_far = tilt
        hit = self.obstacles.step()
        return hit or liquid.poured_ml >= self.target_ml or liquid.in_bottle_ml <= 0.0

    def outcome(self, time_s: float) -> tuple[bool, str]:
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
        liquid = self.liquid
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
            "max_tilt_deg": round(self._max_tilt, 3),
            "distance_at_max_tilt_m": round(self._dist_at_max, 4),
            "max_tilt_far_deg": round(self._max_tilt_far, 3),
            "min_rim_clearance_m": (None if self._min_clear == math.inf
                                    else round(self._min_clear, 4)),
        }

    def sample(self) -> tuple[float, ...]:
        liquid = self.liquid
        return (math.dist(self._bottle.pose.position, self._cup_pos), liquid.tilt_deg,
                liquid.poured_ml, liquid.spilled_ml, liquid.in_bottle_ml)

    def state(self) -> dict[str, Any]:
        return self.liquid.snapshot()

    # --- the simulated operator --------------------------------------------------------
    def perceive(self) -> Observation:
        pose = self._bottle.pose
        w, x, y, z = pose.quat
        liq = self.liquid
        return Observation(
            pose.position,
            (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
            liq.in_bottle_ml, liq.poured_ml, liq.spilled_ml, liq.head_m, liq.flow_ml_s,
            liq.into_cup, liq.landing,
        )

    def operator_plan(self, settings: Mapping[str, float] | None = None) -> PouringPlan:
        known = {f.name for f in fields(PouringPlan)
                 if f.init and not f.name.startswith("_") and f.name not in _PLAN_STATE}
        extra = sorted(set(settings or {}) - known)
        if extra:
            raise TaskError(f"the pouring plan has no setting {', '.join(map(repr, extra))} "
                            f"(settings: {', '.join(sorted(known))})")
        plan = PouringPlan(self._cup_pos, self.shape, self.target_ml,
                           obstacles=self._obstacle_boxes())
        for key, value in (settings or {}).items():
            setattr(plan, key, float(value))
        c = self._cup_pos
        plan.miss_centre = c
        plan.cup_centre = (c[0] + plan.seen_offset_x_m, c[1] + plan.seen_offset_y_m,
                           c[2] + plan.seen_offset_z_m)
        return plan

    def _obstacle_boxes(self) -> list[tuple[float, float, float, float]]:
        """What the operator sees of what stands in the way: every obstacle but the cup it
        pours into, as (x, y, horizontal radius, top z) (m)."""
        out = []
        for o in self.scene.obstacles():
            if o.name == self.target or o.shape is None:
                continue
            pose = self.world.get(o.name).pose
            shape = o.shape
            if isinstance(shape, Cylinder):
                radius, top = shape.radius_m, pose.position[2] + shape.top_z_m
            elif hasattr(shape, "size_m"):
                sx, sy, sz = shape.size_m
                radius, top = 0.5 * math.hypot(sx, sy), pose.position[2] + 0.5 * sz
            else:
                r = float(getattr(shape, "radius_m", 0.0))
                radius, top = r, pose.position[2] + r
            out.append((pose.position[0], pose.position[1], radius, top))
        return out

    # --- views -------------------------------------------------------------------------
    def markers(self) -> Sequence[Marker]:
        points = stream_points(self.liquid, self._bottle.pose, self.scene.table.top_z_m)
        return [(p, 0.005, WATER_RGBA) for p in points]

    def moment(self) -> str | None:
        return "liquid starts to flow" if self.liquid.flow_ml_s > 0.0 else None

    @classmethod
    def describe(cls, values: Mapping[str, Any]) -> str:
        parts = []
        if "poured_ml" in values:
            target = values.get("target_ml")
            of = f" of {float(target):g}" if target is not None else ""
            parts.append(f"poured {float(values['poured_ml']):.1f} ml{of}")
        if "spilled_ml" in values:
            parts.append(f"spilled {float(values['spilled_ml']):.1f} ml")
        if "in_bottle_ml" in values:
            parts.append(f"{float(values['in_bottle_ml']):.1f} ml left in the bottle")
        if "max_tilt_deg" in values:
            parts.append(f"max tilt {float(values['max_tilt_deg']):.0f}°")
        return ", ".join(parts)

    @classmethod
    def report_rows(cls, metrics: Mapping[str, Any]) -> list[tuple[str, str]]:
        return [
            ("poured", f"{float(metrics.get('poured_ml', 0)):.0f} ml of "
                       f"{float(metrics.get('target_ml', 0)):.0f} ml"),
            ("spilled", f"{float(metrics.get('spilled_ml', 0)):.1f} ml"),
        ]

    @classmethod
    def views(cls, scene: Scene) -> TaskViews:
        target = float(scene.task_settings.get("target_ml", 0.0))
        timeline = Figure(
            "timeline.png",
            "{controller} with the {operator} operator: distance and tilt, shaded by the "
            "active phase",
            "Distance from the bottle to the cup and the bottle's tilt over time. The "
            "background shows which phase of the tree was active; dashed lines are the tree's "
            "thresholds.",
            (Panel("bottle–cup distance [m]", (Line("distance_m", "distance"),),
                   feature="distance", feature_unit=" m"),
             Panel("bottle tilt [deg]", (Line("tilt_deg", "tilt"),), feature="tilt",
                   feature_unit="°")),
        )
        liquid = Figure(
            "liquid.png",
            "Liquid: volume in the cup and spilled (bands: active phase as above)",
            "Volume that landed in the cup and volume spilled, against the target.",
            (Panel("volume [ml]",
                   (Line("poured_ml", "in the cup (poured)", "#1f77b4", width=2.0),
                    Line("spilled_ml", "spilled", "#d62728", width=2.0)),
                   references=(Reference(target, f"target {target:g} ml", "#1f77b4", ":", 1.2),)
                   if target else (),
                   ylim=(0.0, None), legend="center left"),),
            height_in=3.8, phase_legend=False,
        )
        typical = (
            Panel("volume (ml)",
                  (Line("poured_ml", "poured (ml)", width=1.4),
                   Line("spilled_ml", "spilled × 10 (ml)", "#d62728", "--", 1.0, scale=10.0)),
                  ylim=(0.0, None)),
            Panel("tilt (°)", (Line("tilt_deg", "tilt (°)", "#1f77b4", width=1.0, alpha=0.8),),
                  ylim=(0.0, 150.0), yticks=(0.0, 30.0, 60.0, 90.0, 120.0), colour="#1f77b4"),
        )
        limit = 100.0 * float(scene.task_settings.get("max_spill_fraction", 0.05))
        spill = Distribution("spill_pct", "spill", "spill (% of liquid that left the bottle)",
                             "Spill, all trials",
                             Reference(limit, f"{limit:g} % limit", "#d62728", "--"))
        summary = (SummaryColumn("mean_spilled_ml", "mean spill (ml)", "spill ml"),
                   SummaryColumn("mean_spill_pct", "mean spill (%)", "spill %"),
                   SummaryColumn("max_spill_pct", "max spill (%)", ""),
                   SummaryColumn("collision_rate", "collisions (share of trials)", "coll."))
        return TaskViews((timeline, liquid), cls.TARGET, typical, (spill,), summary)

    # --- many trials -------------------------------------------------------------------
    @classmethod
    def aggregate(cls, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        spill_pct = [100.0 * float(r["spilled_ml"]) / float(r["left_bottle_ml"])
                     for r in rows if float(r["left_bottle_ml"]) > 0.0]
        return {
            "mean_poured_ml": _rounded(_mean([float(r["poured_ml"]) for r in rows]), 2),
            "mean_spilled_ml": _rounded(_mean([float(r["spilled_ml"]) for r in rows]), 3),
            "mean_spill_pct": _rounded(_mean(spill_pct), 3),
            "max_spill_pct": _rounded(max(spill_pct) if spill_pct else None, 3),
        } | collision_summary(rows)

    @classmethod
    def targets(cls, summary: Sequence[Mapping[str, Any]]) -> list[tuple[str, bool | None]]:
        """With bci input: the corrected tree pours in ≥ 95 % of trials and spills ≤ 5 %,
        direct teleoperation succeeds in ≤ 30 %."""
        cells = {(s["controller"], s["operator"]): s for s in summary}
        out: list[tuple[str, bool | None]] = []
        pour = cells.get(("pour", "bci"))
        direct = cells.get(("direct", "bci"))
        if pour is not None:
            out.append((f"pour × bci succeeds in ≥ 95 % of trials: {_pct(pour['success_rate'])}",
                        pour["success_rate"] >= 0.95))
            worst = pour.get("max_spill_pct")
            worst_text = "—" if worst is None else f"{worst:.2f}"
            out.append((f"pour × bci spills ≤ 5 % (worst trial {worst_text} %)",
                        None if worst is None else worst <= 5.0))
        if direct is not None:
            out.append((f"direct × bci succeeds in ≤ 30 % of trials: "
                        f"{_pct(direct['success_rate'])}", direct["success_rate"] <= 0.30))
        return out


def _mean(xs: Sequence[float]) -> float | None:
    return float(statistics.fmean(xs)) if xs else None


def _rounded(x: float | None, nd: int) -> float | None:
    return None if x is None else round(x, nd)


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100.0 * x:.1f} %"


# --- what the operator wants ----------------------------------------------------------------


@dataclass
class PouringPlan:
    """The operator's goal-seeking policy for pouring (world terms only).

    Stance: the bottle's origin ``stance_back_m`` short of the cup's axis (on the side the
    bottle comes from) and ``stance_up_m`` above the rim, so that, tipped far enough to pour,
    the neck is over the near half of the opening. The operator is *in position* within
    ``near_m`` of the stance (and stays so until ``far_m``); before that it moves there
    (full speed until ``slow_m`` away, proportional after). In position — or as soon as
    liquid comes — it tips the bottle towards the cup: fast until ``caution_deg`` short of
    the tilt at which it expects the liquid to come, slowly after; once pouring it holds the
    tilt ``margin_deg`` past the onset for what is left (the onset rises as the bottle
    empties), widening the margin while the flow is below ``flow_low_ml_s`` and narrowing it
    above ``flow_high_ml_s``. A stream that misses the cup makes it tip back
    and shift the stance against the miss. When the cup holds the target, it tips back.

    The expected onset is the bottle's critical tilt (:func:`~phast.sim.liquid.pour_onset_deg`)
    for the volume the operator *judges* to be in it: the fill it saw at its first look, off by
    the relative ``fill_error``, less what it has seen leave (in the cup and spilled), plus its
    ``onset_error_deg``: people judge when a container will pour by imagining it tilted
    (Schwartz & Black, "Inferences through imagined actions", J. Exp. Psychol. LMC 1999), and
    a person cannot read the liquid's state, only watch the stream; ``caution_deg`` covers the
    rest. A move-and-wait operator tips in steps: to ``caution_deg / 2`` short of the expected
    onset, then 2° at a time.

    ``cup_centre`` is where the operator *sees* the cup (the task adds the seen offset,
    ``seen_offset_*_m``). ``obstacles`` are what it sees standing in the way, ``(x, y, radius,
    top z)``: moving to the stance, it lifts the bottle's base ``lift_margin_m`` over any
    that is ahead within the bottle's reach of the straight line, before going on.
    """

    cup_centre: tuple[float, float, float]
    bottle: BottleShape
    target_ml: float
    stance_up_m: float = 0.05
    stance_margin_m: float = 0.01
    near_m: float = 0.04
    far_m: float = 0.07
    slow_m: float = 0.05
    flow_low_ml_s: float = 40.0
    flow_high_ml_s: float = 100.0
    tilt_fast: float = 0.8
    tilt_slow: float = 0.3
    caution_deg: float = 8.0
    margin_deg: float = 2.0
    margin_rate_deg_s: float = 2.0
    track_deg: float = 4.0
    lean_gain: float = 2.0
    lift_margin_m: float = 0.04
    seen_offset_x_m: float = 0.0
    seen_offset_y_m: float = 0.0
    seen_offset_z_m: float = 0.0
    fill_error: float = 0.0
    onset_error_deg: float = 0.0
    obstacles: list[tuple[float, float, float, float]] = field(default_factory=list)
    judged_fill_ml: float = -1.0
    miss_centre: tuple[float, float, float] | None = None
    in_position: bool = False
    offset: list[float] = field(default_factory=lambda: [0.0, 0.0])
    _last_decision: float = 0.0
    _toward: tuple[float, float, float] = (1.0, 0.0, 0.0)

    @property
    def stance_back_m(self) -> float:
        return 0.5 * self.bottle.height_m + self.stance_margin_m

    def toward(self, c: Sequence[float]) -> tuple[float, float, float]:
        cc = self.cup_centre
        hx, hy = cc[0] - c[0], cc[1] - c[1]
        n = math.hypot(hx, hy)
        if n > 1e-6:
            self._toward = (hx / n, hy / n, 0.0)
        return self._toward

    def stance(self, h: Sequence[float]) -> tuple[float, float, float]:
        cc = self.cup_centre
        back = self.stance_back_m
        return (cc[0] - back * h[0] + self.offset[0], cc[1] - back * h[1] + self.offset[1],
                cc[2] + self.stance_up_m)

    def decide(self, seen: Observation, now_s: float) -> tuple[Intent, float]:
        """The intent at time ``now_s`` (s), and how long a move-and-wait operator would hold it."""
        obs = seen
        now = now_s
        c = obs.centre
        h = self.toward(c)
        g = self.stance(h)
        ex, ey, ez = g[0] - c[0], g[1] - c[1], g[2] - c[2]
        err = math.sqrt(ex * ex + ey * ey + ez * ez)
        if err < self.near_m:
            self.in_position = True
        elif err > self.far_m:
            self.in_position = False
        flowing = obs.flow_ml_s > 0.0
        lean = self._lean(obs.axis, h)
        w_full = _RATE_RAD_S
        still = (0.0, 0.0, 0.0)
        elapsed = max(0.0, now - self._last_decision)
        self._last_decision = now
        if obs.poured_ml >= self.target_ml:
            return Intent(still, -self.tilt_fast * w_full, lean, h), 0.5
        if flowing and not obs.into_cup:
            self._shift_stance(obs, h)
            return Intent(still, -self.tilt_slow * w_full, lean, h), 0.3
        if self.judged_fill_ml < 0.0:  # the first look at the bottle
            self.judged_fill_ml = obs.in_bottle_ml * (1.0 + self.fill_error)
        if not (self.in_position or flowing):
            lift = self._lift(c, g)
            if lift is not None:
                ex, ey, ez = lift
                err = math.sqrt(ex * ex + ey * ey + ez * ez)
            speed = NOMINAL_SPEED_M_S * min(1.0, err / self.slow_m)
            s = speed / err if err > 1e-9 else 0.0
            return Intent((ex * s, ey * s, ez * s), 0.0, lean, h), 0.95 * err / max(speed, 1e-9)
        tilt = math.degrees(math.acos(min(1.0, max(-1.0, obs.axis[2]))))
        judged = max(0.0, self.judged_fill_ml - obs.poured_ml - obs.spilled_ml)
        onset = pour_onset_deg(self.bottle, judged) + self.onset_error_deg
        if not flowing:
            to_go = onset - tilt
            if to_go > self.caution_deg:
                rate = self.tilt_fast * w_full
                return Intent(still, rate, lean, h), \
                    math.radians(to_go - 0.5 * self.caution_deg) / rate
            rate = self.tilt_slow * w_full
            return Intent(still, rate, lean, h), math.radians(2.0) / rate
        # Pouring: hold the tilt a little past the onset for what is left in the bottle (it
        # rises as the bottle empties), nudging the margin by the flow seen.
        if obs.flow_ml_s < self.flow_low_ml_s:
            self.margin_deg = min(self.margin_deg + self.margin_rate_deg_s * elapsed, 10.0)
        elif obs.flow_ml_s > self.flow_high_ml_s:
            self.margin_deg = max(self.margin_deg - self.margin_rate_deg_s * elapsed, 0.0)
        error = onset + self.margin_deg - tilt
        rate = max(-1.0, min(1.0, error / self.track_deg)) * self.tilt_slow * w_full
        hold = math.radians(abs(error)) / abs(rate) if rate else 0.0
        return Intent(still, rate, lean, h), hold

    def _lift(self, c: Sequence[float], g: Sequence[float]) -> tuple[float, float, float] | None:
        """The displacement (m) to aim for instead of ``g - c`` while an obstacle ahead is too
        high to pass: straight up, and forward once the base is high enough to clear it."""
        if not self.obstacles:
            return None
        dx, dy = g[0] - c[0], g[1] - c[1]
        length = math.hypot(dx, dy)
        if length < 1e-6:
            return None
        half = 0.5 * self.bottle.height_m
        reach = self.bottle.radius_m + 0.03
        for ox, oy, radius, top in self.obstacles:
            s = ((ox - c[0]) * dx + (oy - c[1]) * dy) / length
            if s < -radius - reach or s > length + radius:
                continue  # behind the bottle or beyond the stance
            px, py = c[0] + s * dx / length, c[1] + s * dy / length
            if math.hypot(ox - px, oy - py) > radius + reach:
                continue
            need = top + half + self.lift_margin_m
            if c[2] < need - 0.005 and s - radius - reach < 0.05:
                return (0.0, 0.0, need - c[2] + 0.01)  # close and too low: straight up
            return (dx, dy, max(need - c[2], g[2] - c[2]))  # keep above it until past
        return None

    def _lean(self, a: Sequence[float], h: Sequence[float]) -> tuple[float, float, float]:
        """Rotation (world rotation vector, rad/s) that removes the bottle's sideways lean."""
        px, py = -h[1], h[0]  # ẑ × toward
        side = a[0] * px + a[1] * py
        dx, dy, dz = a[0] - side * px, a[1] - side * py, a[2]
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        if n < 1e-6 or abs(side) < 1e-3:
            return (0.0, 0.0, 0.0)
        dx, dy, dz = dx / n, dy / n, dz / n
        k = self.lean_gain
        # a × a_des has magnitude sin(lean angle) and turns a towards a_des.
        return (k * (a[1] * dz - a[2] * dy), k * (a[2] * dx - a[0] * dz),
                k * (a[0] * dy - a[1] * dx))

    def _shift_stance(self, obs: Observation, h: Sequence[float]) -> None:
        if obs.landing is None:
            return
        # The miss is seen relative to the cup itself (where the stream lands beside it), which
        # people judge far better than where the cup is: the true centre, not the seen one.
        cc = self.miss_centre if self.miss_centre is not None else self.cup_centre
        mx, my = obs.landing[0] - cc[0], obs.landing[1] - cc[1]
        # Move the stance against the miss, a little at a time (bounded).
        for i, m in enumerate((mx, my)):
            self.offset[i] = min(max(self.offset[i] - 0.02 * m, -0.05), 0.05)
