"""The shared-autonomy baselines ``blend`` and ``auto`` (:mod:`phast.baselines.blend`) for one
trial of a batch: what they hand their Direct SCAN instead of the user's input, computed with
the baselines' own arithmetic (:mod:`phast.arith.assist`, :mod:`phast.arith.belief`).

What a trial fixes is in its :data:`~phast.kernels.records.TRIAL` record: the controller's
constants ``assist[A_*]``, the candidate goals ``goal[:n_goals]`` (object indices) and, per
goal, the rows ``(x, y, horizontal radius, top z)`` (metres) of the obstacles the robot lifts
the controlled object over on its way there, ``goal_n_boxes[g]`` rows of 4 from
``data[goal_boxes[g]]``. The belief is the trial's first (:class:`~phast.kernels.policy.NodeArrays`);
``auto``'s locked goal (``locked_goal``, an index into ``goal``, ``-1`` none) is in its
:data:`~phast.kernels.records.STATE`. The goals'
positions are read from the world's arrays every tick, as the Python reads the objects'
poses.
"""

from __future__ import annotations

import numpy as np

from phast.arith.assist import blend_share, stance_command, tip_gate
from phast.arith.belief import belief_update
from phast.kernels.compiled import kernel
from phast.kernels.records import Record, vec_at

BLEND, AUTO = 2, 3
"""Program modes (after :data:`~phast.kernels.policy.TREE` and ``MACHINE``)."""

# Columns of TRIAL.assist.
A_ALPHA_MAX, A_P0, A_CONFIDENCE, A_GATE, A_TILT_RATE, A_RATIONALITY, A_MEMORY_S, A_HEIGHT_M, \
    A_RADIUS_M = range(9)


@kernel
def _believe(b: Record, sc: Record, obj: np.ndarray, u: np.ndarray, dt: float,
             goals: np.ndarray) -> None:
    """The belief ``b`` over the trial's candidate goals takes the input (``goals`` scratch
    space for their positions)."""
    n = sc.n_goals
    for j in range(n):
        g = sc.goal[j]
        goals[j, 0] = obj[g, 0]
        goals[j, 1] = obj[g, 1]
        goals[j, 2] = obj[g, 2]
    belief_update(b, vec_at(obj[sc.controlled]), goals, n, u, dt, sc.assist[A_RATIONALITY],
                  sc.assist[A_MEMORY_S])


@kernel
def _stance(sc: Record, obj: np.ndarray, goal: int,
            data: np.ndarray) -> tuple[float, float, float, float]:
    """The robot's command towards candidate ``goal``'s stance (``stance_velocity``)."""
    return stance_command(vec_at(obj[sc.controlled]), vec_at(obj[sc.goal[goal]]),
                          sc.assist[A_HEIGHT_M], sc.assist[A_RADIUS_M], data,
                          sc.goal_boxes[goal], sc.goal_n_boxes[goal])


@kernel
def assist_input(mode: int, s: Record, sc: Record, obj: np.ndarray, b: Record,
                 data: np.ndarray, u: np.ndarray, dims: int, dt: float, goals: np.ndarray,
                 out: np.ndarray) -> int:
    """The input ``blend`` (``mode`` :data:`BLEND`) or ``auto`` (:data:`AUTO`) hands its
    Direct SCAN for the user's ``u`` (``dims`` components), into ``out`` (6); returns its
    number of components (``BlendPolicy.tick``, ``AutoPolicy.tick``)."""
    if mode == BLEND:
        _believe(b, sc, obj, u, dt, goals)
        for j in range(6):
            out[j] = u[j] if j < dims else 0.0
        if sc.n_goals > 0:
            alpha = blend_share(b.probs[b.best], sc.assist[A_ALPHA_MAX], sc.assist[A_P0])
            if alpha > 0.0:
                r0, r1, r2, _ = _stance(sc, obj, b.best, data)
                k = 1.0 - alpha
                out[0] = k * u[0] + alpha * r0
                out[1] = k * u[1] + alpha * r1
                out[2] = k * u[2] + alpha * r2
        return dims
    if s.locked_goal < 0 and sc.n_goals > 0:
        _believe(b, sc, obj, u, dt, goals)
        if b.probs[b.best] >= sc.assist[A_CONFIDENCE]:
            s.locked_goal = b.best
    goal = s.locked_goal
    if goal < 0:
        out[0], out[1], out[2] = u[0], u[1], u[2]
        out[3] = out[4] = out[5] = 0.0
        return 6
    r0, r1, r2, err = _stance(sc, obj, goal, data)
    w0 = w1 = 0.0
    if dims == 6 and err < 0.02:
        w0, w1 = tip_gate(vec_at(obj[sc.controlled]), vec_at(obj[sc.goal[goal]]), u[3], u[4],
                          sc.assist[A_GATE], sc.assist[A_TILT_RATE])
    out[0], out[1], out[2] = r0, r1, r2
    out[3], out[4], out[5] = w0, w1, 0.0
    return 6
