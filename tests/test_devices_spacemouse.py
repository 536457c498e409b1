"""The SpaceMouse path, through pyspacemouse and easyhid, over a fake hidapi library."""

from __future__ import annotations

import sys

import easyhid.easyhid
import pytest

from fake_hid import FakeHidapi, FakeSpaceMouse, NoHidapi
from phast.devices import DeviceError, Fault, list_devices, open_device


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def mouse(monkeypatch):
    dev = FakeSpaceMouse()
    monkeypatch.setattr(easyhid.easyhid, "hidapi", FakeHidapi(dev))
    return dev


def test_it_opens_as_the_model_with_its_buttons(mouse):
    with open_device("spacemouse") as sm:
        assert sm.info.name == "SpaceNavigator"
        assert sm.info.axes == ("x", "y", "z", "roll", "pitch", "yaw")
        assert sm.info.buttons == ("LEFT", "RIGHT")
        assert mouse.open_count == 1


def test_translation_in_the_world_frame_with_the_deadzone(mouse):
    with open_device("spacemouse") as sm:
        mouse.move(y=-175)  # the cap pushed away from the person: forward, half way
        s = sm.read()
        assert s.ok
        assert s.axes[0] == pytest.approx((0.5 - 0.1) / 0.9)
        assert s.axes[1:] == pytest.approx((0.0,) * 5)
        mouse.move(x=-350, z=-350)  # left and lifted
        s = sm.read()
        assert s.axes[0] == 0.0
        assert s.axes[1] > 0.0 and s.axes[2] > 0.0
        assert s.axes[1] == pytest.approx(s.axes[2])
        mouse.move(x=20, y=-20, z=10)  # rest noise
        assert sm.read().axes[:3] == (0.0, 0.0, 0.0)


def test_rotation_is_right_handed_about_the_world_axes(mouse):
    with open_device("spacemouse") as sm:
        mouse.rotate(rz=350)  # HID: clockwise seen from above
        s = sm.read()
        assert s.axes[5] == pytest.approx(-1.0)
        assert s.axes[:5] == pytest.approx((0.0,) * 5)


def test_buttons_by_name(mouse):
    with open_device("spacemouse") as sm:
        mouse.press(0b01)
        assert sm.read().buttons == frozenset({"mode"})
        mouse.press(0b00)
        assert sm.read().buttons == frozenset()


def test_a_read_drains_every_queued_report(mouse):
    with open_device("spacemouse") as sm:
        for k in range(40):
            mouse.move(y=-5 * k)
        s = sm.read()
        assert not mouse.reports
        assert s.axes[0] == pytest.approx((195 / 350 - 0.1) / 0.9)  # the newest report


def test_a_corrupt_report_is_rejected(mouse):
    with open_device("spacemouse") as sm:
        mouse.move(x=32767)  # 94 times full deflection: not a person's push
        s = sm.read()
        assert s.fault is Fault.REJECTED and s.axes == (0.0,) * 6
        assert sm.stats().rejected == 1


def test_unplugging_and_plugging_back_in(mouse):
    clock = Clock()
    with open_device("spacemouse", clock=clock, reopen_s=0.5) as sm:
        mouse.move(y=-350)
        assert sm.read().ok
        mouse.plugged = False
        assert not sm.read().connected
        mouse.plugged = True
        clock.t = 0.3
        assert not sm.read().connected  # not yet time to try again
        clock.t = 0.6
        mouse.move(y=-350)
        s = sm.read()
        assert s.ok and s.axes[0] == pytest.approx(1.0)
        assert sm.stats().dropouts == 1 and sm.stats().reconnects == 1
        assert mouse.open_count == 2


def test_spacemouse_n_and_listing(monkeypatch):
    a = FakeSpaceMouse(path="/dev/hidraw-a")
    b = FakeSpaceMouse(path="/dev/hidraw-b")
    monkeypatch.setattr(easyhid.easyhid, "hidapi", FakeHidapi(a, b))
    found = [d for d in list_devices() if d.kind == "spacemouse"]
    assert [d.spec for d in found] == ["spacemouse:0", "spacemouse:1"]
    assert found[0].buttons == ("LEFT", "RIGHT")
    with open_device("spacemouse:1") as sm:
        assert (a.open_count, b.open_count) == (0, 1)
        b.move(z=-350)
        assert sm.read().axes[2] == pytest.approx(1.0)
    with pytest.raises(DeviceError, match="only 2 SpaceMouse"):
        open_device("spacemouse:2")


def test_no_spacemouse_connected(monkeypatch):
    monkeypatch.setattr(easyhid.easyhid, "hidapi", FakeHidapi())
    with pytest.raises(DeviceError, match="no SpaceMouse connected"):
        open_device("spacemouse")
    assert [d for d in list_devices() if d.kind == "spacemouse"] == []


def test_a_device_it_may_not_open(mouse):
    mouse.openable = False
    with pytest.raises(DeviceError, match="hidraw"):
        open_device("spacemouse")


def test_hidapi_missing(monkeypatch):
    monkeypatch.setattr(easyhid.easyhid, "hidapi", NoHidapi())
    with pytest.raises(DeviceError, match="apt-get install libhidapi-hidraw0"):
        open_device("spacemouse")
    assert [d for d in list_devices() if d.kind == "spacemouse"] == []


def test_the_extra_missing(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyspacemouse", None)
    with pytest.raises(DeviceError, match=r"pip install 'phast-teleop\[spacemouse\]'"):
        open_device("spacemouse")
