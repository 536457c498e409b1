"""KeepOut and Clearance (phast.palette.obstacles): the properties a filter must keep."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast.collision import ClearanceQuery
from phast.geometry import IDENTITY_QUAT, Pose, quat_from_axis_angle, quat_mul
from phast.palette import Clearance, Direct, KeepOut, NodeError
from phast.shapes import Cuboid, Cylinder, Sphere
from phast.world import World, WorldObject

CUP = Cylinder(0.04, 0.10, -0.10, 0.04)
OBSTACLES = {"vase": Cylinder(0.05, 0.25, -0.125), "box": Cuboid((0.12, 0.2, 0.18)),
             "ball": Sphere(0.06)}


def world(obstacle: str, start: Pose) -> World:
    return World([WorldObject("cup", start, shape=CUP),
                  WorldObject(obstacle, Pose((0.5, 0.0, 0.125), IDENTITY_QUAT),
                              shape=OBSTACLES[obstacle])], grasped="cup")


def tilt(axis_angle: float, angle: float):
    return quat_from_axis_angle((math.cos(axis_angle), math.sin(axis_angle), 0.0), angle)


pose_s = st.builds(lambda x, y, z, a, t: Pose((x, y, z), tilt(a, t)),
                   st.floats(0.25, 0.75), st.floats(-0.25, 0.25), st.floats(0.0, 0.45),
                   st.floats(0.0, 2 * math.pi), st.floats(0.0, 0.6))
step_s = st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05),
                   st.floats(0.0, 2 * math.pi), st.floats(-0.3, 0.3))


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(sorted(OBSTACLES)), pose_s, step_s, st.floats(0.0, 0.05))
def test_keep_out_never_lets_the_shape_in_nor_deeper(obstacle, start, step, margin):
    w = world(obstacle, start)
    keep = KeepOut(object="cup", obstacle=obstacle, margin=margin).compile(w)
    dx, dy, dz, a, t = step
    proposed = Pose((start.position[0] + dx, start.position[1] + dy, start.position[2] + dz),
                    quat_mul(tilt(a, t), start.quat))
    out = keep(proposed, (0.0, 0.0, 0.0), 0.01)
    query = ClearanceQuery(CUP, OBSTACLES[obstacle])
    o = w.get(obstacle).pose
    before = query(start, o)
    after = query(out, o)
    if before >= margin:
        assert after >= margin - 1e-9       # from outside: never into the inflated obstacle
    else:
        assert after >= before - 1e-9       # already inside: never deeper


def test_keep_out_leaves_clear_motion_alone_and_slides_along_the_obstacle():
    start = Pose((0.5, -0.2, 0.125), IDENTITY_QUAT)
    w = world("vase", start)
    keep = KeepOut(object="cup", obstacle="vase", margin=0.01).compile(w)
    clear = Pose((0.5, -0.25, 0.125), IDENTITY_QUAT)
    assert keep(clear, (0, 0, 0), 0.01) is clear
    # Pushing straight at the vase from where the cup just keeps its margin: no way in, but
    # a push with a sideways part slides round.
    edge = Pose((0.5, -0.1 - 1e-4, 0.125), IDENTITY_QUAT)
    w.get("cup").pose = edge
    into = Pose((0.51, -0.08, 0.125), IDENTITY_QUAT)
    out = keep(into, (0, 0, 0), 0.01)
    assert out.position[0] > 0.505 and out.position[1] < -0.099


def test_placed_first_it_has_nothing_to_filter():
    start = Pose((0.5, -0.12, 0.125), IDENTITY_QUAT)
    w = world("vase", start)
    keep = KeepOut(object="cup", obstacle="vase", margin=0.03).compile(w)
    assert keep(start, (1.0, 1.0, 0.0), 0.01) is start  # inside the margin already: held


def test_after_direct_it_stops_the_push_into_the_obstacle():
    start = Pose((0.5, -0.2, 0.125), IDENTITY_QUAT)
    w = world("box", start)
    move = Direct(object="cup").compile(w)
    keep = KeepOut(object="cup", obstacle="box", margin=0.02).compile(w)
    query = ClearanceQuery(CUP, OBSTACLES["box"])
    for _ in range(300):
        pose = keep(move(w.get("cup").pose, (0.0, 1.0, 0.0), 0.01), (0.0, 1.0, 0.0), 0.01)
        w.get("cup").pose = pose
    assert query(w.get("cup").pose, w.get("box").pose) == pytest.approx(0.02, abs=1e-4)


def test_an_obstacle_without_a_shape_is_refused():
    w = World([WorldObject("cup", Pose((0, 0, 0), IDENTITY_QUAT), shape=CUP),
               WorldObject("ghost", Pose((1, 0, 0), IDENTITY_QUAT))], grasped="cup")
    with pytest.raises(NodeError, match="no collision shape"):
        KeepOut(object="cup", obstacle="ghost").compile(w)


def test_clearance_is_a_threshold_condition():
    w = world("ball", Pose((0.3, 0.0, 0.125), IDENTITY_QUAT))
    cond = Clearance(object="cup", obstacle="ball", op="lt", value=0.2)
    assert cond.measure(w)() == pytest.approx(0.5 - 0.3 - 0.04 - 0.06, abs=1e-6)
    assert cond.compile(w)() is True
