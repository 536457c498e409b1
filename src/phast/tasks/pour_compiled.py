"""Pouring, compiled: the pouring task's form for the batch kernels (docs/design.md §17).

It implements the hooks of :mod:`phast.kernels.task` for the records below, operation for
operation as :mod:`phast.tasks.pour` does in Python:

* ``task_step`` — the liquid (:func:`phast.kernels.liquid.liquid_step`), the smallest rim
  clearance (:func:`phast.tasks.pour.rim_clearance_m`), the largest tilts, the bottle's
  clearance to the cups, the obstacles and the table top
  (:class:`phast.tasks.collisions.ObstacleWatch`, through :mod:`phast.kernels.clearance`);
  the trial is over when the bottle touches one of them, the cup holds the target or the
  bottle is empty (``PourTask.step``);
* ``task_perceive`` — what the operator sees: the bottle's centre and axis, the fill, the
  stream and where it lands (``PourTask.perceive``), as a row of :data:`OBS_FIELDS` numbers;
* ``task_decide`` — the operator's plan (``PouringPlan.decide``): the cup where the operator
  sees it (the miss measured against the true one), the onset expected for the fill it judged
  at its first look, the lift over the obstacles it sees on its way (``PouringPlan._lift``).

:data:`POUR_COMPILED` fills a trial's records from the reference task object of the trial
(after its ``start()``: the liquid's first look, the first distance) and from the plan with
the operator's settings, and hands the end state back to that object, which reports the
outcome and the metrics as it always does. :data:`phast.tasks.registry.COMPILED_TASKS`
names it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba.extending import register_jitable

from phast.arith.liquid import LIQUID, LIQUID_STATE, liquid_step, onset_deg
from phast.arith.records import fields, merged
from phast.kernels.clearance import bounding_radius, pair_distance, place_geom, query_addresses
from phast.kernels.mathlib import hypot
from phast.kernels.records import Record
from phast.kernels.task import DataBank, implement_hooks
from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S
from phast.sim.liquid import _onset_table, surface_table_flat
from phast.tasks.pour import PourTask

F8 = "f8"
I8 = "i8"
MAX_OBSTACLES = 8
"""Obstacles (cups included) a compiled pouring trial measures its clearance to, at most."""
SKIP_MARGIN_M = 1e-4
"""How far (m) beyond the smallest clearance so far a pair's bounding spheres must be apart
for its distance to be left unasked in a tick (well above MuJoCo's distance tolerance)."""

PARAMS_TYPE = merged("PourParams", LIQUID, fields(*[
    ("onset_at", I8),
    # the task's end and metrics
    ("target_ml", F8), ("far2", F8), ("near_h2", F8), ("half_h", F8), ("bottle_r", F8),
    ("cup_pos", F8, (3,)),
    # collisions (ObstacleWatch): per obstacle its query's model, data, geom_xpos and
    # geom_xmat addresses, the geom centre and bounding radius; the table top
    ("n_obst", I8), ("obst_addr", I8, (MAX_OBSTACLES, 4)), ("obst_centre", F8, (MAX_OBSTACLES, 3)),
    ("obst_bound", F8, (MAX_OBSTACLES,)), ("geom_off", F8), ("geom_bound", F8),
    ("table", I8), ("table_z", F8), ("cyl_r", F8), ("cyl_bottom", F8), ("cyl_top", F8),
    # the operator's plan (PouringPlan, with the operator's settings)
    ("plan_cup", F8, (3,)), ("plan_target_ml", F8), ("stance_back_m", F8),
    ("stance_up_m", F8), ("near_m", F8), ("far_m", F8), ("slow_m", F8),
    ("flow_low_ml_s", F8), ("flow_high_ml_s", F8), ("tilt_fast", F8), ("tilt_slow", F8),
    ("caution_deg", F8), ("margin_rate_deg_s", F8), ("track_deg", F8), ("lean_gain", F8),
    ("plan_onset_at", I8), ("plan_capacity_ml", F8), ("nominal_speed", F8),
    ("nominal_rate", F8), ("step_rad", F8),
    ("miss_cup", F8, (3,)), ("fill_error", F8), ("onset_error_deg", F8),
    ("lift_margin_m", F8), ("lift_half_h", F8), ("lift_reach_m", F8),
    ("obstacles_at", I8), ("n_obstacles", I8),
]))
PARAMS = PARAMS_TYPE.dtype
"""A trial's constants: the liquid's, the end rule's and metrics', the plan's (SI; ml).

The plan's ``plan_cup`` is where the operator sees the cup (``PouringPlan.cup_centre``, with
the seen offset), ``miss_cup`` the true centre a stream's miss is measured against
(``miss_centre``). The obstacles it sees (``PouringPlan.obstacles``) are ``n_obstacles`` rows
of ``(x, y, horizontal radius, top z)`` (m) in ``data`` from ``obstacles_at`` (row-major, 4
numbers a row; a batch stores each distinct set once)."""

STATE_TYPE = merged("PourState", LIQUID_STATE, fields(*[
    # metrics
    ("max_tilt_deg", F8), ("dist_at_max_m", F8), ("max_tilt_far_deg", F8),
    ("min_clear_m", F8),
    # collisions: the smallest clearance, the obstacle closest then and the one hit (-1:
    # none; n_obst: the table)
    ("min_clearance_m", F8), ("closest", I8), ("hit", I8),
    ("geom_pos", F8, (3,)), ("geom_mat", F8, (9,)),
    # the plan's state
    ("in_position", I8), ("offset", F8, (2,)), ("last_decision", F8), ("toward", F8, (3,)),
    ("margin_deg", F8), ("judged_fill_ml", F8),
]))
STATE = STATE_TYPE.dtype
"""A trial's state: the liquid, the metrics, the plan's own state (``judged_fill_ml``: the
fill the operator judged at its first look, ml; negative until then)."""

OBS_FIELDS = 15
"""An observation: centre (3), axis (3), in bottle, poured, spilled, head, flow, into cup,
has landing, landing (2)."""
O_IN_BOTTLE, O_POURED, O_SPILLED, O_HEAD, O_FLOW, O_INTO_CUP, O_HAS_LANDING, O_LANDING = \
    6, 7, 8, 9, 10, 11, 12, 13

_RIM_ANGLES = tuple(math.radians(a) for a in (-30.0, -15.0, 0.0, 15.0, 30.0, 180.0))
RAD_TO_DEG = 180.0 / math.pi
DEG_TO_RAD = math.pi / 180.0


# --- the task's step ------------------------------------------------------------------------

@register_jitable
def rim_clearance(obj: np.ndarray, c: int, half_h: float, radius: float, cup: np.ndarray,
                  cup_r: float) -> float:
    """Smallest distance from the cup's rim to the body of the bottle ``obj[c]``
    (:func:`phast.tasks.pour.rim_clearance_m`)."""
    w, x, y, z = obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6]
    ax = 2.0 * (x * z + w * y)
    ay = 2.0 * (y * z - w * x)
    az = 1.0 - 2.0 * (x * x + y * y)
    p0, p1, p2 = obj[c, 0], obj[c, 1], obj[c, 2]
    face = math.atan2(p1 - cup[1], p0 - cup[0])
    bx, by, bz = p0 - half_h * ax, p1 - half_h * ay, p2 - half_h * az
    length = 2.0 * half_h
    best = math.inf
    for off in _RIM_ANGLES:
        qx = cup[0] + cup_r * math.cos(face + off) - bx
        qy = cup[1] + cup_r * math.sin(face + off) - by
        qz = cup[2] - bz
        s = qx * ax + qy * ay + qz * az
        s = 0.0 if s < 0.0 else (length if s > length else s)
        dx, dy, dz = qx - s * ax, qy - s * ay, qz - s * az
        d = dx * dx + dy * dy + dz * dz
        if d < best:
            best = d
    return math.sqrt(best) - radius


