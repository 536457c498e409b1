"""FollowPath and PathProgress (phast.palette.following)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast.geometry import IDENTITY_QUAT, Pose
from phast.palette import FollowPath, NodeError, PathProgress
from phast.paths import PathCurve
from phast.world import World, WorldObject

ROUTE = PathCurve.from_waypoints("route", [(0.3, 0.3, 0.2), (0.5, 0.1, 0.22), (0.55, -0.1, 0.2),
                                           (0.5, -0.3, 0.15)])


def world(position=(0.3, 0.3, 0.2)) -> World:
    return World([WorldObject("cup", Pose(position, IDENTITY_QUAT))], grasped="cup",
                 paths=[ROUTE])


coord = st.floats(-1.0, 1.0)


@settings(max_examples=300, deadline=None)
@given(st.floats(0.0, 0.1), st.tuples(st.floats(0.0, 1.2), st.floats(-0.8, 0.8),
                                      st.floats(-0.1, 0.5)),
       st.lists(st.tuples(coord, coord, coord), min_size=1, max_size=20),
       st.sampled_from([0.001, 0.01, 0.05]))
@pytest.mark.slow
def test_follow_path_never_leaves_the_path_by_more_than_the_tolerance(tol, start, inputs, dt):
    w = world()
    step = FollowPath(object="cup", path="route", tolerance=tol).compile(w)
    pose = Pose(start, IDENTITY_QUAT)
    for u in inputs:
        pose = step(pose, u, dt)
        assert ROUTE.distance_m(pose.position) <= tol + 1e-9


def test_follow_path_moves_along_the_tangent_at_its_speed_and_stops_at_the_ends():
    w = world()
    step = FollowPath(object="cup", path="route", speed=0.1).compile(w)
    pose = Pose(ROUTE.start, IDENTITY_QUAT)
    t = ROUTE.closest(ROUTE.start).tangent
    after = step(pose, t, 0.1)
    assert ROUTE.closest(after.position).s_m == pytest.approx(0.01, abs=1e-6)
    back = step(pose, tuple(-c for c in t), 0.1)
    assert back.position == pytest.approx(ROUTE.start)
    # Pushing across the path with no tolerance does not move the object.
    across = (-t[1], t[0], 0.0)
    assert step(pose, across, 0.1).position == pytest.approx(ROUTE.start, abs=1e-9)
    end = Pose(ROUTE.end, IDENTITY_QUAT)
    t_end = ROUTE.closest(ROUTE.end).tangent
    assert step(end, t_end, 1.0).position == pytest.approx(ROUTE.end)


def test_with_no_input_an_object_within_the_tolerance_stays_put():
    w = world()
    step = FollowPath(object="cup", path="route", tolerance=0.02).compile(w)
    pose = Pose((0.31, 0.3, 0.2), IDENTITY_QUAT)
    assert step(pose, (0.0, 0.0, 0.0), 0.01) is pose


def test_follow_path_needs_the_path_of_the_scene():
    with pytest.raises(NodeError, match="names path 'nowhere'"):
        FollowPath(object="cup", path="nowhere").compile(world())


def test_path_progress_measures_the_fraction_of_the_path():
    w = world()
    progress = PathProgress(object="cup", path="route", op="ge", value=0.5)
    measure = progress.measure(w)
    assert measure() == pytest.approx(0.0)
    w.get("cup").pose = Pose(ROUTE.end, IDENTITY_QUAT)
    assert measure() == pytest.approx(1.0)
    mid, _ = ROUTE.at(0.5 * ROUTE.length_m)
    w.get("cup").pose = Pose(mid, IDENTITY_QUAT)
    assert measure() == pytest.approx(0.5, abs=1e-6)
    w.get("cup").pose = Pose(ROUTE.at(0.6 * ROUTE.length_m)[0], IDENTITY_QUAT)
    assert progress.compile(w)() is True
    assert progress.feature_key() == "progress(cup,route)"
    assert math.isclose(progress.value, 0.5)
