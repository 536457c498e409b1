"""HoldUpright (phast.palette.upright): the tilt never grows past the limit."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast.geometry import IDENTITY_QUAT, Pose, quat_from_axis_angle, quat_mul, tilt_rad
from phast.palette import Direct, HoldUpright
from phast.world import World, WorldObject


def tilted(a: float, t: float):
    return quat_from_axis_angle((math.cos(a), math.sin(a), 0.0), t)


@settings(max_examples=300, deadline=None)
@given(st.floats(0.5, 60.0), st.floats(0, 2 * math.pi), st.floats(0.0, math.pi),
       st.floats(0, 2 * math.pi), st.floats(-math.pi, math.pi), st.floats(0, 2 * math.pi))
def test_hold_upright_keeps_the_tilt_within_the_limit(max_tilt, a0, t0, a1, t1, yaw):
    start = Pose((0.0, 0.0, 0.0), quat_mul(tilted(a0, t0),
                                           quat_from_axis_angle((0, 0, 1), yaw)))
    w = World([WorldObject("cup", start)], grasped="cup")
    hold = HoldUpright(object="cup", max_tilt=max_tilt).compile(w)
    proposed = Pose((0.1, 0.0, 0.0), quat_mul(tilted(a1, t1), start.quat))
    out = hold(proposed, (0.0, 0.0, 0.0), 0.01)
    limit = max(math.radians(max_tilt), tilt_rad(start.quat))
    assert tilt_rad(out.quat) <= limit + 1e-6
    assert out.position == proposed.position
    if tilt_rad(proposed.quat) <= limit:
        assert out is proposed


def test_it_removes_only_the_tilt_past_the_limit():
    w = World([WorldObject("cup", Pose((0, 0, 0), IDENTITY_QUAT))], grasped="cup")
    move = Direct(object="cup", rate=30.0).compile(w)
    hold = HoldUpright(object="cup", max_tilt=5.0).compile(w)
    pose = w.get("cup").pose
    for _ in range(100):  # 30 deg/s about x for 1 s
        pose = hold(move(pose, (0, 0, 0, 1.0, 0, 0), 0.01), (0, 0, 0), 0.01)
        w.get("cup").pose = pose
    assert math.degrees(tilt_rad(pose.quat)) == pytest.approx(5.0, abs=1e-6)
    # Turning about the vertical is kept.
    turned = hold(move(pose, (0, 0, 0, 0, 0, 1.0), 0.5), (0, 0, 0), 0.5)
    assert math.degrees(tilt_rad(turned.quat)) == pytest.approx(5.0, abs=1e-6)