@register_jitable
def pour_step(tp: Record, ts: Record, obj: np.ndarray, c: int, dt: float,
              data: np.ndarray) -> bool:
    """The task's step (``PourTask.step``): the liquid, the rim clearance, the tilts, the
    collisions; ``True`` when the trial is over."""
    liquid_step(tp, ts, ((obj[c, 0], obj[c, 1], obj[c, 2]),
                         (obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6])), dt, data)
    cup = tp.cup_pos
    p0, p1, p2 = obj[c, 0], obj[c, 1], obj[c, 2]
    hx, hy = p0 - cup[0], p1 - cup[1]
    if hx * hx + hy * hy < tp.near_h2:
        clear = rim_clearance(obj, c, tp.half_h, tp.bottle_r, cup, tp.cup_r)
        if clear < ts.min_clear_m:
            ts.min_clear_m = clear
    tilt = ts.tilt_deg
    if tilt > ts.max_tilt_far_deg:
        cx, cy, cz = p0 - cup[0], p1 - cup[1], p2 - cup[2]
        d2 = cx * cx + cy * cy + cz * cz
        if tilt > ts.max_tilt_deg:
            ts.max_tilt_deg = tilt
            ts.dist_at_max_m = math.sqrt(d2)
        if d2 > tp.far2:
            ts.max_tilt_far_deg = tilt
    hit = watch_step(tp, ts, obj, c)
    return hit or ts.poured_ml >= tp.target_ml or ts.in_bottle_ml <= 0.0


