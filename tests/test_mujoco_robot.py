"""MujocoRobot: the JACO in MuJoCo behind the Robot interface."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from phast.geometry import (
    Pose,
    pose_compose,
    pose_step_toward,
    quat_angle,
    quat_from_axis_angle,
    quat_mul,
)
from phast.robots import Renderable, RobotFault, Simulation
from phast.runtime.observer import Observer
from phast.scene import load_scene
from phast.sim import mujoco_robot as mr
from phast.sim.mujoco_robot import MujocoRobot
from phast.world import World

pytestmark = pytest.mark.mujoco

POUR = Path(__file__).resolve().parents[1] / "activities" / "pour.xml"

POS_TOL_M = 5e-3
ROT_TOL_RAD = math.radians(2.0)


@pytest.fixture
def world() -> World:
    return load_scene().build_world()


@pytest.fixture
def robot(world: World) -> MujocoRobot:
    r = MujocoRobot()
    r.connect(world)
    yield r
    r.close()


def _errors(a: Pose, b: Pose) -> tuple[float, float]:
    return math.dist(a.position, b.position), quat_angle(a.quat, b.quat)


def _slerp_path(start: Pose, goal: Pose, n: int) -> list[Pose]:
    """Straight line and uniform rotation from ``start`` to ``goal`` in ``n`` steps."""
    from phast.geometry import quat_conj, quat_mul, quat_normalize, quat_to_rotvec, scale
    from phast.geometry import quat_from_rotvec as qrv
    rv = quat_to_rotvec(quat_mul(goal.quat, quat_conj(start.quat)))
    out = []
    for i in range(1, n + 1):
        s = i / n
        p = tuple(a + s * (b - a) for a, b in zip(start.position, goal.position, strict=True))
        out.append(Pose(p, quat_normalize(quat_mul(qrv(scale(rv, s)), start.quat))))
    return out


def test_implements_the_robot_protocol(robot: MujocoRobot) -> None:
    assert isinstance(robot, Simulation) and isinstance(robot, Renderable)
    assert robot.name == "mujoco"


def test_state_reports_the_world_pose_and_hold_keeps_it(robot: MujocoRobot,
                                                       world: World) -> None:
    state = robot.state()
    assert state.time_s == pytest.approx(robot.time_s) and state.ee_pose == world.ee_pose
    p = world.ee_pose.position
    robot.command(Pose((p[0] + 0.004, p[1], p[2]), world.ee_pose.quat))
    robot.step(0.01)
    robot.hold()
    held = robot.target_pose()
    assert math.dist(held.position, world.ee_pose.position) < 1e-9
    for _ in range(30):
        robot.step(0.01)
    assert math.dist(robot.target_pose().position, held.position) < 1e-12


def test_connect_puts_the_tool_and_bottle_at_the_world_start(robot: MujocoRobot,
                                                         world: World) -> None:
    start = load_scene().build_world()
    ep, er = _errors(robot.tool_pose(), start.ee_pose)
    assert ep < 1e-3 and er < math.radians(0.5)
    assert robot.bottle_pose() == world.pose_of("bottle")
    assert robot.data.time == 0.0


@pytest.mark.parametrize("ik_name", ["dls", "mink"])
def test_simulated_arm_tracks_targets_within_tolerance(world: World, ik_name: str) -> None:
    """Tracking of the physical tool (servos, friction, payload), 5 mm / 2 degrees."""
    robot = MujocoRobot(ik=ik_name, commands="absolute")
    robot.connect(world)
    # in an order whose straight paths keep clear of the unreachable region near the base
    targets = [
        Pose((0.45, 0.25, 0.32), quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(20.0))),
        Pose((0.62, 0.05, 0.18), quat_from_axis_angle((0.0, 1.0, 0.0), math.radians(-20.0))),
        Pose((0.50, -0.12, 0.25), (1.0, 0.0, 0.0, 0.0)),
        Pose((0.52, -0.14, 0.24), quat_from_axis_angle((1.0, 0.0, 0.0), math.radians(60.0))),
    ]
    dt = 0.01
    for goal in targets:
        for p in _slerp_path(robot.tool_pose(), goal, 250):
            robot.command(p)
            robot.step(dt)
        for _ in range(100):
            robot.step(dt)
        ep, er = _errors(robot.tool_pose(), goal)
        assert ep < POS_TOL_M, (goal, ep)
        assert er < ROT_TOL_RAD, (goal, math.degrees(er))
        assert np.all(np.isfinite(robot.joint_positions()))
    lo, hi = robot.sm.joint_lower, robot.sm.joint_upper
    q = robot.joint_positions()
    assert np.all(q >= lo - 0.01) and np.all(q <= hi + 0.01)
    robot.close()


def test_bottle_stays_in_the_gripper_while_moving(world: World) -> None:
    """Each tick a small step from the bottle's current pose, through the grasp offset; first
    to beside the cup, then tilting to pour."""
    robot = MujocoRobot(commands="absolute")
    robot.connect(world)
    cup = world.pose_of("cup").position
    upright = world.pose_of("bottle").quat
    beside = Pose((cup[0] - 0.02, cup[1] + 0.12, cup[2] + 0.14), upright)
    pouring = Pose(beside.position,
                   quat_from_axis_angle((1.0, 0.0, 0.0), math.radians(95.0)))
    dt = 0.01
    for goal in (beside, pouring):
        for _ in range(1500):
            current = world.pose_of("bottle")
            ep, er = _errors(current, goal)
            if ep < 1e-3 and er < math.radians(0.5):
                break
            target = pose_step_toward(current, goal, 0.1 * dt, math.radians(30.0) * dt)
            robot.command(world.ee_command_for(target))
            robot.step(dt)
            # the world's bottle is the simulated bottle, exactly
            assert world.pose_of("bottle") == robot.bottle_pose()
            # and it sits in the hand where the grasp offset says
            held = pose_compose(robot.tool_pose(), world.grasp_offset)
            ep, er = _errors(held, robot.bottle_pose())
            assert ep < 1e-3 and er < math.radians(0.5)
        ep, er = _errors(world.pose_of("bottle"), goal)
        assert ep < POS_TOL_M and er < ROT_TOL_RAD, (goal, ep, math.degrees(er))
    assert world.tilt_deg("bottle") == pytest.approx(95.0, abs=2.0)


def test_bottle_with_an_offset_grasp_is_held_at_the_offset() -> None:
    scene = load_scene()
    world = scene.build_world()
    world.grasp_offset = Pose((0.0, 0.0, -0.05), (1.0, 0.0, 0.0, 0.0))  # held 5 cm above centre
    world.set_ee_pose(world.ee_pose)
    robot = MujocoRobot(scene)
    robot.connect(world)
    for _ in range(50):
        robot.step(0.01)
    assert world.pose_of("bottle") == robot.bottle_pose()
    held = pose_compose(robot.tool_pose(), world.grasp_offset)
    assert math.dist(held.position, robot.bottle_pose().position) < 1e-3
    assert robot.tool_pose().position[2] - robot.bottle_pose().position[2] == pytest.approx(
        0.05, abs=1e-3)


BAD_COMMANDS = [
    Pose((math.nan, 0.4, 0.2), (1.0, 0.0, 0.0, 0.0)),
    Pose((0.3, math.inf, 0.2), (1.0, 0.0, 0.0, 0.0)),
    Pose((0.3, 0.4, 0.2), (math.nan, 0.0, 0.0, 0.0)),
    Pose((0.3, 0.4, 0.2), (0.0, 0.0, 0.0, 0.0)),
    Pose((1e300, 0.4, 0.2), (1.0, 0.0, 0.0, 0.0)),
    Pose((0.3, 0.4, 0.2), (1e308, 1e308, 0.0, 0.0)),
]


def test_non_finite_commands_never_reach_the_simulation(robot: MujocoRobot, world: World,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    real_step = mujoco.mj_step
    calls = []

    def checked_step(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        assert np.all(np.isfinite(d.ctrl)), "non-finite control reached MuJoCo"
        assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
        calls.append(1)
        real_step(m, d)

    monkeypatch.setattr(mr.mujoco, "mj_step", checked_step)
    for _ in range(20):
        robot.step(0.01)
    hold = robot.tool_pose()
    target = robot.target_pose()
    for k, bad in enumerate(BAD_COMMANDS, start=1):
        robot.command(bad)
        assert robot.rejected_commands == k
        assert robot.target_pose() == target
        for _ in range(20):
            robot.step(0.01)
    assert calls
    ep, er = _errors(robot.tool_pose(), hold)  # the arm held still
    assert ep < 1e-3 and er < math.radians(0.2)
    assert world.pose_of("bottle") == robot.bottle_pose()


def test_malformed_commands_are_rejected(robot: MujocoRobot) -> None:
    for bad in (((0.3, 0.4), (1.0, 0.0, 0.0, 0.0)), ("x", "y"), None,
                (("a", 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))):
        robot.command(bad)  # type: ignore[arg-type]
    assert robot.rejected_commands == 4
    robot.step(0.01)


def test_instability_raises_robot_fault(robot: MujocoRobot) -> None:
    robot.step(0.01)
    robot.data.qvel[0] = math.nan      # what a blown-up integration looks like to MuJoCo
    with pytest.raises(RobotFault, match="unstable"):
        robot.step(0.01)
    with pytest.raises(RobotFault, match="unstable"):   # and it stays faulted
        robot.step(0.01)


def test_huge_velocity_raises_robot_fault(robot: MujocoRobot) -> None:
    robot.data.qvel[robot.sm.arm_qpos[0]] = 1e12
    with pytest.raises(RobotFault):
        robot.step(0.01)


def test_bad_step_periods_raise(robot: MujocoRobot) -> None:
    for dt in (0.0, -0.01, math.nan, math.inf):
        with pytest.raises(RobotFault, match="step period"):
            robot.step(dt)


def test_step_before_connect_raises() -> None:
    with pytest.raises(RobotFault, match="connect"):
        MujocoRobot().step(0.01)


def test_unreachable_start_pose_raises() -> None:
    world = load_scene().build_world()
    world.set_ee_pose(Pose((2.0, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0)))
    with pytest.raises(RobotFault, match="cannot reach"):
        MujocoRobot().connect(world)


def test_step_advances_simulated_time_by_dt(robot: MujocoRobot) -> None:
    for dt in (0.01, 0.002, 0.003, 0.0105):
        t0 = robot.time_s
        for _ in range(20):
            robot.step(dt)
        # sub-stepping at the 2 ms timestep never drifts by more than one timestep
        assert robot.time_s - t0 == pytest.approx(20 * dt, abs=robot.model.opt.timestep)


def test_unknown_command_mode_is_refused() -> None:
    with pytest.raises(ValueError, match="commands must be one of"):
        MujocoRobot(commands="relative")


def test_a_static_absolute_target_is_reached_without_ringing(world: World) -> None:
    robot = MujocoRobot(commands="absolute")
    robot.connect(world)
    goal = Pose((0.45, 0.25, 0.32), quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(20.0)))
    reached = None
    worst_after = 0.0
    for i in range(300):
        robot.command(goal)
        robot.step(0.01)
        ep, er = _errors(robot.tool_pose(), goal)
        if reached is None and ep < 1e-3 and er < math.radians(0.5):
            reached = i
        elif reached is not None:
            worst_after = max(worst_after, ep)
    assert reached is not None          # 22 cm and 20 degrees away: well within 3 s
    assert worst_after < 2e-3           # braked onto the target: no overshoot, no ringing


@pytest.mark.parametrize("rate_hz", [100.0, 500.0])
def test_tipping_about_the_centre_from_the_reported_pose_does_not_drift(
        world: World, rate_hz: float) -> None:
    """As the runtime pours: each command a small rotation of the pose in the world about the
    bottle's centre (the default ``commands="from_reported"``). The centre must stay put."""
    robot = MujocoRobot(commands="absolute")
    robot.connect(world)
    # about where the default tree starts tipping: 0.15 m from the cup, above its rim
    pour_at = Pose((0.51, -0.11, 0.15), world.pose_of("bottle").quat)
    for p in _slerp_path(world.pose_of("bottle"), pour_at, 800):
        robot.command(world.ee_command_for(p))
        robot.step(0.01)
    # The path ends next to the wrist singularity, with the wrist at its speed limit and the
    # arm about 15 mm behind; give it 1.5 s to brake and settle.
    for _ in range(150):
        robot.step(0.01)
    centre = world.pose_of("bottle").position
    assert math.dist(centre, pour_at.position) < 1e-3
    robot.commands = "from_reported"
    dt = 1.0 / rate_hz
    rate = math.radians(30.0) * dt
    t_end = robot.time_s + 10.0
    while world.tilt_deg("bottle") < 80.0:
        cur = world.pose_of("bottle")
        q = quat_mul(quat_from_axis_angle((1.0, 0.0, 0.0), rate), cur.quat)
        robot.command(world.ee_command_for(Pose(cur.position, q)))
        robot.step(dt)
        assert robot.time_s < t_end
    assert math.dist(world.pose_of("bottle").position, centre) < 3e-3


