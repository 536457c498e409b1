"""The per-trial records the kernels read and write (numpy structured dtypes).

A batch of N trials is a handful of arrays with one row per trial:

:data:`TRIAL`
    what the trial's scene and configuration fix: the period and tick count, the grasp, the
    limits of the kinematic arm and of the safety and input stages. One row per trial, so
    every trial may have its own scene (randomised scenes).
:data:`OPERATOR`
    the simulated operator's delays, noise and input interface (one row per trial: virtual
    participants drawn from distributions get one each); what a participant draws per trial
    (switch durations, unmeant switches, lapses) is in
    :class:`~phast.eval.batch.engine.PersonArrays`.
:data:`STATE`
    what changes while the trial runs: the arm, the input and safety stages, the
    controller's state, the operator's (:data:`phast.arith.operator.OPERATOR_STATE`), the
    loop's metrics.

A task adds a record of its own constants and one of its state (its ``PARAMS`` and
``STATE``, :mod:`phast.arith.tasks`). The world's objects are arrays indexed ``[trial, object]``
(poses ``(x, y, z, qw, qx, qy, qz)``, radii, keypoints in the body frame), so conditions and
SCANs name objects by index. Units are SI (m, s, rad) unless a field's name says otherwise.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from phast.arith.belief import MAX_GOALS as BELIEF_MAX_GOALS
from phast.arith.operator import OPERATOR as OPERATOR_RECORD
from phast.arith.operator import OPERATOR_STATE
from phast.arith.records import F8, I8, RecordType, field, merged
from phast.jit import jitable

Pose7 = tuple[float, float, float, float, float, float, float]
"""A pose as seven numbers ``(x, y, z, qw, qx, qy, qz)``, as the kernels' tables hold it."""

Record = Any
"""One row of a structured array of these dtypes, as the kernels see it (field access by
attribute); typed loosely because numpy's stubs know no fields."""

MAX_GOALS = BELIEF_MAX_GOALS
"""Candidate goals (cups) a shared-autonomy controller (``blend``, ``auto``) weighs at most."""
ASSIST_FIELDS = 9
"""Constants of a shared-autonomy controller (:mod:`phast.kernels.assist`, ``A_*``)."""

TRIAL = np.dtype([
    ("dt", F8),
    ("n_ticks", I8),
    ("time_limit_s", F8),
    ("limit_is_duration", I8),  # 1: running out of ticks is the "time limit" reason
    ("controlled", I8),  # object index of the controlled object
    ("grasped", I8),  # 1 when an object is grasped (the controlled object follows the ee)
    ("grasp", F8, (7,)),  # the grasped object's pose in the ee frame
    ("command_composed", I8),  # 1: the ee command is pose ∘ grasp⁻¹ (not the pose itself)
    ("grasp_inv", F8, (7,)),
    ("ee_start", F8, (7,)),
    # kinematic arm
    ("max_speed", F8), ("max_accel", F8), ("max_rate", F8), ("max_ang_accel", F8),
    # safety stage
    ("max_step_m", F8), ("max_half_rad", F8), ("ws_lo", F8, (3,)), ("ws_hi", F8, (3,)),
    # input stage
    ("deadband", F8), ("timeout_s", F8),
    # shared autonomy (blend, auto): the controller's constants, the candidate goals (object
    # indices) and, per goal, its obstacle boxes (offset and count of (x, y, radius, top z)
    # rows in the batch's data array)
    ("assist", F8, (ASSIST_FIELDS,)), ("n_goals", I8), ("goal", I8, (MAX_GOALS,)),
    ("goal_boxes", I8, (MAX_GOALS,)), ("goal_n_boxes", I8, (MAX_GOALS,)),
], align=True)

OPERATOR = OPERATOR_RECORD.dtype
"""The simulated operator's constants (:data:`phast.arith.operator.OPERATOR`)."""