@register_jitable
def watch_step(tp: Record, ts: Record, obj: np.ndarray, c: int) -> bool:
    """The bottle's clearance now to every obstacle and the table top
    (``ObstacleWatch.step``); ``True`` when it touches or overlaps one.

    A pair whose bounding spheres are further apart than the smallest clearance so far (and
    than zero) by :data:`SKIP_MARGIN_M` cannot lower it nor touch, so its distance is not
    asked: the smallest clearance, the closest obstacle and the one hit are those of asking
    every tick."""
    now = math.inf
    which = -1
    n = tp.n_obst
    if n > 0:
        pos = ts.geom_pos
        mat = ts.geom_mat
        place_geom(obj[c], tp.geom_off, pos, mat)
        floor = ts.min_clearance_m
        floor = 0.0 if floor < 0.0 else floor
        for j in range(n):
            oc = tp.obst_centre[j]
            dx, dy, dz = pos[0] - oc[0], pos[1] - oc[1], pos[2] - oc[2]
            apart = math.sqrt(dx * dx + dy * dy + dz * dz) - tp.geom_bound - tp.obst_bound[j]
            if apart > floor + SKIP_MARGIN_M:
                continue
            a = tp.obst_addr[j]
            d = pair_distance(a[0], a[1], a[2], a[3], pos, mat)
            if d < now:
                now = d
                which = j
    if tp.table:
        x, y = obj[c, 4], obj[c, 5]
        az = 1.0 - 2.0 * (x * x + y * y)
        q = 1.0 - az * az
        side = math.sqrt(q if q > 0.0 else 0.0) * tp.cyl_r
        pz = obj[c, 2]
        lo = pz + tp.cyl_bottom * az
        hi = pz + tp.cyl_top * az
        d = (lo if lo < hi else hi) - side - tp.table_z
        if d < now:
            now = d
            which = n
    if now < ts.min_clearance_m:
        ts.min_clearance_m = now
        ts.closest = which
    if now < 0.0 and ts.hit < 0:
        ts.hit = which
    return now < 0.0


# --- what the operator sees -----------------------------------------------------------------

@register_jitable
def perceive(tp: Record, ts: Record, obj: np.ndarray, c: int, ring: np.ndarray,
             r: int) -> None:
    """What the operator sees (``PourTask.perceive``), into ``ring[r]``."""
    w, x, y, z = obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6]
    ring[r, 0] = obj[c, 0]
    ring[r, 1] = obj[c, 1]
    ring[r, 2] = obj[c, 2]
    ring[r, 3] = 2.0 * (x * z + w * y)
    ring[r, 4] = 2.0 * (y * z - w * x)
    ring[r, 5] = 1.0 - 2.0 * (x * x + y * y)
    ring[r, O_IN_BOTTLE] = ts.in_bottle_ml
    ring[r, O_POURED] = ts.poured_ml
    ring[r, O_SPILLED] = ts.spilled_ml
    ring[r, O_HEAD] = ts.head_m
    ring[r, O_FLOW] = ts.flow_ml_s
    ring[r, O_INTO_CUP] = ts.into_cup
    ring[r, O_HAS_LANDING] = ts.has_landing
    ring[r, O_LANDING] = ts.landing[0]
    ring[r, O_LANDING + 1] = ts.landing[1]


# --- what the operator wants ----------------------------------------------------------------

@register_jitable
def _lean(a0: float, a1: float, a2: float, h0: float, h1: float,
          gain: float) -> tuple[float, float, float]:
    """The rotation that removes the bottle's sideways lean (``PouringPlan._lean``)."""
    px, py = -h1, h0
    side = a0 * px + a1 * py
    dx, dy, dz = a0 - side * px, a1 - side * py, a2
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n < 1e-6 or abs(side) < 1e-3:
        return (0.0, 0.0, 0.0)
    dx, dy, dz = dx / n, dy / n, dz / n
    return (gain * (a1 * dz - a2 * dy), gain * (a2 * dx - a0 * dz), gain * (a0 * dy - a1 * dx))


