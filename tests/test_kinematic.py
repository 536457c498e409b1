"""The kinematic robot: setpoint tracking within speed and acceleration limits."""

from __future__ import annotations

import math

import pytest

from phast.geometry import Pose, distance, quat_angle, quat_from_axis_angle
from phast.robots import RobotFault, Simulation
from phast.scene import RobotLimits, load_scene
from phast.sim.kinematic import KinematicRobot

DT = 0.01
LIMITS = RobotLimits(max_speed_m_s=0.5, max_accel_m_s2=2.0, max_rate_deg_s=180.0,
                     max_ang_accel_deg_s2=720.0)


@pytest.fixture
def setup():
    world = load_scene().build_world()
    robot = KinematicRobot(LIMITS)
    robot.connect(world)
    return world, robot


def test_implements_the_robot_protocol():
    assert isinstance(KinematicRobot(), Simulation)


def test_reaches_a_target_within_speed_and_acceleration_limits(setup):
    world, robot = setup
    start = world.ee_pose
    target = Pose((start.position[0] + 0.3, start.position[1] - 0.2, start.position[2] + 0.1),
                  start.quat)
    robot.command(target)
    prev_p, prev_v = start.position, (0.0, 0.0, 0.0)
    span = distance(start.position, target.position)
    direction = tuple((b - a) / span for a, b in zip(start.position, target.position,
                                                     strict=True))
    for _ in range(400):
        robot.step(DT)
        p = world.ee_pose.position
        along = sum((a - b) * c for a, b, c in zip(p, start.position, direction, strict=True))
        assert along <= span + 1e-9  # a goal is reached without overshoot
        v = tuple((a - b) / DT for a, b in zip(p, prev_p, strict=True))
        assert math.hypot(*v) <= LIMITS.max_speed_m_s + 1e-9
        dv = math.hypot(*(a - b for a, b in zip(v, prev_v, strict=True)))
        assert dv <= LIMITS.max_accel_m_s2 * DT + 1e-9
        prev_p, prev_v = p, v
    assert distance(world.ee_pose.position, target.position) < 1e-3


def test_a_steady_setpoint_stream_is_followed_at_its_speed(setup):
    # The runtime streams setpoints one step ahead of the measured pose; the arm must move
    # at the stream's speed, not at some braking-limited fraction of it.
    world, robot = setup
    speed = 0.1
    for _ in range(200):
        p = world.ee_pose.position
        robot.command(Pose((p[0] + speed * DT, p[1], p[2]), world.ee_pose.quat))
        robot.step(DT)
    assert robot.velocity[0] == pytest.approx(speed, rel=1e-6)


def test_a_stream_that_stops_is_overshot_by_at_most_the_braking_distance(setup):
    world, robot = setup
    speed = 0.1
    for _ in range(100):
        p = world.ee_pose.position
        robot.command(Pose((p[0] + speed * DT, p[1], p[2]), world.ee_pose.quat))
        robot.step(DT)
    stop_x = world.ee_pose.position[0] + speed * DT  # the last setpoint
    for _ in range(100):
        robot.command(world.ee_pose)  # hold: the runtime sends the current pose
        robot.step(DT)
    assert robot.velocity == (0.0, 0.0, 0.0)
    overshoot = world.ee_pose.position[0] - stop_x
    assert overshoot <= speed**2 / (2 * LIMITS.max_accel_m_s2) + 1e-9


def test_a_jump_is_not_a_teleport(setup):
    world, robot = setup
    start = world.ee_pose.position
    robot.command(Pose((start[0] + 1.0, start[1], start[2]), world.ee_pose.quat))
    robot.step(DT)
    # From rest, one step moves at most a·dt²: the arm accelerates.
    assert distance(world.ee_pose.position, start) <= LIMITS.max_accel_m_s2 * DT * DT + 1e-12


def test_orientation_tracking_respects_the_rate_limit(setup):
    world, robot = setup
    q0 = world.ee_pose.quat
    target = quat_from_axis_angle((0.0, 1.0, 0.0), math.radians(90.0))
    robot.command(Pose(world.ee_pose.position, target))
    prev = q0
    for _ in range(300):
        robot.step(DT)
        q = world.ee_pose.quat
        assert quat_angle(prev, q) <= math.radians(LIMITS.max_rate_deg_s) * DT + 1e-9
        prev = q
    assert quat_angle(world.ee_pose.quat, target) < math.radians(0.5)


def test_the_bottle_moves_with_the_gripper_and_the_cup_stays(setup):
    world, robot = setup
    cup = world.pose_of("cup")
    offset = world.grasp_offset
    p = world.ee_pose.position
    robot.command(Pose((p[0], p[1], p[2] + 0.05), quat_from_axis_angle((1, 0, 0), 0.3)))
    for _ in range(100):
        robot.step(DT)
    assert world.pose_of("cup") == cup
    from phast.geometry import pose_compose

    expected = pose_compose(world.ee_pose, offset)
    assert distance(world.pose_of("bottle").position, expected.position) < 1e-12


@pytest.mark.parametrize("bad", [
    Pose((math.nan, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0)),
    Pose((0.3, math.inf, 0.3), (1.0, 0.0, 0.0, 0.0)),
    Pose((0.3, 0.0, 0.3), (0.0, 0.0, 0.0, 0.0)),
    Pose((0.3, 0.0, 0.3), (math.nan, 0.0, 0.0, 0.0)),
])
def test_invalid_commands_fault(setup, bad):
    _, robot = setup
    with pytest.raises(RobotFault):
        robot.command(bad)


def test_step_before_connect_faults():
    with pytest.raises(RobotFault):
        KinematicRobot().step(DT)


def test_state_and_hold(setup):
    world, robot = setup
    start = robot.state()
    assert start.time_s == 0.0 and start.ee_pose == world.ee_pose
    p = world.ee_pose.position
    robot.command(Pose((p[0] + 0.05, p[1], p[2]), world.ee_pose.quat))
    for _ in range(20):
        robot.step(DT)
    moving = robot.state()
    assert moving.time_s == pytest.approx(20 * DT) and moving.ee_pose == world.ee_pose
    assert math.dist(moving.ee_pose.position, p) > 1e-3
    robot.hold()  # the target becomes where the arm is: it brakes and stays near
    for _ in range(100):
        robot.step(DT)
    held = robot.state().ee_pose.position
    assert math.dist(held, moving.ee_pose.position) < 0.01
    robot.step(DT)
    assert math.dist(robot.state().ee_pose.position, held) < 1e-6
