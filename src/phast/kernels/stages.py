"""The input stage and the safety stage (:mod:`phast.arith.stages`, as
:class:`~phast.runtime.input_stage.InputStage` and :class:`~phast.runtime.safety.SafetyStage`
apply it) for one trial of a batch: the trial's sample in, its counters in its state."""

from __future__ import annotations

import numpy as np

from phast.arith.stages import bound_command, components_valid, radial_deadband, stale
from phast.kernels.compiled import kernel
from phast.kernels.records import Pose7, Record, pose_at


@kernel
def input_update(s: Record, sc: Record, t: float, present: bool, dims: int,
                 values: np.ndarray, ts: float) -> bool:
    """Take the tick's sample (if ``present``: ``dims`` components at ``values[2:]``);
    ``True`` when the stage passes ``s.u`` on, ``False`` for hold (``InputStage.update``)."""
    if present:
        if (dims == 3 or dims == 6) and components_valid(values, 2, dims):
            db = sc.deadband
            u = s.u
            u[0], u[1], u[2] = radial_deadband(values[2], values[3], values[4], db)
            if dims == 6:
                u[3], u[4], u[5] = radial_deadband(values[5], values[6], values[7], db)
            s.u_dims = dims
            s.has_u = 1
            s.t_u = ts
            s.accepted += 1
        else:
            s.rejected += 1
            s.has_u = 0
    if not s.has_u:
        return False
    if stale(t, s.t_u, sc.timeout_s):
        s.stale_ticks += 1
        return False
    return True


@kernel
def safety_apply(s: Record, sc: Record, cmd: Pose7) -> Pose7:
    """The bounded command for the arm now at ``s.ee`` (``SafetyStage.apply``)."""
    pose, refused, limited = bound_command(((cmd[0], cmd[1], cmd[2]),
                                            (cmd[3], cmd[4], cmd[5], cmd[6])),
                                           pose_at(s.ee), sc.ws_lo, sc.ws_hi, sc.max_step_m,
                                           sc.max_half_rad)
    if refused:
        s.rejected_commands += 1
    elif limited:
        s.limited += 1
    (px, py, pz), (qw, qx, qy, qz) = pose
    return (px, py, pz, qw, qx, qy, qz)
