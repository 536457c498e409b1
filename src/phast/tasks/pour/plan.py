"""What the simulated operator sees of pouring and what it wants (docs/design.md §8).

It sees the bottle's pose, the fill level, the stream and where it lands (:func:`perceive`,
a row of :data:`~phast.tasks.pour.records.OBS_FIELDS` numbers) and wants what :func:`decide`
says: bring the bottle beside the cup, tip it until the liquid comes, hold a moderate flow
until the cup holds the target, tip back if the stream misses.

Stance: the bottle's origin ``stance_back_m`` short of the cup's axis (on the side the bottle
comes from; half the bottle's height plus ``stance_margin_m``) and ``stance_up_m`` above the
rim, so that, tipped far enough to pour, the neck is over the near half of the opening. The
operator is *in position* within ``near_m`` of the stance (and stays so until ``far_m``);
before that it moves there (full speed until ``slow_m`` away, proportional after), lifting
the bottle's base ``lift_margin_m`` over what it sees standing in the way
(:func:`~phast.arith.assist.lift_over`). In position — or as soon as liquid comes — it tips
the bottle towards the cup: fast until ``caution_deg`` short of the tilt at which it expects
the liquid to come, slowly after; once pouring it holds the tilt ``margin_deg`` past the
onset for what is left (the onset rises as the bottle empties), widening the margin while the
flow is below ``flow_low_ml_s`` and narrowing it above ``flow_high_ml_s``. A stream that
misses the cup makes it tip back and shift the stance against the miss. When the cup holds
the target, it tips back.

The expected onset is the bottle's critical tilt (:func:`~phast.sim.liquid.pour_onset_deg`)
for the volume the operator *judges* to be in it: the fill it saw at its first look, off by
the relative ``fill_error``, less what it has seen leave (in the cup and spilled), plus its
``onset_error_deg``: people judge when a container will pour by imagining it tilted
(Schwartz & Black, "Inferences through imagined actions", J. Exp. Psychol. LMC 1999), and a
person cannot read the liquid's state, only watch the stream; ``caution_deg`` covers the
rest. A move-and-wait operator tips in steps: to ``caution_deg / 2`` short of the expected
onset, then 2° at a time.

The operator sees the cup where it is plus its perception error (``seen_offset_*_m``); the
miss of a stream is seen relative to the cup itself (where the stream lands beside it), which
people judge far better than where the cup is: against the true centre.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.assist import lift_over
from phast.arith.liquid import onset_deg
from phast.arith.tasks import intend
from phast.tasks.pour.records import (
    O_AXIS,
    O_FLOW,
    O_HAS_LANDING,
    O_HEAD,
    O_IN_BOTTLE,
    O_INTO_CUP,
    O_LANDING,
    O_POURED,
    O_SPILLED,
)

PLAN_SETTINGS: dict[str, float] = {
    "stance_up_m": 0.05, "stance_margin_m": 0.01, "near_m": 0.04, "far_m": 0.07,
    "slow_m": 0.05, "flow_low_ml_s": 40.0, "flow_high_ml_s": 100.0, "tilt_fast": 0.8,
    "tilt_slow": 0.3, "caution_deg": 8.0, "margin_deg": 2.0, "margin_rate_deg_s": 2.0,
    "track_deg": 4.0, "lean_gain": 2.0, "lift_margin_m": 0.04,
    "seen_offset_x_m": 0.0, "seen_offset_y_m": 0.0, "seen_offset_z_m": 0.0,
    "fill_error": 0.0, "onset_error_deg": 0.0,
}
"""The pouring plan's settings (a participant's, or a preset's ``plan``) and their defaults:
metres, ml/s, fractions of full deflection and degrees as named (module docstring)."""

RAD_TO_DEG = 180.0 / math.pi
DEG_TO_RAD = math.pi / 180.0


@jitable
def pour_perceive(tp: Any, ts: Any, pose: Any, ring: Any, r: int) -> None:
    """What the operator sees (module docstring), into ``ring[r]``."""
    (p0, p1, p2), (w, x, y, z) = pose
    row = ring[r]
    row[0] = p0
    row[1] = p1
    row[2] = p2
    row[O_AXIS] = 2.0 * (x * z + w * y)
    row[O_AXIS + 1] = 2.0 * (y * z - w * x)
    row[O_AXIS + 2] = 1.0 - 2.0 * (x * x + y * y)
    row[O_IN_BOTTLE] = ts.in_bottle_ml
    row[O_POURED] = ts.poured_ml
    row[O_SPILLED] = ts.spilled_ml
    row[O_HEAD] = ts.head_m
    row[O_FLOW] = ts.flow_ml_s
    row[O_INTO_CUP] = ts.into_cup
    row[O_HAS_LANDING] = ts.has_landing
    row[O_LANDING] = ts.landing[0]
    row[O_LANDING + 1] = ts.landing[1]


@jitable
def lean(a0: float, a1: float, a2: float, h0: float, h1: float,
         gain: float) -> tuple[float, float, float]:
    """The rotation (world rotation vector, rad/s) that removes the bottle's sideways lean:
    its axis ``a`` turned towards the vertical plane through the heading ``h``."""
    px, py = -h1, h0  # ẑ × toward
    side = a0 * px + a1 * py
    dx, dy, dz = a0 - side * px, a1 - side * py, a2
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n < 1e-6 or abs(side) < 1e-3:
        return (0.0, 0.0, 0.0)
    dx, dy, dz = dx / n, dy / n, dz / n
    # a × a_des has magnitude sin(lean angle) and turns a towards a_des.
    return (gain * (a1 * dz - a2 * dy), gain * (a2 * dx - a0 * dz), gain * (a0 * dy - a1 * dx))


@jitable
def tip(s: Any, vx: float, vy: float, vz: float, rate: float, le: Any, h: Any) -> None:
    """The intent to move at ``v`` and tip the bottle's top towards the heading ``h`` at
    ``rate`` (rad/s; negative tips back), correcting the lean ``le``: as a rotation about
    ``ẑ × h``, and as the assisted interface's push along ``h``."""
    intend(s, vx, vy, vz, -h[1] * rate + le[0], h[0] * rate + le[1], le[2],
           rate * h[0], rate * h[1], 0.0)


