"""The compiled per-tick arithmetic of the MuJoCo arm against the numpy formulas it computes.

The DLS step (``phast.sim.ik``), the servo reference and the servo inputs
(``phast.sim.mujoco_robot``) run as compiled loops; here each is checked against the same
mathematics written with numpy, on random states that reach every branch (joint clamping,
speed and acceleration limits, capped errors).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from phast.sim import ik
from phast.sim import mujoco_robot as mr
from phast.sim.mujoco_scene import HOME_QPOS, MAX_ACCEL_RAD_S2, MAX_SPEED_RAD_S

pytestmark = pytest.mark.mujoco


def _dls_numpy(kin: ik.ArmKinematics, q: np.ndarray, pos: np.ndarray, rot: np.ndarray,
               dt: float | None) -> tuple[np.ndarray, bool]:
    """``dq = Jwᵀ (Jw Jwᵀ + λ² I)⁻¹ e`` with joint clamping, then the speed limits (``dt``);
    also whether a joint was clamped."""
    w = np.array([1.0, 1.0, 1.0, 0.3, 0.3, 0.3])
    damp = ik.DAMPING**2 * np.eye(6)
    kin.fk(q)
    jac = np.zeros((6, 6))
    mujoco.mj_comPos(kin.model, kin.data)
    mujoco.mj_jacSite(kin.model, kin.data, jac[:3], jac[3:], kin.site)
    p, r = kin.fk(q)
    e = np.concatenate([ik._cap(pos - p, ik.MAX_POS_ERR_M),
                        ik._cap(ik.rot_error(rot, r), ik.MAX_ROT_ERR_RAD)]) * w
    jw = w[:, None] * jac
    dq = jw.T @ np.linalg.solve(jw @ jw.T + damp, e)
    qn = q + dq
    out = (qn < kin.lower) | (qn > kin.upper)
    clamped = bool(out.any())
    free = ~out
    while out.any():
        dq[out] = np.clip(qn, kin.lower, kin.upper)[out] - q[out]
        free &= ~out
        if not free.any():
            break
        j = jw[:, free]
        dq[free] = j.T @ np.linalg.solve(j @ j.T + damp, e - jw[:, ~free] @ dq[~free])
        qn = q + dq
        out = free & ((qn < kin.lower) | (qn > kin.upper))
    d = np.clip(q + dq, kin.lower, kin.upper) - q
    if dt is None:
        return d, clamped
    ratio = float(np.max(np.abs(d) / (np.array(MAX_SPEED_RAD_S) * dt)))
    if ratio > 1.0:
        d /= ratio
    return np.clip(q + d, kin.lower, kin.upper), clamped


def test_dls_step_is_the_damped_least_squares_formula() -> None:
    kin = ik.ArmKinematics()
    solver = ik.DlsIK(kin)
    rng = np.random.default_rng(1)
    clamped = limited = 0
    for i in range(600):
        q = np.clip(np.array(HOME_QPOS) + rng.normal(0.0, 0.8, 6),
                    kin.lower - 0.01, kin.upper + 0.01)
        p, r = kin.fk(q)
        pos = p + rng.normal(0.0, (0.001, 0.02, 0.2, 2.0)[i % 4], 3)
        rot = ik.quat_to_mat(ik._rotvec_quat(rng.normal(0.0, (0.001, 0.1, 0.8, 2.0)[i % 4], 3))) @ r
        dt = (0.002, 0.01, 0.2)[i % 3]
        want, was_clamped = _dls_numpy(kin, q, pos, rot, dt)
        got = solver.step(q, pos, rot, dt)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)
        want_d, _ = _dls_numpy(kin, q, pos, rot, None)
        np.testing.assert_allclose(solver.delta(q, pos, rot), want_d, rtol=0.0, atol=1e-12)
        clamped += was_clamped
        limited += bool(np.any(np.abs(want_d) > np.array(MAX_SPEED_RAD_S) * dt))
    assert clamped > 30 and limited > 100          # both branches were exercised


def test_dls_step_accepts_any_array_like_input_without_keeping_it() -> None:
    solver = ik.DlsIK()
    q = np.array(HOME_QPOS)
    p, r = solver.kin.fk(q)
    a = solver.step(q, p + 0.01, r, 0.01)
    b = solver.step(list(q), list(p + 0.01), r.T.copy().T, 0.01)   # list, strided rotation
    np.testing.assert_array_equal(a, b)
    c = solver.step(q, p, r, 0.01)
    assert not np.array_equal(a, c)                # a fresh array per call, not a buffer


def _advance_numpy(q: np.ndarray, v: np.ndarray, goal: np.ndarray, goal_vel: np.ndarray,
                   h: float) -> tuple[np.ndarray, np.ndarray]:
    amax, vmax = np.array(MAX_ACCEL_RAD_S2), np.array(MAX_SPEED_RAD_S)
    e = goal - q
    ae = np.abs(e)
    v_des = goal_vel + np.sign(e) * np.minimum(np.sqrt(2.0 * amax * ae), ae / h)
    over = float(np.max(np.abs(v_des) / vmax))
    if over > 1.0:
        v_des = v_des / over
    dv = v_des - v
    over = float(np.max(np.abs(dv) / amax)) / h
    if over > 1.0:
        dv = dv / over
    v = v + dv
    return q + v * h, v


def test_servo_reference_follows_its_formula() -> None:
    ref = mr.JointReference(np.array(MAX_SPEED_RAD_S), np.array(MAX_ACCEL_RAD_S2))
    rng = np.random.default_rng(2)
    speed_bound = accel_bound = 0
    for i in range(2000):
        q = rng.normal(0.0, 1.0, 6)
        v = rng.normal(0.0, 0.5, 6)
        goal = q + rng.normal(0.0, (1e-4, 1e-2, 0.5)[i % 3], 6)
        goal_vel = rng.normal(0.0, (0.0, 0.3, 1.0)[i % 3], 6)
        ref.reset(q)
        ref.v[:] = v
        ref.advance(goal, goal_vel, 0.002)
        want_q, want_v = _advance_numpy(q, v, goal, goal_vel, 0.002)
        np.testing.assert_allclose(ref.v, want_v, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ref.q, want_q, rtol=1e-12, atol=1e-12)
        speed_bound += bool(np.any(np.abs(want_v) >= np.array(MAX_SPEED_RAD_S) * (1 - 1e-9)))
        accel_bound += bool(np.any(np.abs(want_v - v) >= 0.002 * np.array(MAX_ACCEL_RAD_S2)
                                   * (1 - 1e-9)))
    assert speed_bound > 100 and accel_bound > 500


def test_servo_inputs_follow_their_formula(monkeypatch: pytest.MonkeyPatch) -> None:
    """Before every physics step: ``integral = clip(integral + ki h (q_ref - q), ±imax)``,
    ``ctrl = q_ref + ff v_ref + integral``, ``qfrc = fric tanh(v_ref / v_eps)``."""
    from phast.geometry import Pose
    from phast.scene import load_scene

    world = load_scene().build_world()
    robot = mr.MujocoRobot(commands="absolute")
    robot.connect(world)
    m = robot.model
    arm = robot.sm.arm_qpos
    ff = np.array(mr.SERVO_KV) / np.array(mr.SERVO_KP)
    fric = m.dof_frictionloss[robot.sm.arm_dof]
    imax = 2.0 * fric / np.array(mr.SERVO_KP)
    h = m.opt.timestep
    integral = np.zeros(6)
    checked = []
    real_step = mujoco.mj_step

    def checked_step(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        ref = robot.reference
        integral[:] = np.clip(integral + mr.SERVO_KI * h * (ref.q - data.qpos[arm]), -imax, imax)
        np.testing.assert_allclose(data.ctrl[robot.sm.arm_ctrl], ref.q + ff * ref.v + integral,
                                   rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(
            data.qfrc_applied[robot.sm.arm_dof],
            fric * np.tanh(ref.v / mr.FRICTION_FF_VEL_RAD_S), rtol=0.0, atol=1e-12)
        checked.append(float(np.max(np.abs(ref.v))))
        real_step(model, data)

    monkeypatch.setattr(mr.mujoco, "mj_step", checked_step)
    start = robot.tool_pose()
    for i in range(60):
        robot.command(Pose((start.position[0] + 0.001 * i, start.position[1],
                            start.position[2]), start.quat))
        robot.step(0.01)
    assert len(checked) == 300 and max(checked) > 0.01     # moving, with friction feed-forward
    assert math.isfinite(robot.time_s)