@register_jitable
def _intent(s: Record, vx: float, vy: float, vz: float, tilt: float,
            lean: tuple[float, float, float], h: np.ndarray) -> None:
    s.i_v[0] = vx
    s.i_v[1] = vy
    s.i_v[2] = vz
    s.i_tilt = tilt
    s.i_lean[0] = lean[0]
    s.i_lean[1] = lean[1]
    s.i_lean[2] = lean[2]
    s.i_toward[0] = h[0]
    s.i_toward[1] = h[1]
    s.i_toward[2] = h[2]


@register_jitable
def _lift(tp: Record, data: np.ndarray, c0: float, c1: float, c2: float, g0: float, g1: float,
          g2: float) -> tuple[bool, float, float, float]:
    """The displacement (m) to aim for instead of ``g - c`` while an obstacle ahead is too high
    to pass, flagged ``True``; ``False`` when none is (``PouringPlan._lift``)."""
    dx, dy = g0 - c0, g1 - c1
    length = hypot(dx, dy)
    if length < 1e-6:
        return (False, 0.0, 0.0, 0.0)
    half = tp.lift_half_h
    reach = tp.lift_reach_m
    at = tp.obstacles_at
    for k in range(tp.n_obstacles):
        b = at + 4 * k
        ox, oy, radius, top = data[b], data[b + 1], data[b + 2], data[b + 3]
        s = ((ox - c0) * dx + (oy - c1) * dy) / length
        if s < -radius - reach or s > length + radius:
            continue  # behind the bottle or beyond the stance
        px, py = c0 + s * dx / length, c1 + s * dy / length
        if hypot(ox - px, oy - py) > radius + reach:
            continue
        need = top + half + tp.lift_margin_m
        if c2 < need - 0.005 and s - radius - reach < 0.05:
            return (True, 0.0, 0.0, need - c2 + 0.01)  # close and too low: straight up
        up, stance_up = need - c2, g2 - c2
        return (True, dx, dy, stance_up if stance_up > up else up)  # keep above it
    return (False, 0.0, 0.0, 0.0)


