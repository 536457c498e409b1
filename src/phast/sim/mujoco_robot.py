"""The JACO arm in MuJoCo as a :class:`~phast.robots.Simulation`.

Per tick the runtime calls :meth:`MujocoRobot.command` with an end-effector (tool) pose and
:meth:`MujocoRobot.step` with the tick period ``dt``. ``step``:

1. makes one servo-IK step (:mod:`phast.sim.ik`, DLS by default) toward the commanded tool
   pose — joint speed limits and joint limits respected — from the IK's previous joint target,
   held within :data:`IK_LEAD_RAD` of the servo reference so the IK never runs away from the
   arm;
2. advances the physics by ``dt`` in steps of the model timestep (2 ms). The servo reference
   (:class:`JointReference`) follows the IK target within the joint speed *and acceleration*
   limits (what the peak torques can do against the rotor inertia); the position servos track
   it with velocity feed-forward, friction feed-forward (the model's joint friction), a small
   integral term (:data:`SERVO_KI`) against the friction's steady error, and gravity
   compensation (the links and the payload are gravity-compensated bodies);
3. checks the simulation (MuJoCo's bad-qpos/qvel/qacc warnings, non-finite state) and raises
   :class:`~phast.robots.RobotFault` with the reason if it cannot go on;
4. writes the measured pose into the world: the bottle's pose is the simulated bottle body's
   pose, and the end-effector pose written is the one that carries the bottle there through the
   world's grasp offset (``world.set_ee_pose``), so ``world.pose_of("bottle")`` *is* the
   simulated bottle frame. (The physical tool site differs from it only by the weld's elastic
   error, :meth:`MujocoRobot.weld_error`, well under a millimetre.)

Tracking is measured by ``benchmarks/mujoco_ik.py``. Where a path crosses the region the
hand-forward grasp cannot reach (close to the base around y = 0, joint 3 at its limit) or passes
near a wrist singularity, the arm leaves the straight line by a few centimetres.

How a command is read (:data:`COMMAND_MODES`): by default as a step from the pose the robot
last reported to the world (what the runtime sends), applied to the robot's own target — so the
arm's tracking error does not feed back into the next command; ``commands="absolute"`` for
callers with targets of their own. Read as absolute targets, the runtime's commands would take
over the arm's small tracking error every tick: the bottle tilts while translating and sinks and
drifts while tipping.

Where the arm cannot keep up — the wrist near its singularity (joint 5 near pi) needs its full
speed for the tree's 0.1 m/s, around the approach's end and while tipping — the servo reference
scales the whole joint velocity (and its change) down together, never one joint alone
(:class:`JointReference`): the tool falls behind *along* its path, and what the 5 mm / 2 degree
leash discards is that lag, so the arm only moves slower than commanded. Limited joint by joint,
the tool would leave the path sideways (the wrist turning on while the elbow has stopped) and
the leash would keep every such deviation. Where the approach stops and the tipping starts, the
arm brakes the wrist from its speed limit and overshoots by a centimetre or two.

A static target (the same pose commanded again) is approached on the braking curve of the
servo reference, without overshoot; a moving one is followed with velocity feed-forward.

Commands that are not finite, have a degenerate quaternion or lie absurdly far away are not
passed on: the robot keeps its previous target (holds) and counts them in
``rejected_commands``. Nothing non-finite reaches MuJoCo.

The liquid model (``phast.sim.liquid``) reads the bottle pose from the world, which is the
simulated bottle; :meth:`MujocoRobot.bottle_pose` gives it directly as well.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import mujoco
import numpy as np

from phast.geometry import Pose, pose_compose, pose_inverse
from phast.robots.base import Marker, RobotFault, RobotState
from phast.scene import Scene, load_scene
from phast.sim.ik import (
    DEFAULT_IK,
    ArmKinematics,
    DlsIK,
    IKSolver,
    _compiled,
    _rotvec_quat,
    make_ik,
    mat_to_quat,
    quat_to_mat,
    rot_error,
    solve_pose,
)
from phast.sim.mujoco_scene import (
    ARM_JOINTS,
    HOME_QPOS,
    MAX_ACCEL_RAD_S2,
    MAX_SPEED_RAD_S,
    SERVO_KP,
    SERVO_KV,
    SceneModel,
    build_scene_model,
)
from phast.world import World

MAX_COMMAND_RADIUS_M = 10.0
"""Commands farther than this from the arm's base are rejected as nonsense (the arm reaches
about 0.9 m)."""

SERVO_KI = 10.0
"""Integral gain of the joint servos, 1/s: removes the steady error that Coulomb friction
leaves (1-2 N m against kp), which would otherwise swallow small per-tick steps."""
FRICTION_FF_VEL_RAD_S = 0.01
"""Friction feed-forward ``f tanh(v_ref / this)``: full compensation above about this speed."""

COMMAND_MODES = ("from_reported", "absolute")
"""How :meth:`MujocoRobot.command` reads a pose.

