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
and damping. ``benchmarks/mujoco_ik.py`` compares them — reaching, stopping on a joint limit,
tracking the benchmark pour trajectory, the cost of a step, the full simulation, and pours
through the runtime (``--pour``) — and prints the figures. :data:`DEFAULT_IK` is ``"dls"``: in
the full simulation it follows the trajectory more closely and pours more reliably.

Errors: position in metres, orientation as the rotation vector (radians) of target ⊖ current,
both in the world frame. ``rot_weight`` converts radians to "metres" in the least-squares sense
(only matters when the target cannot be met exactly).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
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


def _compiled(fn: Callable[..., Any], signature: str) -> Callable[..., Any]:
    """``fn`` compiled with numba for ``signature`` (once per process, cached on disk).

    The per-tick arithmetic of the arm (the DLS step here; the servo reference and servo
    inputs in :mod:`phast.sim.mujoco_robot`) is plain loops over six joints: as numpy calls
    every line of it costs about a microsecond, compiled a whole step costs about one. numba
    is imported here, when a solver or robot is built, not when the module is imported: the
    first build in a fresh checkout compiles (about 2 s), later processes load the cache.
    An explicit ``signature`` (C-contiguous float64 arrays) means nothing compiles later, in
    the middle of a run: callers pass their own buffers.
    """
    key = f"{fn.__module__}.{fn.__qualname__}:{signature}"
    kernel = _COMPILED.get(key)
    if kernel is None:
        import numba

        try:
            kernel = numba.njit(signature, cache=True, error_model="numpy")(fn)
        except RuntimeError:    # no writable cache directory: compile for this process only
            kernel = numba.njit(signature, cache=False, error_model="numpy")(fn)
        _COMPILED[key] = kernel
    return kernel


_COMPILED: dict[str, Callable[..., Any]] = {}


def _dls_kernel(q: np.ndarray, p: np.ndarray, jac: np.ndarray, pos: np.ndarray,
                rv: np.ndarray, w: np.ndarray, gain: float, damping2: float,
                lower: np.ndarray, upper: np.ndarray, max_speed: np.ndarray, dt: float,
                limit_speed: bool, out: np.ndarray) -> None:
    """One DLS step (see :class:`DlsIK`), compiled by :func:`_compiled`.

    ``p``, ``jac``: tool position and 6×6 Jacobian (linear; angular) at ``q``; ``pos``: the
    target position; ``rv``: the orientation error (rotation vector, world frame). ``out``:
    with ``limit_speed`` the new joint target (the step scaled down uniformly to
    ``max_speed · dt``), else the whole joint step; inside ``lower``/``upper`` either way.
    """
    nj = q.shape[0]
    # Task error: position and orientation, each capped (as _cap), then weighted.
    e = np.empty(6)
    for i in range(3):
        e[i] = pos[i] - p[i]
        e[3 + i] = rv[i]
    for at in (0, 3):
        limit = MAX_POS_ERR_M if at == 0 else MAX_ROT_ERR_RAD
        a = max(abs(e[at]), abs(e[at + 1]), abs(e[at + 2]))
        if not a * _SQRT3 <= limit:
            u0, u1, u2 = e[at] / a, e[at + 1] / a, e[at + 2] / a
            n = a * math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
            if n > limit:
                k = limit * a / n
                e[at], e[at + 1], e[at + 2] = u0 * k, u1 * k, u2 * k
    for i in range(6):
        e[i] *= gain * w[i]
    jw = np.empty((6, nj))
    for r in range(6):
        for j in range(nj):
            jw[r, j] = w[r] * jac[r, j]
    # dq[free] = Jfᵀ (Jf Jfᵀ + λ² I)⁻¹ e_left, Jf the free columns of Jw. First all joints
    # are free. Joint clamping: joints the step would carry past a limit are moved onto the
    # limit and frozen; the other joints are re-solved for what is left of the error.
    dq = np.zeros(nj)
    qn = np.empty(nj)
    free = np.ones(nj, dtype=np.bool_)
    out_of = np.zeros(nj, dtype=np.bool_)
    e_left = e.copy()
    a_mat = np.empty((6, 6))
    y = np.empty(6)
    for _ in range(nj + 1):
        # A = Jf Jfᵀ + λ² I (lower triangle), symmetric positive definite for λ > 0: solved
        # by its Cholesky factor A = L Lᵀ, L y' = e_left, Lᵀ y = y'.
        for r in range(6):
            for c in range(r + 1):
                acc = 0.0
                for j in range(nj):
                    if free[j]:
                        acc += jw[r, j] * jw[c, j]
                a_mat[r, c] = acc
            a_mat[r, r] += damping2
        for c in range(6):
            acc = a_mat[c, c]
            for k in range(c):
                acc -= a_mat[c, k] * a_mat[c, k]
            diag = math.sqrt(acc)
            a_mat[c, c] = diag
            for r in range(c + 1, 6):
                acc = a_mat[r, c]
                for k in range(c):
                    acc -= a_mat[r, k] * a_mat[c, k]
                a_mat[r, c] = acc / diag
        for r in range(6):
            acc = e_left[r]
            for k in range(r):
                acc -= a_mat[r, k] * y[k]
            y[r] = acc / a_mat[r, r]
        for r in range(5, -1, -1):
            acc = y[r]
            for k in range(r + 1, 6):
                acc -= a_mat[k, r] * y[k]
            y[r] = acc / a_mat[r, r]
        any_out = False
        for j in range(nj):
            if free[j]:
                acc = 0.0
                for r in range(6):
                    acc += jw[r, j] * y[r]
                dq[j] = acc
            qn[j] = q[j] + dq[j]
            out_of[j] = free[j] and (qn[j] < lower[j] or qn[j] > upper[j])
            any_out = any_out or out_of[j]
        if not any_out:
            break
        any_free = False
        for j in range(nj):
            if out_of[j]:
                dq[j] = min(max(qn[j], lower[j]), upper[j]) - q[j]
                free[j] = False
            any_free = any_free or free[j]
        if not any_free:
            break
        for r in range(6):
            acc = e[r]
            for j in range(nj):
                if not free[j]:
                    acc -= jw[r, j] * dq[j]
            e_left[r] = acc
    # The step inside the limits; for a step, scaled down uniformly to the speed limits
    # (the ratio of the fastest joint; NaN propagates as in np.max).
    ratio = 0.0
    for j in range(nj):
        dq[j] = min(max(q[j] + dq[j], lower[j]), upper[j]) - q[j]
        r_j = abs(dq[j]) / (max_speed[j] * dt) if limit_speed else 0.0
        if r_j > ratio or r_j != r_j:
            ratio = r_j
    for j in range(nj):
        if not limit_speed:
            out[j] = dq[j]
        else:
            d = dq[j] / ratio if ratio > 1.0 else dq[j]
            out[j] = min(max(q[j] + d, lower[j]), upper[j])


