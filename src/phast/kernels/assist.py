"""The shared-autonomy baselines ``blend`` and ``auto`` (:mod:`phast.baselines.blend`) as
kernels: the goal belief, the robot's stance velocity with its lift over obstacles, and each
baseline's arbitration, operation for operation as the Python.

Both controllers end in the ``Direct`` SCAN (world frame), which the policy kernel runs as a
one-phase tree (:mod:`phast.kernels.policy`); what is computed here is the input that SCAN
gets instead of the user's, into the trial's ``assist_u`` (:func:`assist_input`).

What a trial fixes is in its :data:`~phast.kernels.records.TRIAL` record: the controller's
constants ``assist[A_*]``, the candidate goals ``goal[:n_goals]`` (object indices) and, per
goal, the rows ``(x, y, horizontal radius, top z)`` (metres) of the obstacles the robot lifts
the controlled object over on its way there, ``goal_n_boxes[g]`` rows of 4 from
``data[goal_boxes[g]]``. The belief (``belief``, ``belief_p``, ``belief_best``,
``belief_dt``, ``belief_decay``) and ``auto``'s locked goal (``locked_goal``, an index into
``goal``, ``-1`` none) are in its :data:`~phast.kernels.records.STATE`. The goals' positions
are read from the world's arrays every tick, as the Python reads the objects' poses.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.kernels.mathlib import hypot
from phast.kernels.records import Record

BLEND, AUTO = 2, 3
"""Program modes (after :data:`~phast.kernels.policy.TREE` and ``MACHINE``)."""

# Columns of TRIAL.assist.
A_ALPHA_MAX, A_P0, A_CONFIDENCE, A_GATE, A_TILT_RATE, A_RATIONALITY, A_MEMORY_S, A_HEIGHT_M, \
    A_RADIUS_M = range(9)

# The constants of phast.baselines.blend (tests check that they agree).
STANCE_UP_M = 0.05
STANCE_MARGIN_M = 0.01
SLOW_M = 0.05
LIFT_MARGIN_M = 0.04


@njit(cache=True)
def belief_update(s: Record, sc: Record, obj: np.ndarray, u: np.ndarray, dt: float) -> None:
    """``GoalBelief.update``: decay the logits, add the input's pull towards each goal, the
    softmax and the most likely goal (the first of equals)."""
    if dt != s.belief_dt:
        s.belief_dt = dt
        s.belief_decay = math.exp(-dt / sc.assist[A_MEMORY_S])
    decay = s.belief_decay
    c = sc.controlled
    x0, x1, x2 = obj[c, 0], obj[c, 1], obj[c, 2]
    k = sc.assist[A_RATIONALITY] * dt
    top = -math.inf
    logits = s.belief
    n = sc.n_goals
    for i in range(n):
        g = sc.goal[i]
        gx = obj[g, 0] - x0
        gy = obj[g, 1] - x1
        gz = obj[g, 2] - x2
        d = math.sqrt(gx * gx + gy * gy + gz * gz)
        toward = (u[0] * gx + u[1] * gy + u[2] * gz) / d if d > 1e-9 else 0.0
        v = decay * logits[i] + k * toward
        logits[i] = v
        if v > top:
            top = v
    probs = s.belief_p
    total = 0.0
    for i in range(n):
        e = math.exp(logits[i] - top)
        probs[i] = e
        total += e
    best = 0
    pb = -1.0
    for i in range(n):
        p = probs[i] / total
        probs[i] = p
        if p > pb:
            best = i
            pb = p
    s.belief_best = best


@njit(cache=True)
def _lift(p0: float, p1: float, p2: float, g0: float, g1: float, g2: float, height: float,
          radius: float, data: np.ndarray, first: int,
          n_boxes: int) -> tuple[bool, float, float, float]:
    """``_lift``: whether an obstacle ahead is too high to pass, and the displacement to aim
    for instead of ``g − p``."""
    dx = g0 - p0
    dy = g1 - p1
    length = hypot(dx, dy)
    if length < 1e-6:
        return False, 0.0, 0.0, 0.0
    half = 0.5 * height
    reach = radius + 0.03
    for b in range(n_boxes):
        j = first + 4 * b
        ox = data[j]
        oy = data[j + 1]
        r = data[j + 2]
        top = data[j + 3]
        s = ((ox - p0) * dx + (oy - p1) * dy) / length
        if s < -r - reach or s > length + r:
            continue
        px = p0 + s * dx / length
        py = p1 + s * dy / length
        if hypot(ox - px, oy - py) > r + reach:
            continue
        need = top + half + LIFT_MARGIN_M
        if p2 < need - 0.005 and s - r - reach < 0.05:
            return True, 0.0, 0.0, need - p2 + 0.01
        up = need - p2
        rise = g2 - p2
        return True, dx, dy, (rise if rise > up else up)
    return False, 0.0, 0.0, 0.0


@njit(cache=True)
def stance_command(sc: Record, obj: np.ndarray, goal: int,
                    data: np.ndarray) -> tuple[float, float, float, float]:
    """``stance_velocity`` towards candidate ``goal`` (an index into ``sc.goal``): the
    normalised linear command and the distance (m) still to go to the stance."""
    c = sc.controlled
    cup = sc.goal[goal]
    p0, p1, p2 = obj[c, 0], obj[c, 1], obj[c, 2]
    c0, c1, c2 = obj[cup, 0], obj[cup, 1], obj[cup, 2]
    hx = c0 - p0
    hy = c1 - p1
    n = hypot(hx, hy)
    if n > 1e-6:
        hx = hx / n
        hy = hy / n
    else:
        hx = 1.0
        hy = 0.0
    height = sc.assist[A_HEIGHT_M]
    back = 0.5 * height + STANCE_MARGIN_M
    g0 = c0 - back * hx
    g1 = c1 - back * hy
    g2 = c2 + STANCE_UP_M
    e0 = g0 - p0
    e1 = g1 - p1
    e2 = g2 - p2
    err = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    n_boxes = sc.goal_n_boxes[goal]
    if n_boxes > 0:
        lifted, l0, l1, l2 = _lift(p0, p1, p2, g0, g1, g2, height, sc.assist[A_RADIUS_M], data,
                                   sc.goal_boxes[goal], n_boxes)
        if lifted:
            d = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
            if d < 1e-9:
                return 0.0, 0.0, 0.0, err
            q = d / SLOW_M
            f = (q if q < 1.0 else 1.0) / d
            return l0 * f, l1 * f, l2 * f, err
    if err < 1e-9:
        return 0.0, 0.0, 0.0, 0.0
    q = err / SLOW_M
    f = (q if q < 1.0 else 1.0) / err
    return e0 * f, e1 * f, e2 * f, err


@njit(cache=True)
def _blend(s: Record, sc: Record, obj: np.ndarray, data: np.ndarray, u: np.ndarray, dims: int,
           dt: float, out: np.ndarray) -> int:
    """``BlendPolicy.tick`` up to its Direct SCAN: the linear input blended with the robot's
    towards the most likely goal, by the arbitration its confidence gives."""
    belief_update(s, sc, obj, u, dt)
    for j in range(6):
        out[j] = u[j] if j < dims else 0.0
    if sc.n_goals > 0:
        best = s.belief_best
        p = s.belief_p[best]
        p0 = sc.assist[A_P0]
        q = (p - p0) / (1.0 - p0)
        q = q if q > 0.0 else 0.0
        alpha = sc.assist[A_ALPHA_MAX] * (q if q < 1.0 else 1.0)
        if alpha > 0.0:
            r0, r1, r2, _ = stance_command(sc, obj, best, data)
            b = 1.0 - alpha
            out[0] = b * u[0] + alpha * r0
            out[1] = b * u[1] + alpha * r1
            out[2] = b * u[2] + alpha * r2
    return dims


@njit(cache=True)
def _auto(s: Record, sc: Record, obj: np.ndarray, data: np.ndarray, u: np.ndarray, dims: int,
          dt: float, out: np.ndarray) -> int:
    """``AutoPolicy.tick`` up to its Direct SCAN: the user's linear input until a goal is
    locked, then the robot's towards it and the tipping the user's angular input gates."""
    if s.locked_goal < 0 and sc.n_goals > 0:
        belief_update(s, sc, obj, u, dt)
        if s.belief_p[s.belief_best] >= sc.assist[A_CONFIDENCE]:
            s.locked_goal = s.belief_best
    goal = s.locked_goal
    if goal < 0:
        out[0] = u[0]
        out[1] = u[1]
        out[2] = u[2]
        out[3] = 0.0
        out[4] = 0.0
        out[5] = 0.0
        return 6
    r0, r1, r2, err = stance_command(sc, obj, goal, data)
    w0 = 0.0
    w1 = 0.0
    if dims == 6 and err < 0.02:
        c = sc.controlled
        cup = sc.goal[goal]
        hx = obj[cup, 0] - obj[c, 0]
        hy = obj[cup, 1] - obj[c, 1]
        n = hypot(hx, hy)
        if n == 0.0:
            n = 1.0
        ax = -hy / n
        ay = hx / n
        ask = u[3] * ax + u[4] * ay
        rate = sc.assist[A_TILT_RATE]
        gate = sc.assist[A_GATE]
        k = rate if ask > gate else (-rate if ask < -gate else 0.0)
        w0 = k * ax
        w1 = k * ay
    out[0] = r0
    out[1] = r1
    out[2] = r2
    out[3] = w0
    out[4] = w1
    out[5] = 0.0
    return 6


@njit(cache=True)
def assist_input(mode: int, s: Record, sc: Record, obj: np.ndarray, data: np.ndarray,
                 u: np.ndarray, dims: int, dt: float) -> int:
    """The input ``blend`` (``mode`` :data:`BLEND`) or ``auto`` (:data:`AUTO`) hands its
    Direct SCAN for the user's ``u`` (``dims`` components), into ``s.assist_u``; returns
    its number of components."""
    if mode == BLEND:
        return _blend(s, sc, obj, data, u, dims, dt, s.assist_u)
    return _auto(s, sc, obj, data, u, dims, dt, s.assist_u)
