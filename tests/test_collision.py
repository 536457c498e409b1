"""Signed distances between collision shapes (phast.collision) against closed forms."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast.collision import ClearanceQuery, CollisionError, clearance_m
from phast.geometry import IDENTITY_QUAT, Pose, quat_from_axis_angle
from phast.shapes import Cuboid, Cylinder, Sphere, shape_extent_m, shape_text

TOL = 1e-6


def at(x: float, y: float = 0.0, z: float = 0.0, q=IDENTITY_QUAT) -> Pose:
    return Pose((x, y, z), q)


def test_spheres_apart_and_overlapping():
    a, b = Sphere(0.1), Sphere(0.05)
    assert clearance_m(a, at(0), b, at(0.5)) == pytest.approx(0.35, abs=TOL)
    assert clearance_m(a, at(0), b, at(0.12)) == pytest.approx(-0.03, abs=TOL)


def test_a_sphere_and_a_box_corner():
    d = clearance_m(Sphere(0.1), at(0), Cuboid((0.2, 0.2, 0.2)), at(0.5, 0.5))
    assert d == pytest.approx(math.hypot(0.4, 0.4) - 0.1, abs=TOL)


def test_cylinders_side_by_side_and_stacked():
    cup = Cylinder(0.04, 0.10, -0.10, 0.04)  # origin at the opening
    vase = Cylinder(0.05, 0.25, -0.125)
    assert clearance_m(cup, at(0), vase, at(0.2)) == pytest.approx(0.11, abs=TOL)
    # The cup's body runs from z = -0.10 to 0 about its origin: 0.3 above the vase's top.
    assert clearance_m(cup, at(0, 0, 0.525), vase, at(0)) == pytest.approx(0.3, abs=TOL)


def test_a_tilted_box_is_measured_as_tilted():
    q = quat_from_axis_angle((0.0, 0.0, 1.0), math.pi / 4)
    d = clearance_m(Cuboid((0.2, 0.2, 0.2)), at(0, q=q), Sphere(0.01), at(0.3))
    assert d == pytest.approx(0.3 - 0.1 * math.sqrt(2) - 0.01, abs=TOL)


def test_the_outward_direction_points_away_apart_and_out_when_overlapping():
    q = ClearanceQuery(Sphere(0.05), Cuboid((0.2, 0.2, 0.2)))
    d, n = q.with_direction(at(-0.3), at(0))
    assert d == pytest.approx(0.15, abs=TOL) and n == pytest.approx((-1.0, 0.0, 0.0), abs=1e-6)
    d, n = q.with_direction(at(-0.12), at(0))
    assert d == pytest.approx(-0.03, abs=TOL) and n == pytest.approx((-1.0, 0.0, 0.0), abs=1e-5)


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5),
       st.floats(0.0, math.pi))
def test_a_step_along_the_outward_direction_adds_clearance(x, y, z, angle):
    q = ClearanceQuery(Cylinder(0.04, 0.1, -0.1), Cylinder(0.05, 0.25, -0.125))
    pose = at(x, y, z, quat_from_axis_angle((1.0, 0.0, 0.0), angle))
    d, n = q.with_direction(pose, at(0))
    moved = at(x + 0.01 * n[0], y + 0.01 * n[1], z + 0.01 * n[2], pose.quat)
    assert q(moved, at(0)) >= d + 0.005


def test_bad_shapes_are_refused():
    with pytest.raises(CollisionError, match="positive"):
        ClearanceQuery(Sphere(0.0), Sphere(1.0))


def test_shapes_in_words_and_their_extent():
    assert shape_text(Cuboid((0.1, 0.2, 0.3))) == "box 0.1 × 0.2 × 0.3 m"
    assert shape_extent_m(Sphere(0.2)) == 0.2
    assert shape_extent_m(Cylinder(0.03, 0.1, -0.1)) == pytest.approx(math.hypot(0.03, 0.1))