LOOP = RecordType("Loop", [
    field("k", I8), field("done", I8), field("reason", I8), field("end_s"),
    # the kinematic arm
    field("ee", F8, 7), field("target", F8, 7), field("previous", F8, 7),
    field("velocity", F8, 3), field("omega", F8, 3),
    # the input stage
    field("u", F8, 6), field("u_dims", I8), field("has_u", I8),
    field("t_u", default=-math.inf), field("accepted", I8), field("rejected", I8),
    field("stale_ticks", I8),
    # the safety stage
    field("limited", I8), field("rejected_commands", I8),
    # the controller: a machine's state and its transitions fired, the phase of the last tick
    field("current", I8), field("fired", I8), field("prev_active", I8, default=-2),
    field("phase_transitions", I8),
    # shared autonomy: auto's locked goal (-1 none; the belief is the trial's first,
    # phast.kernels.policy.NodeArrays)
    field("locked_goal", I8, default=-1),
    # the loop's metrics
    field("held", I8), field("path_m"), field("effort"), field("last_pos", F8, 3),
])
"""What changes in the loop itself while a trial runs (its tick, how it ended), its arm,
stages and controller."""

STATE_TYPE = merged("LoopState", LOOP, OPERATOR_STATE)
"""What changes while the trial runs: the loop's (:data:`LOOP`) and the simulated operator's
(:data:`phast.arith.operator.OPERATOR_STATE`)."""
STATE = STATE_TYPE.dtype


class ProgramArrays(NamedTuple):
    """The tables the kernel reads (:mod:`phast.eval.batch.program` makes them; column names in
    :mod:`phast.kernels.policy`).

    ``cond_i`` ``[c] = (kind, object a, object b, op, slot, hint)``, ``cond_v`` ``[c]`` the
    threshold (m, deg, fraction); ``scan_i`` ``[s] = (kind, object, target, keypoint, slot,
    hint)``, ``scan_f`` ``[s]`` its numbers (speed m/s, rates rad/s, tilts rad, margins m,
    tolerances m, a cosine); ``groups`` ``[g] = (first condition, end, first SCAN, end,
    active phase, first transition, end)``; ``trans`` ``[t] = (target group, first guard,
    end)``; ``beliefs_i`` ``[b] = (output entry, candidates, candidate objects…)`` and
    ``beliefs_f`` ``[b] = (rationality 1/s, memory s)`` for each goal inference; ``user_i``
    ``[k] = (address, numbers, objects, object…)`` and ``user_f`` ``[k]`` the numbers of each
    node of a user's own (:mod:`phast.kernels.user`). ``mode`` is
    a tree or a machine (or a shared-autonomy baseline's), ``initial`` a machine's first
    state, ``frame`` the frame of the angular input (world, or the controlled object's: the
    hand-frame direct baselines). A ``slot`` indexes the trial's clearance pairs, paths or
    beliefs (:class:`~phast.kernels.policy.NodeArrays`), a ``hint`` its path search hints.
    """

    mode: int
    initial: int
    frame: int
    cond_i: np.ndarray
    cond_v: np.ndarray
    scan_i: np.ndarray
    scan_f: np.ndarray
    groups: np.ndarray
    trans: np.ndarray
    beliefs_i: np.ndarray
    beliefs_f: np.ndarray
    user_i: np.ndarray
    user_f: np.ndarray


# How a trial ended (``STATE.reason``).
RUNNING, ENDED_BY_TASK, TICKS_USED_UP, FAULT = range(4)


@jitable(inline=True)
def pose_at(a: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """The pose ``((x, y, z), (w, x, y, z))`` held in the 7-vector ``a`` (an object's row, a
    record's pose field), as the arithmetic takes it."""
    return ((a[0], a[1], a[2]), (a[3], a[4], a[5], a[6]))


@jitable(inline=True)
def put_pose(a: np.ndarray, pose: tuple[tuple[float, float, float],
                                        tuple[float, float, float, float]]) -> None:
    """Write ``pose`` into the 7-vector ``a``."""
    (a[0], a[1], a[2]), (a[3], a[4], a[5], a[6]) = pose


@jitable(inline=True)
def vec_at(a: np.ndarray) -> tuple[float, float, float]:
    """The 3-vector held in ``a``."""
    return (a[0], a[1], a[2])
