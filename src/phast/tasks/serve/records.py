"""The serving task's records: its constants (:data:`PARAMS`) and its state (:data:`STATE`).

Both hold the liquid's fields (the carried cup as the vessel, nothing to pour into) and the
collision watch's, then the path's (the polyline's table, its length and end), the task's own
(the set-down tolerance, the metrics) and the operator's plan's. SI units, ml.
"""

from __future__ import annotations

from phast.arith.clearance import WATCH, WATCH_STATE
from phast.arith.liquid import LIQUID, LIQUID_STATE
from phast.arith.records import F8, I8, INF, field, merged

PARAMS = merged("ServeParams", LIQUID, WATCH, [
    # the path: its polyline (n points from path_at in the data), its length and its end
    field("path_at", I8), field("path_n", I8), field("path_length_m"), field("path_end", F8, 3),
    field("place_tolerance_m"),
    # the operator's plan
    field("plan_speed"), field("lookahead_m"), field("plan_slow_m"), field("lean_gain"),
    field("nominal_speed"), field("upright_cos"),
], doc="A serving trial's constants: the liquid's, the watch's, the path's, the plan's.")

STATE = merged("ServeState", LIQUID_STATE, WATCH_STATE, [
    # where the cup is on the path, and the metrics
    field("hint", I8, default=-1), field("progress"), field("place_d", default=INF),
    field("max_path_error_m"), field("max_tilt_deg"),
    # the operator's plan
    field("plan_hint", I8, default=-1),
], doc="A serving trial's state: the liquid, the watch, the progress along the path and the "
   "distance to its end, the metrics, the plan's own.")

OBS_FIELDS = 7
"""What the operator sees, one row: the cup's position (3) and up axis (3), the spill."""
O_POSITION, O_AXIS, O_SPILLED = 0, 3, 6