@register_jitable
def decide(tp: Record, ts: Record, s: Record, ring: np.ndarray, r: int, now: float,
           data: np.ndarray) -> float:
    """The plan's decision at ``now`` on the observation ``ring[r]`` (``PouringPlan.decide``):
    sets the intent in ``s``, returns how long a move-and-wait operator holds it (s)."""
    cc = tp.plan_cup
    c0, c1, c2 = ring[r, 0], ring[r, 1], ring[r, 2]
    hx = cc[0] - c0
    hy = cc[1] - c1
    n = hypot(hx, hy)
    h = ts.toward
    if n > 1e-6:
        h[0] = hx / n
        h[1] = hy / n
        h[2] = 0.0
    back = tp.stance_back_m
    g0 = cc[0] - back * h[0] + ts.offset[0]
    g1 = cc[1] - back * h[1] + ts.offset[1]
    g2 = cc[2] + tp.stance_up_m
    ex, ey, ez = g0 - c0, g1 - c1, g2 - c2
    err = math.sqrt(ex * ex + ey * ey + ez * ez)
    if err < tp.near_m:
        ts.in_position = 1
    elif err > tp.far_m:
        ts.in_position = 0
    flow = ring[r, O_FLOW]
    flowing = flow > 0.0
    lean = _lean(ring[r, 3], ring[r, 4], ring[r, 5], h[0], h[1], tp.lean_gain)
    w_full = tp.nominal_rate
    since = now - ts.last_decision
    elapsed = since if since > 0.0 else 0.0
    ts.last_decision = now
    if ring[r, O_POURED] >= tp.plan_target_ml:
        _intent(s, 0.0, 0.0, 0.0, -tp.tilt_fast * w_full, lean, h)
        return 0.5
    if flowing and not ring[r, O_INTO_CUP]:
        if ring[r, O_HAS_LANDING]:  # the miss against the true centre
            mc = tp.miss_cup
            mx = ring[r, O_LANDING] - mc[0]
            my = ring[r, O_LANDING + 1] - mc[1]
            o = ts.offset[0] - 0.02 * mx
            o = -0.05 if o < -0.05 else o
            ts.offset[0] = 0.05 if o > 0.05 else o
            o = ts.offset[1] - 0.02 * my
            o = -0.05 if o < -0.05 else o
            ts.offset[1] = 0.05 if o > 0.05 else o
        _intent(s, 0.0, 0.0, 0.0, -tp.tilt_slow * w_full, lean, h)
        return 0.3
    if ts.judged_fill_ml < 0.0:  # the first look at the bottle
        ts.judged_fill_ml = ring[r, O_IN_BOTTLE] * (1.0 + tp.fill_error)
    if not (ts.in_position or flowing):
        if tp.n_obstacles > 0:
            lifted, lx, ly, lz = _lift(tp, data, c0, c1, c2, g0, g1, g2)
            if lifted:
                ex, ey, ez = lx, ly, lz
                err = math.sqrt(ex * ex + ey * ey + ez * ez)
        q = err / tp.slow_m
        speed = tp.nominal_speed * (q if q < 1.0 else 1.0)
        k = speed / err if err > 1e-9 else 0.0
        _intent(s, ex * k, ey * k, ez * k, 0.0, lean, h)
        return 0.95 * err / (1e-9 if speed < 1e-9 else speed)
    a2 = ring[r, 5]
    a2 = a2 if a2 > -1.0 else -1.0
    a2 = a2 if a2 < 1.0 else 1.0
    tilt = math.acos(a2) * RAD_TO_DEG
    judged = ts.judged_fill_ml - ring[r, O_POURED] - ring[r, O_SPILLED]
    judged = judged if judged > 0.0 else 0.0
    onset = onset_deg(data, tp.plan_onset_at, judged, tp.plan_capacity_ml) + tp.onset_error_deg
    if not flowing:
        to_go = onset - tilt
        if to_go > tp.caution_deg:
            rate = tp.tilt_fast * w_full
            _intent(s, 0.0, 0.0, 0.0, rate, lean, h)
            return (to_go - 0.5 * tp.caution_deg) * DEG_TO_RAD / rate
        rate = tp.tilt_slow * w_full
        _intent(s, 0.0, 0.0, 0.0, rate, lean, h)
        return tp.step_rad / rate
    if flow < tp.flow_low_ml_s:
        m = ts.margin_deg + tp.margin_rate_deg_s * elapsed
        ts.margin_deg = 10.0 if m > 10.0 else m
    elif flow > tp.flow_high_ml_s:
        m = ts.margin_deg - tp.margin_rate_deg_s * elapsed
        ts.margin_deg = 0.0 if m < 0.0 else m
    error = onset + ts.margin_deg - tilt
    e = error / tp.track_deg
    e = e if e < 1.0 else 1.0
    e = e if e > -1.0 else -1.0
    rate = e * tp.tilt_slow * w_full
    _intent(s, 0.0, 0.0, 0.0, rate, lean, h)
    return abs(error) * DEG_TO_RAD / abs(rate) if rate != 0.0 else 0.0


implement_hooks(STATE, pour_step, perceive, decide)


# --- the Python side ------------------------------------------------------------------------

