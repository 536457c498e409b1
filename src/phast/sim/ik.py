"""Inverse kinematics for the JACO arm: tool-pose targets become joint targets.

Two interchangeable solvers, both *servo* IK: each call makes one step from the current joint
target ``q`` toward the pose target, at most one control period's worth of joint motion
(joint speed limits times ``dt``), and returns the new joint target, inside the joint limits.
Called once per control tick, they track a moving target; called repeatedly (see
:func:`solve_pose`) they converge to a static one.

- :class:`DlsIK` — damped least squares on the tool-site Jacobian (``mujoco.mj_jacSite``):
  ``dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e``, uniformly scaled to the speed limits, with joint clamping: a
  joint at a limit that the step would push further is frozen and the step re-solved without it.
- :class:`MinkIK` — mink's quadratic program (a frame task; configuration and velocity limits
  as inequality constraints), solved with daqp.

Both get the same error caps, speed limits, limit margin (:data:`LIMIT_MARGIN_RAD`), weighting
and damping. ``benchmarks/mujoco_ik.py`` compares them: they reach reachable targets exactly and
stop on a joint limit in the same place without overshooting it or chattering; they track the
benchmark pour trajectory equally well (IK alone, median 0.07 mm at 100 Hz); a DLS step takes
about 40 µs, a mink step about 115 µs; in the full simulation DLS followed the trajectory more
closely (median 0.5 mm against 2 mm), and with the runtime pouring (``activities/pour.xml``,
operators ideal/joystick/bci, seeds 0-2) 8 of 9 trials succeeded with DLS, 3 of 9 with mink.
Hence :data:`DEFAULT_IK` is ``"dls"``.

Errors: position in metres, orientation as the rotation vector (radians) of target ⊖ current,
both in the world frame. ``rot_weight`` converts radians to "metres" in the least-squares sense
(only matters when the target cannot be met exactly).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np

from phast.sim.mujoco_scene import (
    ARM_JOINTS,
    LIMIT_MARGIN_RAD,
    MAX_SPEED_RAD_S,
    TOOL_SITE,
    build_ik_model,
)

DEFAULT_IK = "dls"
"""The solver :class:`~phast.sim.mujoco_robot.MujocoRobot` uses by default (see :func:`compare`)."""

MAX_POS_ERR_M = 0.05
"""Per-step cap on the position error fed to the solvers: far or absurd targets move the arm at
its speed limits instead of producing huge (or overflowing) steps."""
MAX_ROT_ERR_RAD = 0.5

DAMPING = 0.05
"""Damping λ of the least-squares step (mink: λ² on the QP's diagonal). With 0.02 the arm
oscillated around targets near the cup when driven in closed loop from its measured pose
(the weakly conditioned wrist turning fast for small corrections); 0.05 settles there. A
static target is still reached exactly: the damping only slows convergence near
singularities."""


class ArmKinematics:
    """Forward kinematics and the tool Jacobian of the arm-only model (qpos = six arm joints)."""

    def __init__(self, model: mujoco.MjModel | None = None, *,
                 limit_margin: float = LIMIT_MARGIN_RAD) -> None:
        self.model = model if model is not None else build_ik_model()
        if self.model.nq != len(ARM_JOINTS) or self.model.nv != len(ARM_JOINTS):
            raise ValueError("the IK model must have exactly the six arm joints")
        self.data = mujoco.MjData(self.model)
        self.site = self.model.site(TOOL_SITE).id
        limited = self.model.jnt_limited == 1
        self.limit_margin = limit_margin
        self.lower = np.where(limited, self.model.jnt_range[:, 0] + limit_margin, -np.inf)
        self.upper = np.where(limited, self.model.jnt_range[:, 1] - limit_margin, np.inf)
        self._jac = np.zeros((6, self.model.nv))
        # Views into the Jacobian and into MjData (whose arrays never move), made once: the
        # servo IK calls fk_jac every control tick.
        self._jacp = self._jac[:3]
        self._jacr = self._jac[3:]
        self._qpos = self.data.qpos
        self._site_pos = self.data.site_xpos[self.site]
        self._site_mat = self.data.site_xmat[self.site].reshape(3, 3)

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool position (3,) and rotation matrix (3, 3) for joint angles ``q``."""
        self._qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self._site_pos.copy(), self._site_mat.copy()

    def fk_jac(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tool position, rotation matrix and the 6×6 world-frame Jacobian (linear; angular).

        The arrays are views into internal buffers, valid until the next call.
        """
        m, d = self.model, self.data
        self._qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.site)
        return self._site_pos, self._site_mat, self._jac


def quat_to_mat(quat: Sequence[float] | np.ndarray) -> np.ndarray:
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, np.asarray(quat, dtype=float))
    return m.reshape(3, 3)


def mat_to_quat(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(mat, dtype=float).reshape(9))
    return q


def rot_error(r_target: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Rotation vector (world frame) of ``r_target · rᵀ``: the rotation still to do.

    ``mju_quat2Vel`` turns the quaternion of ``r_target · rᵀ`` into axis times angle, the
    angle taken in (-π, π] (the shorter way round).
    """
    m = np.empty((3, 3))
    mujoco.mju_mulMatMatT(m, r_target, r)
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, m.reshape(9))
    rv = np.empty(3)
    mujoco.mju_quat2Vel(rv, q, 1.0)
    return rv


def pose_error(kin: ArmKinematics, q: np.ndarray, pos: np.ndarray,
               rot: np.ndarray) -> tuple[float, float]:
    """Position error (m) and orientation error (rad) of the tool at ``q`` against a target."""
    p, r = kin.fk(q)
    return float(np.linalg.norm(pos - p)), float(np.linalg.norm(rot_error(rot, r)))


def _cap(v: np.ndarray, limit: float) -> np.ndarray:
    """``v`` shortened to length ``limit`` if longer (without overflow for huge ``v``)."""
    a = float(np.max(np.abs(v)))
    if a * _SQRT3 <= limit:
        return v
    u = v / a
    n = a * math.sqrt(float(u @ u))
    return u * (limit * a / n) if n > limit else v


_SQRT3 = math.sqrt(3.0)


class IKSolver(Protocol):
    """One servo-IK step: the next joint target toward the tool pose target."""

    name: str
    kin: ArmKinematics

    def step(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray, dt: float) -> np.ndarray:
        """New joint target from ``q`` toward position ``pos`` (3,) and rotation ``rot`` (3, 3)."""
        ...

    def delta(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """The whole joint step toward the target (joint limits kept, no speed limit)."""
        ...


class DlsIK:
    """Damped-least-squares servo IK with joint clamping (see the module docstring).

    The step is computed on preallocated buffers with MuJoCo's own small-matrix routines
    (``mju_mulMatMatT``, ``mju_cholFactor``/``mju_cholSolve``; ``J Jᵀ + λ² I`` is symmetric
    positive definite) and plain floats for the 3-vectors: each numpy call on a 6-vector
    costs about as much as the kinematics itself.
    """

    name = "dls"

    def __init__(self, kin: ArmKinematics | None = None, *, damping: float = DAMPING,
                 rot_weight: float = 0.3, gain: float = 1.0,
                 max_speed: Sequence[float] = MAX_SPEED_RAD_S) -> None:
        self.kin = kin if kin is not None else ArmKinematics()
        self.damping2 = damping * damping
        self.w = np.array([1.0, 1.0, 1.0, rot_weight, rot_weight, rot_weight])
        self.gain = gain
        self.max_speed = np.asarray(max_speed, dtype=float)
        self._damp_eye = self.damping2 * np.eye(6)
        self._gw = gain * self.w
        self._w_col = self.w[:, None]
        self._gain_pos = gain * 1.0
        self._gain_rot = gain * rot_weight
        self._inv_speed = (1.0 / self.max_speed).tolist()
        self._lower = self.kin.lower.tolist()
        self._upper = self.kin.upper.tolist()
        self._e = np.zeros(6)          # weighted, capped task error
        self._jw = np.zeros((6, 6))    # weighted Jacobian
        self._a = np.zeros((6, 6))     # J Jᵀ + λ² I, then its Cholesky factor
        self._y = np.zeros(6)
        self._dq = np.zeros(6)
        self._qn = np.zeros(6)         # q + dq inside the joint limits
        self._rr = np.zeros((3, 3))    # r_target · rᵀ
        self._rr9 = self._rr.reshape(9)
        self._quat = np.zeros(4)
        self._rv = np.zeros(3)

    def delta(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """The joint step toward the target, inside the joint limits, no speed limit."""
        return self._target(q, pos, rot) - q

    def step(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray, dt: float) -> np.ndarray:
        qn = self._target(q, pos, rot)
        # Speed limits: the whole step scaled down uniformly (ratio of the fastest joint).
        inv = self._inv_speed
        ratio = 0.0
        for a, b, k in zip(q.tolist(), qn.tolist(), inv, strict=True):
            r = abs(b - a) * k
            if r > ratio:
                ratio = r
        ratio /= dt
        if not ratio > 1.0:
            return qn.copy()
        out = qn - q
        out *= 1.0 / ratio
        out += q
        np.maximum(out, self.kin.lower, out=out)
        return np.minimum(out, self.kin.upper, out=out)

    def _target(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """``q`` plus the damped-least-squares step, inside the joint limits (internal buffer,
        valid until the next call)."""
        kin = self.kin
        p, r, jac = kin.fk_jac(q)
        # Position error, capped at MAX_POS_ERR_M (hypot does not overflow for huge errors).
        px, py, pz = p.tolist()
        tx, ty, tz = pos.tolist()
        ex, ey, ez = tx - px, ty - py, tz - pz
        n = math.hypot(ex, ey, ez)
        if n > MAX_POS_ERR_M:
            k = MAX_POS_ERR_M / n
            ex, ey, ez = ex * k, ey * k, ez * k
        # Orientation error: the rotation vector of r_target · rᵀ (see rot_error), capped.
        mujoco.mju_mulMatMatT(self._rr, rot, r)
        mujoco.mju_mat2Quat(self._quat, self._rr9)
        mujoco.mju_quat2Vel(self._rv, self._quat, 1.0)
        rx, ry, rz = self._rv.tolist()
        n = math.hypot(rx, ry, rz)
        if n > MAX_ROT_ERR_RAD:
            k = MAX_ROT_ERR_RAD / n
            rx, ry, rz = rx * k, ry * k, rz * k
        gp, gr = self._gain_pos, self._gain_rot
        e = self._e
        e[0], e[1], e[2] = ex * gp, ey * gp, ez * gp
        e[3], e[4], e[5] = rx * gr, ry * gr, rz * gr
        # dq = Jwᵀ (Jw Jwᵀ + λ² I)⁻¹ e with Jw the weighted Jacobian.
        jw, a, dq = self._jw, self._a, self._dq
        np.multiply(self._w_col, jac, out=jw)
        mujoco.mju_mulMatMatT(a, jw, jw)
        a += self._damp_eye
        mujoco.mju_cholFactor(a, 0.0)
        mujoco.mju_cholSolve(self._y, a, e)
        mujoco.mju_mulMatTVec(dq, jw, self._y)
        qn = self._qn
        np.add(q, dq, out=qn)
        lo, hi = self._lower, self._upper
        for v, a_, b_ in zip(qn.tolist(), lo, hi, strict=True):
            if v < a_ or v > b_:
                return self._clamped(q, dq, e, jw)
        return qn

    def _clamped(self, q: np.ndarray, dq: np.ndarray, e: np.ndarray,
                 jw: np.ndarray) -> np.ndarray:
        """Joint clamping: joints the step would carry past a limit are moved onto the limit
        and frozen; the other joints are re-solved for what is left of the error."""
        kin = self.kin
        dq = dq.copy()
        qn = q + dq
        out = (qn < kin.lower) | (qn > kin.upper)
        free = ~out
        for _ in range(len(q)):
            dq[out] = np.clip(qn, kin.lower, kin.upper)[out] - q[out]
            free &= ~out
            if not free.any():
                break
            j = jw[:, free]
            e_left = e - jw[:, ~free] @ dq[~free]
            dq[free] = j.T @ np.linalg.solve(j @ j.T + self._damp_eye, e_left)
            qn = q + dq
            out = free & ((qn < kin.lower) | (qn > kin.upper))
            if not out.any():
                break
        np.clip(q + dq, kin.lower, kin.upper, out=self._qn)
        return self._qn


class MinkIK:
    """mink servo IK: a FrameTask on the tool site under configuration and velocity limits."""

    name = "mink"

    def __init__(self, kin: ArmKinematics | None = None, *, damping: float = DAMPING**2,
                 rot_weight: float = 0.3, max_speed: Sequence[float] = MAX_SPEED_RAD_S,
                 solver: str = "daqp") -> None:
        import mink  # imported here: only this solver needs it

        self._mink = mink
        self.kin = kin if kin is not None else ArmKinematics()
        model = self.kin.model
        self.config = mink.Configuration(model)
        self.task = mink.FrameTask(TOOL_SITE, "site", position_cost=1.0,
                                   orientation_cost=rot_weight, lm_damping=0.0)
        speeds = dict(zip(ARM_JOINTS, map(float, max_speed), strict=True))
        self.limits = [
            mink.ConfigurationLimit(model, min_distance_from_limits=self.kin.limit_margin),
            mink.VelocityLimit(model, speeds),
        ]
        self.damping = damping
        self.solver = solver

    def delta(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """The joint step toward the target, inside the joint limits, no speed limit."""
        return self._solve(q, pos, rot, 1.0, self.limits[:1]) - q

    def step(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray, dt: float) -> np.ndarray:
        return self._solve(q, pos, rot, dt, self.limits)

    def _solve(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray, dt: float,
               limits: list[Any]) -> np.ndarray:
        mink = self._mink
        kin = self.kin
        # Cap the error like the DLS solver does, so both see the same (bounded) problem.
        p, r = kin.fk(q)
        dp = _cap(pos - p, MAX_POS_ERR_M)
        dr = _cap(rot_error(rot, r), MAX_ROT_ERR_RAD)
        tgt_rot = quat_to_mat(_rotvec_quat(dr)) @ r
        target = mink.SE3.from_rotation_and_translation(
            mink.SO3(mat_to_quat(tgt_rot)), p + dp)
        self.task.set_target(target)
        self.config.update(np.asarray(q, dtype=float))
        try:
            vel = mink.solve_ik(self.config, [self.task], dt, self.solver,
                                damping=self.damping, limits=limits)
        except mink.NoSolutionFound:
            return np.asarray(q, dtype=float).copy()
        self.config.integrate_inplace(vel, dt)
        return np.clip(self.config.q.copy(), kin.lower, kin.upper)


def _rotvec_quat(rv: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    angle = float(np.linalg.norm(rv))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    mujoco.mju_axisAngle2Quat(q, rv / angle, angle)
    return q


def make_ik(name: str, kin: ArmKinematics | None = None) -> IKSolver:
    """``"dls"`` or ``"mink"``."""
    if name == "dls":
        return DlsIK(kin)
    if name == "mink":
        return MinkIK(kin)
    raise ValueError(f"unknown IK solver {name!r} (choose 'dls' or 'mink')")


def solve_pose(solver: IKSolver, q0: np.ndarray, pos: np.ndarray, rot: np.ndarray, *,
               iterations: int = 400, dt: float = 0.05, tol_m: float = 1e-5,
               tol_rad: float = 1e-4) -> tuple[np.ndarray, float, float]:
    """Iterate ``solver`` from ``q0`` to a static target; returns ``q`` and its errors."""
    q = np.asarray(q0, dtype=float).copy()
    ep, er = pose_error(solver.kin, q, pos, rot)
    for _ in range(iterations):
        if ep < tol_m and er < tol_rad:
            break
        q = solver.step(q, pos, rot, dt)
        ep, er = pose_error(solver.kin, q, pos, rot)
    return q, ep, er


# --- comparison ----------------------------------------------------------------------------


@dataclass
class IKStats:
    """Figures of one solver on one scenario."""

    solver: str
    scenario: str
    steps: int
    ms_per_step: float
    final_pos_err_mm: float
    final_rot_err_deg: float
    max_tracking_pos_err_mm: float   # while the target moves (servo lag included)
    max_limit_violation_rad: float   # how far any joint target went past a limit (0 = none)
    min_limit_margin_rad: float      # closest any joint target came to a limit
    chatter_rad: float               # joint-target motion over the last 50 steps at rest

    def as_dict(self) -> dict[str, float | int | str]:
        return dict(self.__dict__)


def run_scenario(solver: IKSolver, q0: np.ndarray,
                 targets: Sequence[tuple[np.ndarray, np.ndarray]], dt: float,
                 scenario: str, settle_steps: int = 100) -> IKStats:
    """Feed ``targets`` (one per step), then hold the last for ``settle_steps``."""
    kin = solver.kin
    q = np.asarray(q0, dtype=float).copy()
    times: list[float] = []
    max_track = 0.0
    viol = 0.0
    margin = np.inf
    limited = np.isfinite(kin.lower)
    seq = list(targets) + [targets[-1]] * settle_steps
    tail: list[np.ndarray] = []
    for i, (pos, rot) in enumerate(seq):
        t0 = time.perf_counter()
        q = solver.step(q, pos, rot, dt)
        times.append(time.perf_counter() - t0)
        if i < len(targets):
            max_track = max(max_track, pose_error(kin, q, pos, rot)[0])
        viol = max(viol, float(np.max(np.maximum(kin.lower - q, q - kin.upper)[limited])))
        margin = min(margin, float(np.min(np.minimum(q - kin.lower, kin.upper - q)[limited])))
        if i >= len(seq) - 50:
            tail.append(q.copy())
    ep, er = pose_error(kin, q, *seq[-1])
    chatter = float(np.max(np.ptp(np.array(tail), axis=0))) if tail else 0.0
    return IKStats(solver.name, scenario, len(seq), 1e3 * float(np.median(times)),
                   1e3 * ep, float(np.degrees(er)), 1e3 * max_track, max(viol, 0.0),
                   margin, chatter)
