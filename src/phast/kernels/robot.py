"""The kinematic arm (:func:`phast.arith.arm.arm_step`) for one trial of a batch: the trial's
arm state from its record, one step, the end effector and the grasped object into the
trial's object array."""

from __future__ import annotations

import numpy as np

from phast.arith.arm import arm_step
from phast.geometry import pose_compose
from phast.kernels.compiled import kernel
from phast.kernels.records import Record, pose_at, put_pose, vec_at


@kernel
def robot_step(s: Record, sc: Record, obj: np.ndarray) -> bool:
    """Advance the arm of state ``s`` by one period towards ``s.target``; ``False`` when the
    state became non-finite (the reference raises a robot fault there)."""
    t = s.target
    prev = s.previous
    streaming = False
    for j in range(7):
        if t[j] != prev[j]:
            streaming = True
        prev[j] = t[j]
    pose, v, om, finite = arm_step(pose_at(s.ee), pose_at(t), streaming, vec_at(s.velocity),
                                   vec_at(s.omega), sc.max_speed, sc.max_accel, sc.max_rate,
                                   sc.max_ang_accel, sc.dt)
    if not finite:
        return False
    vel = s.velocity
    om_ = s.omega
    for j in range(3):
        vel[j] = v[j]
        om_[j] = om[j]
    put_pose(s.ee, pose)
    place_ee(s, sc, obj)
    return True


@kernel
def place_ee(s: Record, sc: Record, obj: np.ndarray) -> None:
    """Write the end effector (object 0) and the grasped object into ``obj`` (``World.set_ee_pose``)."""
    ee = s.ee
    for j in range(7):
        obj[0, j] = ee[j]
    if sc.grasped:
        put_pose(obj[sc.controlled], pose_compose(pose_at(ee), pose_at(sc.grasp)))