_V = "float64[::1]"
_DLS_SIGNATURE = (f"void({_V}, {_V}, float64[:, ::1], {_V}, {_V}, {_V}, float64, float64, "
                  f"{_V}, {_V}, {_V}, float64, boolean, {_V})")


class DlsIK:
    """Damped-least-squares servo IK with joint clamping (see the module docstring).

    Per step: MuJoCo's kinematics and Jacobian (``mj_kinematics``, ``mj_comPos``,
    ``mj_jacSite``) and orientation error (``mju_mulMatMatT``, ``mju_mat2Quat``,
    ``mju_quat2Vel``), then the least-squares step in one compiled kernel
    (:func:`_compiled`) on preallocated buffers.
    """

    name = "dls"

    def __init__(self, kin: ArmKinematics | None = None, *, damping: float = DAMPING,
                 rot_weight: float = 0.3, gain: float = 1.0,
                 max_speed: Sequence[float] = MAX_SPEED_RAD_S) -> None:
        self.kin = kin if kin is not None else ArmKinematics()
        self.damping2 = damping * damping
        self.w = np.array([1.0, 1.0, 1.0, rot_weight, rot_weight, rot_weight])
        self.gain = gain
        self.max_speed = np.ascontiguousarray(max_speed, dtype=float)
        n = len(self.kin.lower)
        self._q = np.zeros(n)
        self._pos = np.zeros(3)
        self._out = np.zeros(n)
        self._rr = np.zeros((3, 3))    # r_target · rᵀ
        self._rr9 = self._rr.reshape(9)
        self._quat = np.zeros(4)
        self._rv = np.zeros(3)
        self._kernel = _compiled(_dls_kernel, _DLS_SIGNATURE)

    def delta(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """The joint step toward the target, inside the joint limits, no speed limit."""
        return self._solve(q, pos, rot, 0.0, False)

    def step(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray, dt: float) -> np.ndarray:
        return self._solve(q, pos, rot, dt, True)

    def _solve(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray, dt: float,
               limit_speed: bool) -> np.ndarray:
        qb = self._q
        qb[:] = q
        self._pos[:] = pos
        kin = self.kin
        p, r, jac = kin.fk_jac(qb)
        # The orientation error, as rot_error computes it.
        mujoco.mju_mulMatMatT(self._rr, rot, r)
        mujoco.mju_mat2Quat(self._quat, self._rr9)
        mujoco.mju_quat2Vel(self._rv, self._quat, 1.0)
        self._kernel(qb, p, jac, self._pos, self._rv, self.w, self.gain, self.damping2,
                     kin.lower, kin.upper, self.max_speed, dt, limit_speed, self._out)
        return self._out.copy()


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