``"from_reported"`` (default): the pose says where the caller wants the tool *relative to the
pose the robot last wrote into the world*; the motion from that reported pose to the command is
applied to the robot's current target. That is the reading the runtime needs: it composes every
command as a small step from the pose in the world (SCANs start from the controlled object's
current pose, the safety stage bounds the step from it), and with absolute targets the arm's
small tracking error (a tenth of a millimetre while the wrist turns) would be taken over into
every next command and accumulate — a bottle tipped about its centre sinks and drifts by
centimetres and spills. A hold (the reported pose sent back) keeps the current target. The
target stays within :data:`FROM_REPORTED_TOL_M` and :data:`FROM_REPORTED_TOL_RAD` of the
reported pose.

``"absolute"``: the pose is the target. For callers that send targets of their own (scripted
paths, a far goal sent repeatedly) — in ``from_reported`` such a goal would be applied again
every tick until the arm got there."""
FROM_REPORTED_TOL_M = 0.005
FROM_REPORTED_TOL_RAD = math.radians(2.0)

IK_LEAD_RAD = 0.01
"""How far (per joint) the IK's joint target may be ahead of the servo reference when the next
IK step starts from it."""

START_TOL_M = 1e-3
START_TOL_RAD = math.radians(0.5)

_FAULT_WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQPOS: "bad qpos (position became NaN or huge)",
    mujoco.mjtWarning.mjWARN_BADQVEL: "bad qvel (velocity became NaN or huge)",
    mujoco.mjtWarning.mjWARN_BADQACC: "bad qacc (acceleration became NaN or huge)",
    mujoco.mjtWarning.mjWARN_BADCTRL: "bad ctrl (non-finite actuator control)",
}


def _pose_of(pos: np.ndarray, quat: np.ndarray) -> Pose:
    x, y, z = pos.tolist()
    qw, qx, qy, qz = quat.tolist()
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    return Pose((x, y, z), (qw / n, qx / n, qy / n, qz / n))


def _reference_kernel(q: np.ndarray, v: np.ndarray, base: np.ndarray, dq: np.ndarray,
                      frac: float, goal_vel: np.ndarray, h: float, two_amax: np.ndarray,
                      inv_vmax: np.ndarray, inv_amax: np.ndarray, scratch: np.ndarray) -> None:
    """:meth:`JointReference.advance` toward the goal ``base + frac · dq`` (compiled)."""
    n = q.shape[0]
    over = 0.0
    for j in range(n):
        e = base[j] + frac * dq[j] - q[j]
        ae = abs(e)
        close = min(math.sqrt(two_amax[j] * ae), ae / h)
        sign = 1.0 if e > 0.0 else (-1.0 if e < 0.0 else e)
        v_des = goal_vel[j] + sign * close
        scratch[j] = v_des
        o = abs(v_des) * inv_vmax[j]
        if o > over or o != o:
            over = o
    # Both limits scale the whole joint vector (never clip joints one by one), so the
    # reference keeps the direction the IK chose in joint space and the tool its direction in
    # Cartesian space: where a limit binds, the tool falls behind along its path instead of
    # leaving it.
    over_a = 0.0
    for j in range(n):
        v_des = scratch[j] * (1.0 / over) if over > 1.0 else scratch[j]
        dv = v_des - v[j]
        scratch[j] = dv
        o = abs(dv) * inv_amax[j]
        if o > over_a or o != o:
            over_a = o
    over_a /= h
    for j in range(n):
        dv = scratch[j] * (1.0 / over_a) if over_a > 1.0 else scratch[j]
        v[j] += dv
        q[j] += v[j] * h


def _servo_kernel(ref_q: np.ndarray, ref_v: np.ndarray, qpos: np.ndarray, integral: np.ndarray,
                  ki_h: float, imax: np.ndarray, ff: np.ndarray, fric: np.ndarray,
                  fric_v: float, ctrl: np.ndarray, qfrc: np.ndarray) -> None:
    """The servo inputs for one physics step (compiled; see :meth:`MujocoRobot.step`)."""
    for j in range(ref_q.shape[0]):
        i = integral[j] + ki_h * (ref_q[j] - qpos[j])
        integral[j] = min(max(i, -imax[j]), imax[j])
        ctrl[j] = ref_q[j] + ff[j] * ref_v[j] + integral[j]
        qfrc[j] = fric[j] * math.tanh(ref_v[j] / fric_v)


def _lead_kernel(q_des: np.ndarray, ref_q: np.ndarray, lead: float, lower: np.ndarray,
                 upper: np.ndarray, out: np.ndarray) -> None:
    """``out = clip(ref_q + clip(q_des - ref_q, -lead, lead), lower, upper)`` (compiled)."""
    for j in range(q_des.shape[0]):
        d = min(max(q_des[j] - ref_q[j], -lead), lead)
        out[j] = min(max(ref_q[j] + d, lower[j]), upper[j])


_V = "float64[::1]"
_REFERENCE_SIGNATURE = (f"void({_V}, {_V}, {_V}, {_V}, float64, {_V}, float64, {_V}, {_V}, "
                        f"{_V}, {_V})")
_SERVO_SIGNATURE = f"void({_V}, {_V}, {_V}, {_V}, float64, {_V}, {_V}, {_V}, float64, {_V}, {_V})"
_LEAD_SIGNATURE = f"void({_V}, {_V}, float64, {_V}, {_V}, {_V})"


class JointReference:
    """The servo reference: follows the IK's joint target within speed and acceleration limits.

    The IK moves its joint target at up to the joint speed limits but may change speed at once;
    the arm cannot (the peak torques against the rotor inertia). This second-order filter turns
    the target into a reference the servos can actually follow: it tracks the target's motion
    (velocity feed-forward), closes the remaining gap on a braking curve ``v = sqrt(2 a |e|)``
    and changes velocity by at most ``a h`` per physics step of ``h`` seconds. Both limits
    scale the joint vector as a whole, so the reference stays on the joint-space (and so the
    tool's Cartesian) path of the IK and only falls behind on it.
    """

    def __init__(self, max_speed: np.ndarray, max_accel: np.ndarray) -> None:
        self.vmax = np.asarray(max_speed, dtype=float)
        self.amax = np.asarray(max_accel, dtype=float)
        self._inv_vmax = 1.0 / self.vmax
        self._inv_amax = 1.0 / self.amax
        self._two_amax = 2.0 * self.amax
        self.q = np.zeros(len(self.vmax))
        self.v = np.zeros(len(self.vmax))
        self._scratch = np.zeros(len(self.vmax))
        self._no_motion = np.zeros(len(self.vmax))
        self._kernel = _compiled(_reference_kernel, _REFERENCE_SIGNATURE)

    def reset(self, q: np.ndarray) -> None:
        self.q = np.array(q, dtype=float)
        self.v = np.zeros_like(self.q)

    def advance(self, goal: np.ndarray, goal_vel: np.ndarray, h: float) -> None:
        """One physics step of ``h`` seconds toward ``goal`` moving at ``goal_vel``.

        ``e = goal - q``; ``v_des = goal_vel + sign(e) min(sqrt(2 a |e|), |e| / h)``, scaled
        down uniformly to the speed limits; ``dv = v_des - v``, scaled down uniformly to
        ``a h``; ``v += dv``, ``q += v h``.
        """
        self.advance_along(np.ascontiguousarray(goal, dtype=float), self._no_motion, 0.0,
                           np.ascontiguousarray(goal_vel, dtype=float), h)

    def advance_along(self, base: np.ndarray, dq: np.ndarray, frac: float,
                      goal_vel: np.ndarray, h: float) -> None:
        """:meth:`advance` toward the goal ``base + frac · dq`` (contiguous float arrays)."""
        self._kernel(self.q, self.v, base, dq, frac, goal_vel, h, self._two_amax,
                     self._inv_vmax, self._inv_amax, self._scratch)


class MujocoRobot:
    """The Kinova JACO with its hand, holding the bottle, at the scene's table (see module doc).

    ``scene`` gives table, cup and bottle (default: the packaged default scene); ``ik`` picks
    the solver (``"dls"`` or ``"mink"``).
    """

    name = "mujoco"
    joint_names: tuple[str, ...] = ARM_JOINTS
    """The arm's joints, base to wrist (:meth:`joint_positions`' order)."""

    def __init__(self, scene: Scene | None = None, *, ik: str = DEFAULT_IK,
                 commands: str = "from_reported") -> None:
        if commands not in COMMAND_MODES:
            raise ValueError(f"commands must be one of {', '.join(COMMAND_MODES)}, got {commands!r}")
        self.commands = commands
        self.scene = scene if scene is not None else load_scene()
        self.sm: SceneModel = build_scene_model(self.scene)
        self.model = self.sm.model
        self.data = mujoco.MjData(self.model)
        self.kin = ArmKinematics()
        self.ik: IKSolver = make_ik(ik, self.kin)
        self._start_ik = DlsIK(self.kin)
        self._ff = np.array(SERVO_KV) / np.array(SERVO_KP)   # velocity feed-forward
        self._q_des = np.array(HOME_QPOS, dtype=float)
        self.reference = JointReference(np.array(MAX_SPEED_RAD_S), np.array(MAX_ACCEL_RAD_S2))
        self._tgt_pos = np.zeros(3)
        self._tgt_rot = np.eye(3)
        self._offset: Pose | None = None
        self._world: World | None = None
        self._t_goal = 0.0
        self._warn_idx = np.array([int(w) for w in _FAULT_WARNINGS])
        self._warn0 = np.zeros(len(_FAULT_WARNINGS), dtype=int)
        w0 = int(self._warn_idx[0])
        if not np.array_equal(self._warn_idx, np.arange(w0, w0 + len(self._warn_idx))):
            raise RuntimeError("the fault warnings are expected to be consecutive")
        # Views into MjData (its arrays never move), made once for the per-tick code.
        d = self.data
        self._warn_now = d.warning.number[w0:w0 + len(self._warn_idx)]
        self._warn0_list = self._warn0.tolist()
        a = self.sm.arm_ctrl
        self._ctrl = slice(int(a[0]), int(a[0]) + len(a))
        self._dofs = slice(int(self.sm.arm_dof[0]), int(self.sm.arm_dof[0]) + 6)
        self._fric = self.model.dof_frictionloss[self.sm.arm_dof].copy()
        self._fric_v = FRICTION_FF_VEL_RAD_S
        self._ki = SERVO_KI
        self._imax = 2.0 * self._fric / np.array(SERVO_KP)
        self._integral = np.zeros(6)
        if not np.array_equal(a, np.arange(a[0], a[0] + len(a))):
            raise RuntimeError("arm actuators are expected to be consecutive")
        qa = self.sm.arm_qpos
        if not np.array_equal(qa, np.arange(qa[0], qa[0] + 6)):
            raise RuntimeError("arm joint positions are expected to be consecutive")
        self._ctrl_arm = d.ctrl[self._ctrl]
        self._qfrc_arm = d.qfrc_applied[self._dofs]
        self._qpos_arm = d.qpos[int(qa[0]):int(qa[0]) + 6]
        self._bottle_pos = d.xpos[self.sm.bottle_body]
        self._bottle_quat = d.xquat[self.sm.bottle_body]
        self._q0 = np.zeros(6)
        self._dq = np.zeros(6)
        self._v_goal = np.zeros(6)
        self._zeros = np.zeros(6)
        self._servo = _compiled(_servo_kernel, _SERVO_SIGNATURE)
        self._lead = _compiled(_lead_kernel, _LEAD_SIGNATURE)
        self._offset_inv: Pose | None = None
        self._fault: str | None = None
        self._renderer: Any = None
        self._renderer_key: tuple[object, ...] = ()
        self._rep_pose: Pose | None = None
        self._goal_key: tuple[list[float], list[list[float]]] | None = None
        self.rejected_commands = 0
        self.steps = 0

    # --- Robot protocol ------------------------------------------------------------------
    def connect(self, world: World) -> None:
        """Put the arm at the world's end-effector pose, the grasped bottle in the hand."""
        m, d, sm = self.model, self.data, self.sm
        ee = world.ee_pose
        pos, rot = self._validate(ee)
        if pos is None or rot is None:
            raise RobotFault(f"start end-effector pose is not a valid pose: {ee}")
        q, ep, er = solve_pose(self._start_ik, np.array(HOME_QPOS), pos, rot, iterations=800,
                               dt=0.2)
        if ep > START_TOL_M or er > START_TOL_RAD:
            raise RobotFault(
                f"the JACO arm cannot reach the start pose {ee.position} (closest: "
                f"{1e3 * ep:.1f} mm, {math.degrees(er):.1f} deg away)"
            )
        mujoco.mj_resetData(m, d)
        d.qpos[sm.arm_qpos] = q
        d.ctrl[sm.arm_ctrl] = q
        d.qpos[sm.finger_qpos] = sm.finger_angle
        d.ctrl[sm.finger_ctrl] = sm.finger_angle
        self._world = world
        self._offset = None
        self._offset_inv = None
        if world.grasped is not None:
            self._offset = world.grasp_offset
            self._offset_inv = pose_inverse(self._offset)
            self._attach(q)
        else:
            d.eq_active[sm.grasp_weld] = 0
            if world.has("bottle"):
                self._place_bottle(world.pose_of("bottle"))
        mujoco.mj_forward(m, d)
        self._q_des = q.copy()
        self._goal_key = None
        self.reference.reset(q)
        self._integral[:] = 0.0
        self._tgt_pos, self._tgt_rot = pos, rot
        self._t_goal = d.time
        self._warn0 = self._warnings()
        self._warn0_list = self._warn0.tolist()
        self._fault = None
        self.rejected_commands = 0
        self.steps = 0
        self._write_world()

    def command(self, ee_pose: Pose) -> None:
        """New tool-pose target; an invalid pose is rejected (counted) and the target kept.

        With ``commands="from_reported"`` the command is read as a motion from the pose last
        written into the world and that motion is applied to the current target (see
        :data:`COMMAND_MODES`).
        """
        pos, rot = self._validate(ee_pose)
        if pos is None or rot is None:
            self.rejected_commands += 1
            return
        if self.commands == "from_reported" and self._rep_pose is not None:
            pos, rot = self._from_reported(pos, rot)
        self._tgt_pos, self._tgt_rot = pos, rot

    def _from_reported(self, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply the motion (reported pose → command) to the target; keep the target within
        :data:`FROM_REPORTED_TOL_M` / ``_RAD`` of the reported pose."""
        rep = self._rep_pose
        assert rep is not None
        rep_pos, rep_rot = np.array(rep.position), quat_to_mat(rep.quat)
        new_pos = self._tgt_pos + (pos - rep_pos)
        new_rot = (rot @ rep_rot.T) @ self._tgt_rot
        off = new_pos - rep_pos
        n = math.sqrt(float(off @ off))
        if n > FROM_REPORTED_TOL_M:
            new_pos = rep_pos + off * (FROM_REPORTED_TOL_M / n)
        rv = rot_error(new_rot, rep_rot)
        a = math.sqrt(float(rv @ rv))
        if a > FROM_REPORTED_TOL_RAD:
            new_rot = quat_to_mat(_rotvec_quat(rv * (FROM_REPORTED_TOL_RAD / a))) @ rep_rot
        return new_pos, new_rot

    def step(self, dt: float) -> None:
        """Advance by ``dt`` seconds (several physics steps) and update the world."""
        if self._fault is not None:
            raise RobotFault(self._fault)
        if self._world is None:
            raise RobotFault("MujocoRobot.step() before connect(world)")
        if not (math.isfinite(dt) and dt > 0.0):
            raise RobotFault(f"step period must be a positive number of seconds, got {dt!r}")
        m, d = self.model, self.data
        # The IK steps from its previous target, but never from farther than IK_LEAD_RAD ahead
        # of the servo reference (which the arm follows within a few mrad): where the
        # acceleration limits hold the reference back, the IK does not run away from the arm.
        ref = self.reference
        kin = self.kin
        q0 = self._q0
        self._lead(self._q_des, ref.q, IK_LEAD_RAD, kin.lower, kin.upper, q0)
        # Whether the target moved since the last step, compared by value.
        key = (self._tgt_pos.tolist(), self._tgt_rot.tolist())
        moving = key != self._goal_key
        self._goal_key = key
        if moving:
            # A target stepped along by the caller: one speed-limited IK step, followed by the
            # reference with its velocity fed forward.
            q1 = self.ik.step(q0, self._tgt_pos, self._tgt_rot, dt)
            dq, v_goal = self._dq, self._v_goal
            np.subtract(q1, q0, out=dq)
            np.divide(dq, dt, out=v_goal)
        else:
            # A target at rest: the whole IK step is the goal, approached on the braking curve
            # (no overshoot, no ringing).
            q1 = q0 + self.ik.delta(q0, self._tgt_pos, self._tgt_rot)
            dq = v_goal = self._zeros
        if not all(map(math.isfinite, q1.tolist())):
            # Never happens with finite targets; kept as the last line before MuJoCo.
            q1 = q0.copy()
            dq = v_goal = self._zeros
        self._t_goal += dt
        h = m.opt.timestep
        n = max(1, round((self._t_goal - d.time) / h))
        base = q0 if moving else q1
        servo, ki_h = self._servo, self._ki * h
        # MuJoCo computes the servo forces from the state at the start of a step, so each step
        # uses the reference for that instant and advances it afterwards (toward the goal
        # moving from q0 to q1 over the tick: q0 + (k / n) (q1 - q0)). The servo inputs:
        #   integral = clip(integral + ki h (q_ref - q), -imax, imax)
        #   ctrl = q_ref + ff v_ref + integral,  qfrc = fric tanh(v_ref / v_eps)
        for k in range(1, n + 1):
            servo(ref.q, ref.v, self._qpos_arm, self._integral, ki_h, self._imax, self._ff,
                  self._fric, self._fric_v, self._ctrl_arm, self._qfrc_arm)
            mujoco.mj_step(m, d)
            ref.advance_along(base, dq, k / n, v_goal, h)
        self._q_des = q1
        self.steps += 1
        self._check()
        self._write_world()

    def state(self) -> RobotState:
        """Simulated time and the end-effector pose last written into the world."""
        world = self._world
        ee = world.ee_pose if world is not None else self.tool_pose()
        return RobotState(float(self.data.time), ee)

    def hold(self) -> None:
        """Make the pose last reported to the world the target."""
        rep = self._rep_pose
        if rep is not None:
            self._tgt_pos, self._tgt_rot = np.array(rep.position), quat_to_mat(rep.quat)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- state ---------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time since :meth:`connect`, seconds."""
        return float(self.data.time)

    def tool_pose(self) -> Pose:
        """The measured pose of the tool site (world frame)."""
        d, s = self.data, self.sm.tool_site
        return _pose_of(d.site_xpos[s], mat_to_quat(d.site_xmat[s].reshape(3, 3)))

    def bottle_pose(self) -> Pose:
        """The simulated bottle body's pose (origin at its centre, body z up)."""
        return _pose_of(self._bottle_pos, self._bottle_quat)

    def joint_positions(self) -> np.ndarray:
        """Measured arm joint angles (rad), base to wrist."""
        return self.data.qpos[self.sm.arm_qpos].copy()

    def joint_targets(self) -> np.ndarray:
        """The IK's current joint target (rad)."""
        return self._q_des.copy()

    def target_pose(self) -> Pose:
        """The tool-pose target in force (the last valid command)."""
        return _pose_of(self._tgt_pos, mat_to_quat(self._tgt_rot))

    def weld_error(self) -> tuple[float, float]:
        """How far the bottle is from where the hand holds it: (metres, radians)."""
        if self._offset is None:
            return 0.0, 0.0
        held = pose_compose(self.tool_pose(), self._offset)
        b = self.bottle_pose()
        dp = float(np.linalg.norm(np.subtract(held.position, b.position)))
        dq = abs(float(np.dot(held.quat, b.quat)))
        return dp, 2.0 * math.acos(min(1.0, dq))

    # --- rendering -----------------------------------------------------------------------
    def render(self, width: int = 640, height: int = 480, markers: Iterable[Marker] = (),
               **kw: Any) -> np.ndarray:
        """An RGB frame (height, width, 3) of the current state (offscreen, see render.py);
        ``markers`` are extra spheres for this frame (:data:`phast.robots.Marker`)."""
        from phast.sim.render import SceneRenderer

        key = (width, height, tuple(sorted(kw.items())))
        r = self._renderer
        if r is None or self._renderer_key != key:
            self.close()
            r = self._renderer = SceneRenderer(self.model, width, height, **kw)
            self._renderer_key = key
        return r.render(self.data, markers=markers)

    # --- internals -----------------------------------------------------------------------
    def _validate(self, pose: Pose) -> tuple[np.ndarray | None, np.ndarray | None]:
        try:
            (x, y, z), (qw, qx, qy, qz) = pose
            vals = (float(x), float(y), float(z), float(qw), float(qx), float(qy), float(qz))
        except (TypeError, ValueError):
            return None, None
        if not all(map(math.isfinite, vals)):
            return None, None
        if math.hypot(vals[0], vals[1], vals[2]) > MAX_COMMAND_RADIUS_M:
            return None, None
        n = math.hypot(vals[3], vals[4], vals[5], vals[6])
        if not 1e-6 < n < 1e6:
            return None, None
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, np.array((vals[3] / n, vals[4] / n, vals[5] / n, vals[6] / n)))
        return np.array(vals[:3]), rot.reshape(3, 3)

    def _attach(self, q: np.ndarray) -> None:
        """Weld the bottle to the hand at the grasp offset and place it there."""
        m, d, sm = self.model, self.data, self.sm
        assert self._offset is not None
        d.qpos[sm.arm_qpos] = q
        mujoco.mj_kinematics(m, d)
        hand = _pose_of(d.xpos[sm.hand_body], d.xquat[sm.hand_body])
        tool = _pose_of(d.site_xpos[sm.tool_site],
                        mat_to_quat(d.site_xmat[sm.tool_site].reshape(3, 3)))
        bottle = pose_compose(tool, self._offset)
        rel = pose_compose(pose_inverse(hand), bottle)     # bottle in the hand frame
        eq = m.eq_data[sm.grasp_weld]
        eq[0:3] = 0.0
        eq[3:6] = rel.position
        eq[6:10] = rel.quat
        d.eq_active[sm.grasp_weld] = 1
        self._place_bottle(bottle)

    def _place_bottle(self, pose: Pose) -> None:
        d, a = self.data, self.sm.bottle_qpos
        d.qpos[a:a + 3] = pose.position
        d.qpos[a + 3:a + 7] = pose.quat
        d.qvel[self.sm.bottle_dof:self.sm.bottle_dof + 6] = 0.0

    def _warnings(self) -> np.ndarray:
        return self.data.warning.number[self._warn_idx].copy()

    def _check(self) -> None:
        d = self.data
        if self._warn_now.tolist() != self._warn0_list:
            new = self.data.warning.number[self._warn_idx] - self._warn0
            which = [msg for msg, k in zip(_FAULT_WARNINGS.values(), new, strict=True) if k]
            self._fault = (f"MuJoCo simulation became unstable at t={d.time:.3f} s: "
                           + "; ".join(which))
            raise RobotFault(self._fault)
        if not math.isfinite(sum(d.qpos.tolist()) + sum(d.qvel.tolist())):
            self._fault = f"MuJoCo simulation state became non-finite at t={d.time:.3f} s"
            raise RobotFault(self._fault)

    def _write_world(self) -> None:
        world = self._world
        if world is None:
            return
        if self._offset_inv is not None and world.grasped is not None:
            ee = pose_compose(_pose_of(self._bottle_pos, self._bottle_quat), self._offset_inv)
        else:
            ee = self.tool_pose()
        world.set_ee_pose(ee)
        self._rep_pose = ee
