"""The maths of the built-in SCANs (docs/design.md §5, paper §4 with its errata fixed)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast import geometry as g
from phast.palette import Direct, NodeError, ProjectToLine, RotateAbout
from phast.scene import load_scene
from phast.world import World

unit = st.floats(-1.0, 1.0, allow_nan=False)
u3 = st.tuples(unit, unit, unit)


def fresh() -> World:
    return load_scene().build_world()


def tilt_deg(pose: g.Pose) -> float:
    return math.degrees(g.tilt_rad(pose.quat))


@given(u3, st.floats(0.001, 0.05))
def test_projection_moves_only_along_object_to_target(u, dt):
    world = fresh()
    step = ProjectToLine(object="bottle", target="cup").compile(world)
    pose = world.pose_of("bottle")
    out = step(pose, u, dt)
    line = g.normalize(g.sub(world.pose_of("cup").position, pose.position))
    moved = g.sub(out.position, pose.position)
    # The displacement is parallel to the line: no component across it.
    across = g.sub(moved, g.scale(line, g.dot(moved, line)))
    assert g.norm(across) < 1e-12
    # Its length is the input's component along the line times speed·dt (eq. 2, corrected).
    assert math.isclose(g.dot(moved, line), 0.10 * dt * g.dot(u, line), abs_tol=1e-12)
    assert out.quat == pose.quat


def test_projection_never_passes_the_target_and_is_safe_at_it():
    world = fresh()
    step = ProjectToLine(object="bottle", target="cup", speed=2.0).compile(world)
    cup = world.pose_of("cup").position
    near = g.Pose(g.add(cup, (0.001, 0.0, 0.0)), g.IDENTITY_QUAT)
    out = step(near, (-1.0, 0.0, 0.0), 1.0)
    assert g.distance(out.position, cup) < 1e-12
    at = g.Pose(cup, g.IDENTITY_QUAT)
    assert step(at, (1.0, 1.0, 1.0), 0.01) == at


@pytest.mark.parametrize("point", ["base", "neck"])
@settings(max_examples=60)
@given(u=u3, tilt0=st.floats(0.0, 100.0))
def test_rotation_keeps_the_keypoint_fixed(point, u, tilt0):
    world = fresh()
    bottle = world.get("bottle")
    h = g.horizontal_unit(bottle.pose.position, world.pose_of("cup").position)
    axis = (-h[1], h[0], 0.0)
    pose = g.Pose(bottle.pose.position, g.quat_from_axis_angle(axis, math.radians(tilt0)))
    step = RotateAbout(object="bottle", point=point, target="cup").compile(world)
    out = step(pose, u, 0.02)
    before = bottle.keypoint_world(point, pose)
    after = bottle.keypoint_world(point, out)
    assert g.distance(before, after) < 1e-9


@pytest.mark.parametrize("point", ["base", "neck"])
def test_pushing_to_cup_pours_pulling_back_undoes(point):
    world = fresh()
    step = RotateAbout(object="bottle", point=point, target="cup", rate=30.0).compile(world)
    pose = world.pose_of("bottle")
    to_cup = g.horizontal_unit(pose.position, world.pose_of("cup").position)
    neck_before = world.get("bottle").keypoint_world("neck", pose)
    for _ in range(100):  # 1 s at full input towards the cup
        pose = step(pose, to_cup, 0.01)
    assert math.isclose(tilt_deg(pose), 30.0, abs_tol=1e-6)
    # The top tipped towards the cup: the neck is horizontally closer to the cup than before,
    # or stayed put when it is the pivot.
    cup = world.pose_of("cup").position
    neck_after = world.get("bottle").keypoint_world("neck", pose)
    horiz = lambda p: math.hypot(p[0] - cup[0], p[1] - cup[1])  # noqa: E731
    assert horiz(neck_after) <= horiz(neck_before) + 1e-9
    away = g.scale(to_cup, -1.0)
    for _ in range(50):
        pose = step(pose, away, 0.01)
    assert math.isclose(tilt_deg(pose), 15.0, abs_tol=1e-6)
    for _ in range(200):  # pulling back further stops at upright
        pose = step(pose, away, 0.01)
    assert tilt_deg(pose) < 1e-6


def test_input_across_the_cup_direction_does_not_rotate():
    world = fresh()
    step = RotateAbout(object="bottle", point="base", target="cup").compile(world)
    pose = world.pose_of("bottle")
    h = g.horizontal_unit(pose.position, world.pose_of("cup").position)
    across = (-h[1], h[0], 0.0)
    assert step(pose, across, 0.01) == pose
    assert step(pose, (0.0, 0.0, 1.0), 0.01) == pose


def test_rotation_stops_at_max_tilt():
    world = fresh()
    step = RotateAbout(object="bottle", point="base", target="cup", max_tilt=100.0).compile(world)
    pose = world.pose_of("bottle")
    to_cup = g.horizontal_unit(pose.position, world.pose_of("cup").position)
    for _ in range(1000):
        pose = step(pose, to_cup, 0.01)
    assert math.isclose(tilt_deg(pose), 100.0, abs_tol=1e-6)


def test_degenerate_axis_falls_back_to_horizontal_perpendicular():
    """Bottle on the line through the cup centre and its pouring point: L1 × L2 = 0."""
    world = fresh()
    cup = world.pose_of("cup").position
    # Same height as the rim, along +x from the cup: l_b, p_c and l_c are collinear.
    pose = g.Pose((cup[0] + 0.3, cup[1], cup[2]), g.IDENTITY_QUAT)
    step = RotateAbout(object="bottle", point="base", target="cup").compile(world)
    out = step(pose, (-1.0, 0.0, 0.0), 0.1)  # push towards the cup (−x)
    assert all(math.isfinite(c) for c in (*out.position, *out.quat))
    up = g.quat_up(out.quat)
    assert up[1] == pytest.approx(0.0, abs=1e-12)  # rotated about ±y only
    assert up[0] < 0.0  # the top tipped towards the cup
    assert math.isclose(tilt_deg(out), 3.0, abs_tol=1e-9)


@pytest.mark.parametrize("node", [
    Direct(object="bottle"),
    ProjectToLine(object="bottle", target="cup"),
    RotateAbout(object="bottle", point="base", target="cup"),
])
def test_step_scales_with_dt(node):
    world = fresh()
    step = node.compile(world)
    pose = world.pose_of("bottle")
    u = g.horizontal_unit(pose.position, world.pose_of("cup").position)
    small = step(pose, u, 0.001)
    large = step(pose, u, 0.004)
    move_small = g.distance(small.position, pose.position) + g.quat_angle(small.quat, pose.quat)
    move_large = g.distance(large.position, pose.position) + g.quat_angle(large.quat, pose.quat)
    assert move_small > 0.0
    assert math.isclose(move_large, 4.0 * move_small, rel_tol=1e-3)
    assert step(pose, (0.0, 0.0, 0.0), 0.01) == pose


def test_direct_translates_and_rotates():
    world = fresh()
    step = Direct(object="bottle", speed=0.2, rate=90.0).compile(world)
    pose = world.pose_of("bottle")
    out = step(pose, (1.0, -0.5, 0.0), 0.1)
    assert g.sub(out.position, pose.position) == pytest.approx((0.02, -0.01, 0.0))
    assert out.quat == pose.quat
    out6 = step(pose, (0.0, 0.0, 0.0, 1.0, 0.0, 0.0), 0.1)
    assert math.isclose(tilt_deg(out6), 9.0, abs_tol=1e-9)


def test_scan_on_a_missing_object_or_keypoint_fails_to_compile():
    world = fresh()
    with pytest.raises(NodeError, match=r"no keypoint|does not have"):
        RotateAbout(object="bottle", point="handle", target="cup").compile(world)
    with pytest.raises(NodeError, match="mug"):
        ProjectToLine(object="bottle", target="mug").compile(world)
    with pytest.raises(NodeError, match="controlled object"):
        Direct(object="cup").compile(world)


def test_port_values_are_validated():
    with pytest.raises(NodeError, match="outside the allowed range"):
        Direct(object="bottle", speed=-1.0)
    with pytest.raises(NodeError, match="not a number"):
        Direct(object="bottle", speed="fast")
    with pytest.raises(NodeError, match="needs port"):
        ProjectToLine(object="bottle")
    with pytest.raises(NodeError, match="no port"):
        Direct(object="bottle", velocity=1.0)
