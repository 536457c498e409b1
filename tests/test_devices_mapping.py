"""The mapping maths: radial deadzone, expo, order, inversion, scale."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from phast.devices import Mapping, MappingError

STICK = ("sx", "sy")
DEVICE_AXES = ("sx", "sy", "t")


def compiled(**changes):
    base = dict(axes=("sy", "sx", "t", "", "", ""), sticks=(STICK,), deadzone=0.1)
    base.update(changes)
    return Mapping(**base).compile(DEVICE_AXES, ("b0", "b1"))


def test_inside_the_radial_deadzone_reads_zero():
    cm = compiled()
    # Each component alone is below 0.1, but the magnitude is what counts.
    assert cm.apply((0.06, 0.06, 0.0)) == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    ux, uy, *_ = cm.apply((0.08, 0.08, 0.0))  # |v| = 0.113 > 0.1
    assert ux > 0.0 and uy > 0.0


def test_radial_deadzone_rescales_the_magnitude_and_keeps_the_direction():
    cm = compiled()
    sx, sy = 0.3, -0.4  # |v| = 0.5
    ux, uy, *_ = cm.apply((sx, sy, 0.0))
    m = (0.5 - 0.1) / 0.9
    assert math.hypot(ux, uy) == pytest.approx(m)
    assert math.atan2(ux, uy) == pytest.approx(math.atan2(sy, sx))  # ux ← sy, uy ← sx


def test_no_jump_at_the_deadzone_edge_and_full_at_full_deflection():
    cm = compiled()
    assert cm.apply((0.1001, 0.0, 0.0))[1] == pytest.approx(0.0, abs=1e-3)
    assert cm.apply((1.0, 0.0, 0.0))[1] == pytest.approx(1.0)
    # A square gate's corner (|v| = √2) saturates to magnitude 1, same direction.
    ux, uy, *_ = cm.apply((1.0, 1.0, 0.0))
    assert math.hypot(ux, uy) == pytest.approx(1.0)
    assert ux == pytest.approx(uy)


def test_an_axis_in_no_stick_gets_its_own_deadzone():
    cm = compiled()
    assert cm.apply((0.0, 0.0, 0.05))[2] == 0.0
    assert cm.apply((0.0, 0.0, -0.55))[2] == pytest.approx(-0.5)


def test_expo_softens_the_centre_and_keeps_the_ends():
    linear = compiled()
    curved = compiled(expo=0.5)
    small = (0.0, 0.0, 0.3)
    assert 0.0 < curved.apply(small)[2] < linear.apply(small)[2]
    assert curved.apply((0.0, 0.0, 1.0))[2] == pytest.approx(1.0)
    m = (0.3 - 0.1) / 0.9
    assert curved.apply(small)[2] == pytest.approx(0.5 * m + 0.5 * m**3)


def test_invert_scale_and_clipping():
    cm = compiled(invert={"ux"}, scale=(0.5, 2.0, 1.0, 1.0, 1.0, 1.0))
    ux, uy, *_ = cm.apply((1.0, 1.0, 0.0))
    assert ux == pytest.approx(-0.5 * math.sqrt(0.5))
    assert uy == 1.0  # 2 · 0.707 clipped to the unit range
    cm2 = compiled(scale=4.0)
    assert cm2.apply((0.0, 0.0, 1.0))[2] == 1.0  # clipped to [-1, 1]


def test_undriven_axes_read_zero():
    cm = compiled()
    assert cm.apply((1.0, 1.0, 1.0))[3:] == (0.0, 0.0, 0.0)


def test_names_are_resolved_against_the_device():
    with pytest.raises(MappingError, match=r"axes\[2\] \(uz\).*no axis 'zz'"):
        Mapping(axes=("sx", "sy", "zz", "", "", ""), where="my.toml").compile(DEVICE_AXES, ())
    with pytest.raises(MappingError, match=r"my.toml: buttons.mode: .*no button 'z' \(its buttons: b0, b1\)"):
        Mapping(axes=("sx", "", "", "", "", ""), buttons=(("mode", "z"),), where="my.toml").compile(
            DEVICE_AXES, ("b0", "b1"))


@pytest.mark.parametrize(("field", "value", "message"), [
    ("deadzone", 1.0, "deadzone"),
    ("deadzone", -0.1, "deadzone"),
    ("expo", 1.5, "expo"),
    ("scale", 0.0, "scale"),
    ("scale", (1.0, 1.0), "scale"),
    ("stuck_s", -1.0, "stuck_s"),
    ("invert", {"vx"}, "invert"),
    ("axes", ("a", "b"), "axes"),
    ("sticks", (("sx", "sy"), ("sy", "t")), "two sticks"),
])
def test_out_of_range_fields_are_refused(field, value, message):
    base = dict(axes=("sx", "", "", "", "", ""))
    base[field] = value
    with pytest.raises(MappingError, match=message):
        Mapping(**base)


def test_a_role_may_have_several_buttons():
    m = Mapping(axes=("sx", "", "", "", "", ""), buttons={"stop": ["b0", "b1"]})
    assert m.buttons_for("stop") == ("b0", "b1")
    assert m.with_button("stop").buttons_for("stop") == ()


finite = st.floats(min_value=-1.5, max_value=1.5, allow_nan=False)


@given(st.tuples(finite, finite, finite), st.floats(0.0, 0.95), st.floats(0.0, 1.0),
       st.floats(0.01, 4.0))
def test_outputs_always_within_unit_range(values, deadzone, expo, scale):
    cm = compiled(deadzone=deadzone, expo=expo, scale=scale)
    out = cm.apply(values)
    assert len(out) == 6
    assert all(-1.0 <= u <= 1.0 for u in out)


@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_stick_output_grows_with_deflection(a, b):
    cm = compiled(expo=0.3)
    lo, hi = sorted((a, b))
    assert cm.apply((0.0, lo, 0.0))[0] <= cm.apply((0.0, hi, 0.0))[0] + 1e-12
