"""Named paths (phast.paths): through the waypoints, arc length, the closest point."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast.paths import PathCurve, PathError

ROUTE = PathCurve.from_waypoints("route", [(0, 0, 0.2), (0.3, 0.2, 0.2), (0.6, 0.0, 0.25),
                                           (0.6, -0.3, 0.2)])


def test_a_path_passes_through_its_waypoints_from_first_to_last():
    assert ROUTE.start == (0.0, 0.0, 0.2) and ROUTE.end == (0.6, -0.3, 0.2)
    for w in ROUTE.waypoints:
        assert ROUTE.closest(w).distance_m < 1e-9
    assert all(b >= a for a, b in zip(ROUTE.cumulative_m, ROUTE.cumulative_m[1:], strict=False))


def test_a_straight_path_is_exact():
    line = PathCurve.from_waypoints("l", [(0, 0, 0), (1, 0, 0)], smooth=False)
    assert line.length_m == pytest.approx(1.0)
    p, t = line.at(0.25)
    assert p == pytest.approx((0.25, 0, 0)) and t == pytest.approx((1, 0, 0))
    c = line.closest((0.4, 0.3, 0.0))
    assert c.s_m == pytest.approx(0.4) and c.distance_m == pytest.approx(0.3)
    assert line.progress((2.0, 0.0, 0.0)) == 1.0 and line.at(-1.0)[0] == (0.0, 0.0, 0.0)


@settings(max_examples=80, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05))
def test_the_closest_point_with_a_hint_is_the_closest_point(f, dy, dz):
    p, _ = ROUTE.at(f * ROUTE.length_m)
    q = (p[0], p[1] + dy, p[2] + dz)
    full = ROUTE.closest(q)
    hinted = ROUTE.closest(q, hint=max(0, full.segment - 3))
    assert hinted.distance_m == pytest.approx(full.distance_m, abs=1e-9)
    assert full.distance_m <= math.hypot(dy, dz) + 1e-9


def test_bad_waypoints_are_refused():
    with pytest.raises(PathError, match="two distinct"):
        PathCurve.from_waypoints("p", [(0, 0, 0), (0, 0, 0)])
    with pytest.raises(PathError, match="3 finite"):
        PathCurve.from_waypoints("p", [(0, 0, 0), (math.nan, 0, 0)])