@jitable
def pour_decide(tp: Any, ts: Any, s: Any, ring: Any, r: int, now: float, data: Any) -> float:
    """The plan's decision at ``now`` on the observation ``ring[r]`` (module docstring): the
    intent into the operator's record ``s``; how long a move-and-wait operator holds it."""
    row = ring[r]
    cc = tp.plan_cup
    c0, c1, c2 = row[0], row[1], row[2]
    hx = cc[0] - c0
    hy = cc[1] - c1
    n = math.sqrt(hx * hx + hy * hy)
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
    flow = row[O_FLOW]
    flowing = flow > 0.0
    le = lean(row[O_AXIS], row[O_AXIS + 1], row[O_AXIS + 2], h[0], h[1], tp.lean_gain)
    w_full = tp.nominal_rate
    since = now - ts.last_decision
    elapsed = since if since > 0.0 else 0.0
    ts.last_decision = now
    if row[O_POURED] >= tp.plan_target_ml:
        tip(s, 0.0, 0.0, 0.0, -tp.tilt_fast * w_full, le, h)
        return 0.5
    if flowing and not row[O_INTO_CUP]:
        if row[O_HAS_LANDING]:  # move the stance against the miss, a little at a time
            mc = tp.miss_cup
            for j in range(2):
                o = ts.offset[j] - 0.02 * (row[O_LANDING + j] - mc[j])
                o = -0.05 if o < -0.05 else o
                ts.offset[j] = 0.05 if o > 0.05 else o
        tip(s, 0.0, 0.0, 0.0, -tp.tilt_slow * w_full, le, h)
        return 0.3
    if ts.judged_fill_ml < 0.0:  # the first look at the bottle
        ts.judged_fill_ml = row[O_IN_BOTTLE] * (1.0 + tp.fill_error)
    if not (ts.in_position or flowing):
        if tp.n_obstacles > 0:
            lifted, lx, ly, lz = lift_over(data, tp.obstacles_at, tp.n_obstacles, c0, c1, c2,
                                           g0, g1, g2, tp.lift_half_h, tp.lift_reach_m,
                                           tp.lift_margin_m)
            if lifted:
                ex, ey, ez = lx, ly, lz
                err = math.sqrt(ex * ex + ey * ey + ez * ez)
        q = err / tp.slow_m
        speed = tp.nominal_speed * (q if q < 1.0 else 1.0)
        k = speed / err if err > 1e-9 else 0.0
        tip(s, ex * k, ey * k, ez * k, 0.0, le, h)
        return 0.95 * err / (1e-9 if speed < 1e-9 else speed)
    a2 = row[O_AXIS + 2]
    a2 = a2 if a2 > -1.0 else -1.0
    a2 = a2 if a2 < 1.0 else 1.0
    tilt = math.acos(a2) * RAD_TO_DEG
    judged = ts.judged_fill_ml - row[O_POURED] - row[O_SPILLED]
    judged = judged if judged > 0.0 else 0.0
    onset = onset_deg(data, tp.onset_at, judged, tp.plan_capacity_ml) + tp.onset_error_deg
    if not flowing:
        to_go = onset - tilt
        if to_go > tp.caution_deg:
            rate = tp.tilt_fast * w_full
            tip(s, 0.0, 0.0, 0.0, rate, le, h)
            return (to_go - 0.5 * tp.caution_deg) * DEG_TO_RAD / rate
        rate = tp.tilt_slow * w_full
        tip(s, 0.0, 0.0, 0.0, rate, le, h)
        return tp.step_rad / rate
    # Pouring: hold the tilt a little past the onset for what is left in the bottle (it rises
    # as the bottle empties), nudging the margin by the flow seen.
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
    tip(s, 0.0, 0.0, 0.0, rate, le, h)
    return abs(error) * DEG_TO_RAD / abs(rate) if rate != 0.0 else 0.0
