"""The per-trial records the batch kernels read and write (numpy structured dtypes).

A batch of N trials is a handful of arrays with one row per trial:

:data:`SCENE`
    what the trial's scene fixes: the period and tick count, the limits of the robot, the
    safety and input stages, the liquid's constants, the grasp, the success rule. One row
    per trial, so every trial may have its own scene (randomised scenes).
:data:`OPERATOR`
    the simulated operator's parameters: delays, noise levels, the device, the plan's
    constants (virtual participants drawn from distributions get one row each).
:data:`STATE`
    everything that changes while the trial runs: the robot, the liquid, the input stage,
    the controller's state, the operator's state and the metrics.

Besides these records the world's objects are arrays indexed ``[trial, object]`` (poses
``(x, y, z, qw, qx, qy, qz)``, radii, keypoints in the body frame), so conditions and SCANs
name objects by index. Units are SI (m, s, rad) unless a field's name says otherwise
(``_deg``, ``_ml``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

Record = Any
"""One row of a structured array of these dtypes, as the kernels see it (field access by
attribute); typed loosely because numpy's stubs know no fields."""

F8 = "f8"
I8 = "i8"

SCENE = np.dtype([
    ("dt", F8),
    ("n_ticks", I8),
    ("time_limit_s", F8),
    ("limit_is_duration", I8),  # 1: the trial runs to the time limit ("time limit" reason)
    ("target_ml", F8),
    ("max_spill_fraction", F8),
    ("controlled", I8),  # object index of the controlled (grasped) object
    ("grasped", I8),  # 1 when an object is grasped (the controlled object follows the ee)
    ("grasp", F8, (7,)),  # the grasped object's pose in the ee frame
    ("command_composed", I8),  # 1: the ee command is pose ∘ grasp⁻¹ (not the pose itself)
    ("grasp_inv", F8, (7,)),
    ("ee_start", F8, (7,)),
    # kinematic robot
    ("max_speed", F8), ("max_accel", F8), ("max_rate", F8), ("max_ang_accel", F8),
    # safety stage
    ("max_step_m", F8), ("max_half_rad", F8), ("ws_lo", F8, (3,)), ("ws_hi", F8, (3,)),
    # input stage
    ("deadband", F8), ("timeout_s", F8),
    # liquid (see phast.sim.liquid)
    ("shape", I8),  # index into the surface and onset tables
    ("bottle_h", F8), ("neck_r", F8), ("capacity_m3", F8), ("outflow_k", F8),
    ("cup_capacity_ml", F8), ("cup_rim", F8, (3,)), ("cup_r", F8), ("cup_h", F8),
    ("base_offset", F8, (3,)), ("gravity", F8),
    ("volume0_m3", F8), ("in_bottle0_ml", F8),
    # metrics
    ("far2", F8), ("near_h2", F8), ("half_h", F8), ("bottle_r", F8), ("cup_pos", F8, (3,)),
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
    # device
    ("modal", I8), ("k_v", F8), ("k_w", F8), ("switch_time_s", F8), ("dominance", F8),
    ("min_demand", F8),
    # plan (phast.inputs.operators.PouringPlan)
    ("cup_centre", F8, (3,)), ("target_ml", F8), ("stance_back_m", F8), ("stance_up_m", F8),
    ("near_m", F8), ("far_m", F8), ("slow_m", F8), ("flow_low_ml_s", F8),
    ("flow_high_ml_s", F8), ("tilt_fast", F8), ("tilt_slow", F8), ("caution_deg", F8),
    ("margin0_deg", F8), ("margin_rate_deg_s", F8), ("track_deg", F8), ("lean_gain", F8),
    ("shape", I8), ("capacity_ml", F8), ("nominal_speed", F8), ("nominal_rate", F8),
    ("step_rad", F8),  # the 2° step of a move-and-wait operator, in radians
], align=True)

STATE = np.dtype([
    ("k", I8),
    ("done", I8),
    ("reason", I8),
    # robot
    ("ee", F8, (7,)), ("target", F8, (7,)), ("previous", F8, (7,)),
    ("velocity", F8, (3,)), ("omega", F8, (3,)),
    # liquid
    ("volume_m3", F8), ("in_bottle_ml", F8), ("poured_ml", F8), ("spilled_ml", F8),
    ("left_ml", F8), ("flow_ml_s", F8), ("head_m", F8), ("tilt_deg", F8),
    ("landing", F8, (2,)), ("has_landing", I8), ("into_cup", I8),
    # input stage
    ("u", F8, (6,)), ("u_dims", I8), ("has_u", I8), ("t_u", F8), ("accepted", I8),
    ("rejected", I8), ("stale_ticks", I8),
    # safety stage
    ("limited", I8), ("rejected_commands", I8),
    # controller
    ("current", I8), ("fired", I8),
    # operator: plan
    ("in_position", I8), ("offset", F8, (2,)), ("last_decision", F8), ("toward", F8, (3,)),
    ("margin_deg", F8),
    # operator: intent (v, tilt, lean, toward) and move-and-wait
    ("i_v", F8, (3,)), ("i_tilt", F8), ("i_lean", F8, (3,)), ("i_toward", F8, (3,)),
    ("hold_until", F8), ("wait_until", F8),
    # operator: device and noise filters
    ("mode", I8), ("next_mode", I8), ("switch_until", F8), ("mode_switches", I8),
    ("lp", F8, (3,)), ("motor_z", F8, (3,)), ("decoder_z", F8, (3,)), ("drop_next", I8),
    # metrics
    ("held", I8), ("path_m", F8), ("effort", F8), ("max_tilt_deg", F8),
    ("dist_at_max_m", F8), ("max_tilt_far_deg", F8), ("min_clear_m", F8),
    ("last_pos", F8, (3,)),
], align=True)

OBS_FIELDS = 15
"""An observation: bottle centre (3), axis (3), in bottle, poured, spilled, head, flow,
into cup, has landing, landing (2)."""
SAMPLE_FIELDS = 8
"""A delayed sample: present (0/1), dims (3 or 6), then 6 components."""

# Reasons a trial ended (index into REASONS).
TARGET_REACHED, TOO_MUCH_SPILLED, AFTER_LIMIT, BOTTLE_EMPTY, TIME_LIMIT, DURATION_OVER, \
    FAULT = range(7)
REASONS = (
    "target reached",
    "target reached, but too much spilled",
    "target reached after the time limit",
    "bottle empty",
    "time limit",
    "duration over",
    "robot fault",
)