def test_a_hold_keeps_the_target(robot: MujocoRobot, world: World) -> None:
    robot.command(world.ee_command_for(Pose((0.35, 0.30, 0.25), (1.0, 0.0, 0.0, 0.0))))
    robot.step(0.01)
    target = robot.target_pose()
    for _ in range(50):
        robot.command(world.ee_pose)      # hold: the reported pose sent back
        robot.step(0.01)
    assert math.dist(robot.target_pose().position, target.position) < 1e-6


def test_connect_restarts_cleanly(robot: MujocoRobot, world: World) -> None:
    robot.command(Pose((0.5, -0.1, 0.25), (1.0, 0.0, 0.0, 0.0)))
    for _ in range(100):
        robot.step(0.01)
    fresh = load_scene().build_world()
    robot.connect(fresh)
    assert robot.time_s == 0.0
    assert robot.rejected_commands == 0
    ep, _ = _errors(robot.tool_pose(), load_scene().build_world().ee_pose)
    assert ep < 1e-3


class _PourWatch(Observer):
    """Follows a trial: the bottle's distance to the cup while the ``pour`` phase is active."""

    def __init__(self) -> None:
        self.start_m: float | None = None
        self.worst_m = 0.0
        self.ticks = 0

    def on_tick(self, trial) -> None:  # type: ignore[no-untyped-def]
        if trial.tick.active < 0 or trial.policy.phase_names[trial.tick.active] != "pour":
            return
        d = trial.world.distance_m("bottle", "cup")
        if self.start_m is None:
            self.start_m = d
        self.worst_m = max(self.worst_m, abs(d - self.start_m))
        self.ticks += 1


@pytest.mark.parametrize(("operator", "seed"), [("joystick", 1), ("bci", 4)])
def test_pouring_in_the_simulation_tips_about_the_centre_without_drifting(
        operator: str, seed: int) -> None:
    """The ``pour`` phase only turns the bottle about its centre, so its distance to the cup
    must stay where the phase began. With the servo reference limited joint by joint, these
    trials drifted 4-7 cm away from the cup while tipping back and forth (the wrist working
    near its speed limit next to its singularity left the tool off its path, and the
    command's 5 mm leash kept each deviation), tilted past ``max_tilt`` and spilled it all."""
    from phast.baselines import load_controller
    from phast.runtime import TrialConfig, run_trial

    watch = _PourWatch()
    result = run_trial(TrialConfig(load_controller(POUR), operator=operator,
                                   seed=seed, sim="mujoco"), observers=[watch])
    assert watch.ticks > 100                  # it did pour
    assert watch.worst_m < 0.012              # kinematic world: 0; fixed: <= 8.2 mm (10 seeds)
    assert result["max_tilt_deg"] < 150.0 + 2.0  # RotateAbout's max_tilt, at most a little past
    assert result.success, result.reason
