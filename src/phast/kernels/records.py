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
    :class:`~phast.eval.batch.person.PersonArrays`.
:data:`STATE`
    what changes while the trial runs: the arm, the input and safety stages, the
    controller's state, the operator's intent, interface and noise filters, the loop's
    metrics.

A task adds a record of its own constants and one of its state (its compiled form,
:mod:`phast.kernels.task`). The world's objects are arrays indexed ``[trial, object]``
(poses ``(x, y, z, qw, qx, qy, qz)``, radii, keypoints in the body frame), so conditions and
SCANs name objects by index. Units are SI (m, s, rad) unless a field's name says otherwise.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba.extending import register_jitable

Record = Any
"""One row of a structured array of these dtypes, as the kernels see it (field access by
attribute); typed loosely because numpy's stubs know no fields."""

F8 = "f8"
I8 = "i8"

MAX_GOALS = 8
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

OPERATOR = np.dtype([
    ("see", I8),  # observation delay, ticks
    ("send", I8),  # uplink delay, ticks
    ("every", I8),  # ticks between decisions
    ("move_wait", I8),
    ("loop_delay_s", F8),
    # noise
    ("motor", I8), ("motor_filtered", I8), ("motor_a", F8), ("motor_c", F8),
    ("motor_scale", F8), ("motor_sigma", F8),
    ("tremor", I8),
    ("signal", I8), ("signal_noise", F8),
    ("decoder", I8), ("decoder_phi", F8), ("decoder_drive", F8), ("decoder_sigma", F8),
    ("decoding", I8), ("decoder_alpha", F8),
    ("fatigue", F8),  # growth of the hand's and the decoder's noise, per s of trial time
    ("dt", F8),  # the period the intended effort integrates over
    # input interface: modal (a mode button), hand (rotation axes in the controlled
    # object's frame), auto (the system switches the mode), six (simultaneous 6-D)
    ("modal", I8), ("hand", I8), ("auto", I8), ("six", I8),
    ("k_v", F8), ("k_w", F8), ("switch_time_s", F8), ("dominance", F8), ("min_demand", F8),
    ("switch_draws", I8),  # switches with a drawn duration and failure (then switch_time_s)
], align=True)

STATE = np.dtype([
    ("k", I8),
    ("done", I8),
    ("reason", I8),
    ("end_s", F8),
    # kinematic arm
    ("ee", F8, (7,)), ("target", F8, (7,)), ("previous", F8, (7,)),
    ("velocity", F8, (3,)), ("omega", F8, (3,)),
    # input stage
    ("u", F8, (6,)), ("u_dims", I8), ("has_u", I8), ("t_u", F8), ("accepted", I8),
    ("rejected", I8), ("stale_ticks", I8),
    # safety stage
    ("limited", I8), ("rejected_commands", I8),
    # controller
    ("current", I8), ("fired", I8),
    # operator: intent (v, tilt, lean, toward) and move-and-wait
    ("i_v", F8, (3,)), ("i_tilt", F8), ("i_lean", F8, (3,)), ("i_toward", F8, (3,)),
    ("hold_until", F8), ("wait_until", F8),
    # operator: interface and noise filters
    ("mode", I8), ("next_mode", I8), ("switch_until", F8), ("mode_switches", I8),
    ("switch_i", I8), ("switch_s", F8), ("spurious_switches", I8), ("auto_switches", I8),
    ("tv", F8, (3,)), ("rw", F8, (3,)),  # a six-axis interface's translation and rotation
    ("seen_mode", I8),  # the mode the decoder's low-pass ran in
    ("lp", F8, (3,)), ("motor_z", F8, (3,)), ("decoder_z", F8, (3,)), ("drop_next", I8),
    # operator: the participant's draws (cursors) and what it logs
    ("spurious_next", I8), ("lapse_next", I8), ("intent_effort", F8),
    # the loop's metrics
    ("held", I8), ("path_m", F8), ("effort", F8), ("last_pos", F8, (3,)),
    # shared autonomy: the goal belief (logits, probabilities, the most likely goal, the
    # period its decay was computed for and the decay), auto's locked goal (-1 none) and the
    # input the controller hands its Direct SCAN
    ("belief", F8, (MAX_GOALS,)), ("belief_p", F8, (MAX_GOALS,)), ("belief_best", I8),
    ("belief_dt", F8), ("belief_decay", F8), ("locked_goal", I8), ("assist_u", F8, (6,)),
    ("prev_active", I8), ("phase_transitions", I8),
], align=True)

SAMPLE_FIELDS = 8
"""A sample: present (0/1), dims (3 or 6), then 6 components."""

# How a trial ended (``STATE.reason``).
RUNNING, ENDED_BY_TASK, TICKS_USED_UP, FAULT = range(4)


@register_jitable
def pose_at(a: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """The pose ``((x, y, z), (w, x, y, z))`` held in the 7-vector ``a`` (an object's row, a
    record's pose field), as the arithmetic takes it."""
    return ((a[0], a[1], a[2]), (a[3], a[4], a[5], a[6]))


@register_jitable
def put_pose(a: np.ndarray, pose: tuple[tuple[float, float, float],
                                        tuple[float, float, float, float]]) -> None:
    """Write ``pose`` into the 7-vector ``a``."""
    (a[0], a[1], a[2]), (a[3], a[4], a[5], a[6]) = pose


@register_jitable
def vec_at(a: np.ndarray) -> tuple[float, float, float]:
    """The 3-vector held in ``a``."""
    return (a[0], a[1], a[2])