class PourCompiled:
    """The pouring task's :class:`~phast.kernels.task.CompiledTask`."""

    TASK = PourTask
    SEEDED_START = False  # PourTask.start draws nothing
    PARAMS = PARAMS
    STATE = STATE
    OBS_FIELDS = OBS_FIELDS

    def unsupported(self, task: PourTask) -> str | None:
        return self._watch_unsupported(task)

    @staticmethod
    def _watch_unsupported(task: PourTask) -> str | None:
        """Why the task's obstacles are beyond the compiled collision test, or ``None``."""
        watch = task.obstacles
        if len(watch._queries) > MAX_OBSTACLES:
            return (f"the compiled pouring task measures the clearance to {MAX_OBSTACLES} "
                    f"obstacles at most, the scene has {len(watch._queries)}")
        return None

    def fill(self, tp: Record, ts: Record, task: PourTask, plan_settings: Mapping[str, float],
             bank: DataBank) -> None:
        liquid = task.liquid
        shape = liquid.shape
        LIQUID.put(liquid.params, tp)
        tp["surface_at"] = bank.offset(("surface", shape), lambda: surface_table_flat(shape))
        tp["onset_at"] = bank.offset(("onset", shape), lambda: _onset_table(shape))
        tp["target_ml"] = task.target_ml
        tp["far2"] = task._far2
        tp["near_h2"] = task._near_h2
        tp["half_h"] = task._half_h
        tp["bottle_r"] = task._radius
        tp["cup_pos"] = task._cup_pos
        plan = task.operator_plan(plan_settings)
        tp["plan_cup"] = plan.cup_centre
        tp["plan_target_ml"] = plan.target_ml
        tp["stance_back_m"] = plan.stance_back_m
        for key in ("stance_up_m", "near_m", "far_m", "slow_m", "flow_low_ml_s",
                    "flow_high_ml_s", "tilt_fast", "tilt_slow", "caution_deg",
                    "margin_rate_deg_s", "track_deg", "lean_gain"):
            tp[key] = getattr(plan, key)
        tp["plan_onset_at"] = bank.offset(("onset", plan.bottle),
                                          lambda: _onset_table(plan.bottle))
        tp["plan_capacity_ml"] = plan.bottle.capacity_ml
        tp["nominal_speed"] = NOMINAL_SPEED_M_S
        tp["nominal_rate"] = math.radians(NOMINAL_RATE_DEG_S)
        tp["step_rad"] = math.radians(2.0)
        tp["miss_cup"] = plan.miss_centre if plan.miss_centre is not None else plan.cup_centre
        tp["fill_error"] = plan.fill_error
        tp["onset_error_deg"] = plan.onset_error_deg
        tp["lift_margin_m"] = plan.lift_margin_m
        tp["lift_half_h"] = 0.5 * plan.bottle.height_m
        tp["lift_reach_m"] = plan.bottle.radius_m + 0.03
        boxes = np.array(plan.obstacles, dtype=float).reshape(-1, 4)
        tp["n_obstacles"] = len(boxes)
        tp["obstacles_at"] = (bank.offset(("obstacles", boxes.tobytes()), lambda: boxes)
                              if len(boxes) else 0)
        # The state after the task's start(): the liquid's first look, the first distance.
        LIQUID_STATE.put(liquid.state, ts)
        ts["max_tilt_deg"] = task._max_tilt
        ts["dist_at_max_m"] = task._dist_at_max
        ts["max_tilt_far_deg"] = task._max_tilt_far
        ts["min_clear_m"] = task._min_clear
        self._fill_watch(tp, ts, task)
        ts["in_position"] = plan.in_position
        ts["offset"] = plan.offset
        ts["last_decision"] = plan._last_decision
        ts["toward"] = plan._toward
        ts["margin_deg"] = plan.margin_deg
        ts["judged_fill_ml"] = plan.judged_fill_ml

    @staticmethod
    def _fill_watch(tp: Record, ts: Record, task: PourTask) -> None:
        """The collision records from the task's :class:`ObstacleWatch` after its start: each
        query's obstacle placed once in the query's own data (obstacles do not move), the
        bottle's shape, the table top; the smallest clearance and the hit so far."""
        watch = task.obstacles
        queries = watch._queries
        tp["n_obst"] = len(queries)
        for j, (obstacle, query) in enumerate(queries):
            query._place(1, obstacle.pose, query._ob)
            tp["obst_addr"][j] = query_addresses(query)
            tp["obst_centre"][j] = query._pos[1]
            tp["obst_bound"][j] = bounding_radius(query.b)
            tp["geom_off"] = query._oa
            tp["geom_bound"] = bounding_radius(query.a)
        cyl = watch._cyl
        tp["table"] = cyl is not None
        tp["table_z"] = watch._top_z
        if cyl is not None:
            tp["cyl_r"] = cyl.radius_m
            tp["cyl_bottom"] = cyl.bottom_z_m
            tp["cyl_top"] = cyl.top_z_m
        names = watch.names
        ts["min_clearance_m"] = watch.min_clearance_m
        ts["closest"] = names.index(watch.closest) if watch.closest else -1
        ts["hit"] = names.index(watch.hit) if watch.hit else -1

    def result(self, task: PourTask, tp: Record, ts: Record, ended: bool,
               end_s: float) -> tuple[tuple[bool, str] | None, dict[str, Any]]:
        LIQUID_STATE.take(ts, task.liquid.state)
        task._max_tilt = float(ts["max_tilt_deg"])
        task._dist_at_max = float(ts["dist_at_max_m"])
        task._max_tilt_far = float(ts["max_tilt_far_deg"])
        task._min_clear = float(ts["min_clear_m"])
        watch = task.obstacles
        names = watch.names
        watch.min_clearance_m = float(ts["min_clearance_m"])
        watch.closest = names[int(ts["closest"])] if int(ts["closest"]) >= 0 else ""
        watch.hit = names[int(ts["hit"])] if int(ts["hit"]) >= 0 else ""
        return (task.outcome(end_s) if ended else None), task.metrics()


POUR_COMPILED = PourCompiled()
"""The pouring task's compiled form."""
