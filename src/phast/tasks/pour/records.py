"""The pouring task's records: its constants (:data:`PARAMS`) and its state (:data:`STATE`),
and the layout of what the operator sees (``O_*``).

Both hold the liquid's fields (:data:`~phast.arith.liquid.LIQUID`,
:data:`~phast.arith.liquid.LIQUID_STATE`) and the collision watch's
(:data:`~phast.arith.clearance.WATCH`, :data:`~phast.arith.clearance.WATCH_STATE`), then the
task's own (the end rule's and the metrics') and the operator's plan's (its settings, what it
sees, its state). Units are SI (m, s, rad unless a name says deg) and ml.
"""

from __future__ import annotations

from phast.arith.clearance import WATCH, WATCH_STATE
from phast.arith.liquid import LIQUID, LIQUID_STATE
from phast.arith.records import F8, I8, INF, field, merged

PARAMS = merged("PourParams", LIQUID, WATCH, [
    # the end rule and the metrics
    field("target_ml"), field("cup_pos", F8, 3), field("cup_r"), field("half_h"),
    field("bottle_r"),
    field("far2"),  # (cup radius + bottle height)²: too far for the neck to reach the cup
    field("near_h2"),  # horizontal distance² within which the rim's clearance is measured
    # the operator's plan: where it sees the cup and what it measures a miss against
    field("plan_cup", F8, 3), field("miss_cup", F8, 3), field("plan_target_ml"),
    field("stance_back_m"), field("stance_up_m"), field("near_m"), field("far_m"),
    field("slow_m"), field("flow_low_ml_s"), field("flow_high_ml_s"), field("tilt_fast"),
    field("tilt_slow"), field("caution_deg"), field("margin_rate_deg_s"), field("track_deg"),
    field("lean_gain"), field("fill_error"), field("onset_error_deg"),
    field("nominal_speed"), field("nominal_rate"), field("step_rad"),
    # the onset table of the bottle it judges, and what it sees in the way
    field("onset_at", I8), field("plan_capacity_ml"),
    field("lift_margin_m"), field("lift_half_h"), field("lift_reach_m"),
    field("obstacles_at", I8), field("n_obstacles", I8),
], doc="A pouring trial's constants: the liquid's, the collision watch's, the end rule's and the "
   "metrics', the operator's plan's (its settings, with the participant's perception errors).")

STATE = merged("PourState", LIQUID_STATE, WATCH_STATE, [
    # the metrics
    field("max_tilt_deg"), field("dist_at_max_m"), field("max_tilt_far_deg"),
    field("min_rim_m", default=INF),
    # the operator's plan
    field("in_position", I8), field("offset", F8, 2), field("last_decision"),
    field("toward", F8, 3, default=0.0), field("margin_deg", default=2.0),
    field("judged_fill_ml", default=-1.0),
], doc="A pouring trial's state: the liquid, the collision watch, the metrics, the plan's own "
   "(judged_fill_ml: the fill the operator judged at its first look; negative until then).")

OBS_FIELDS = 15
"""What the operator sees, one row: the bottle's centre (3) and up axis (3), the fill level,
the volumes poured and spilled, the head over the lip, the flow, whether the stream goes
into the cup, whether it crosses the rim plane and where (2)."""
O_CENTRE, O_AXIS, O_IN_BOTTLE, O_POURED, O_SPILLED, O_HEAD, O_FLOW, O_INTO_CUP, \
    O_HAS_LANDING, O_LANDING = 0, 3, 6, 7, 8, 9, 10, 11, 12, 13
