"""Gamepads through SDL, driven by SDL's virtual joystick (headless, no privileges)."""

from __future__ import annotations

import math

import pytest

from phast.devices import DeviceError, Fault, MappingError, get_kind, list_devices, open_device
from phast.devices.virtual import VirtualGamepad


class Clock:
    def __init__(self) -> None:
        self.t = 10.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def pad():
    with VirtualGamepad() as p:
        yield p


@pytest.fixture
def clock() -> Clock:
    return Clock()


def test_axes_arrive_normalised_with_the_radial_deadzone(pad):
    with open_device("gamepad") as dev:
        assert dev.api == "game-controller"
        assert dev.info.name == "Virtual Controller"
        pad.set_axis("lefty", -0.55)  # pushed forward (SDL's y points down)
        pad.set_axis("leftx", 0.05)
        s = dev.read()
        assert s.ok
        raw_y, raw_x = round(-0.55 * 32767) / 32767, round(0.05 * 32767) / 32767
        n = math.hypot(raw_x, raw_y)
        f = (n - 0.1) / 0.9 / n
        assert s.axes[0] == pytest.approx(-raw_y * f)  # forward → +x
        assert s.axes[1] == pytest.approx(-raw_x * f)  # right → −y
        assert s.axes[2:] == (0.0, 0.0, 0.0, 0.0)
        pad.set_axis("righty", -1.0)
        assert dev.read().axes[2] == pytest.approx(1.0)  # right stick up → +z
        # Rest noise inside the deadzone reads zero.
        for axis, value in (("leftx", 0.07), ("lefty", -0.07), ("righty", 0.09)):
            pad.set_axis(axis, value)
        assert dev.read().axes == (0.0,) * 6


def test_buttons_arrive_by_name(pad):
    with open_device("gamepad") as dev:
        assert dev.read().buttons == frozenset()
        pad.set_button("a", True)
        assert dev.read().buttons == frozenset({"mode"})
        pad.set_button("start", True)
        assert dev.read().buttons == frozenset({"mode", "stop"})
        pad.set_button("a", False)
        pad.set_button("start", False)
        pad.set_button("b", True)  # not mapped
        assert dev.read().buttons == frozenset()


def test_a_configured_clutch(pad, tmp_path):
    cfg = tmp_path / "pad.toml"
    cfg.write_text('[device.gamepad.buttons]\nclutch = "rightshoulder"\nstop = ["start", "back"]\n')
    with open_device("gamepad", config=cfg) as dev:
        pad.set_button("rightshoulder", True)
        pad.set_button("back", True)
        assert dev.read().buttons == frozenset({"clutch", "stop"})


def test_detaching_reports_disconnected_and_reattaching_resumes(pad):
    with open_device("gamepad") as dev:
        pad.set_axis("lefty", -1.0)
        assert dev.read().axes[0] == pytest.approx(1.0)
        pad.detach()
        s = dev.read()
        assert not s.connected and s.axes == (0.0,) * 6
        assert not dev.read().connected
        pad.attach()
        pad.set_axis("lefty", -0.5)
        s = dev.read()
        assert s.ok and s.axes[0] == pytest.approx((0.5 - 0.1) / 0.9, abs=1e-4)
        st = dev.stats()
        assert (st.dropouts, st.reconnects) == (1, 1)
        assert st.disconnected_reads == 2


def test_a_gamepad_plugged_in_after_start_is_picked_up():
    with open_device("gamepad", wait=True) as dev:
        assert not dev.read().connected
        with VirtualGamepad() as pad:
            pad.set_axis("leftx", -1.0)
            s = dev.read()
            assert s.ok and s.axes[1] == pytest.approx(1.0)  # left → +y
            assert dev.info.name == "Virtual Controller"


def test_gamepad_n_opens_the_n_th(pad):
    with VirtualGamepad("joystick", axes=4, buttons=2, name="Second Stick") as second:
        with open_device("gamepad:1") as dev:
            assert dev.info.name == "Second Stick"
            assert dev.api == "joystick"
            second.set_axis(1, -1.0)
            assert dev.read().axes[0] == pytest.approx(1.0)
        with pytest.raises(DeviceError, match=r"only 2 gamepad\(s\) connected"):
            open_device("gamepad:2")
    with pytest.raises(DeviceError, match="N must be a number"):
        open_device("gamepad:x")


def test_a_joystick_sdl_does_not_know_uses_the_joystick_api_and_its_hats():
    with VirtualGamepad("joystick", axes=3, buttons=2, hats=1, name="Cheap Stick") as stick:
        with open_device("gamepad") as dev:
            assert dev.info.axes == ("axis0", "axis1", "axis2")
            assert dev.info.buttons == ("button0", "button1", "hat0up", "hat0down", "hat0left", "hat0right")
            stick.set_axis(2, -1.0)
            stick.set_button(0, True)
            s = dev.read()
            assert s.axes[2] == pytest.approx(1.0)
            assert s.buttons == frozenset({"mode"})
        hat_mapping = get_kind("gamepad").defaults.with_changes(
            axes=("axis1", "axis0", "", "", "", ""), sticks=(("axis0", "axis1"),),
            buttons=(("stop", "hat0down"),), where="test")
        with open_device("gamepad", mapping=hat_mapping) as dev:
            stick.set_hat(0, 4)
            assert dev.read().buttons == frozenset({"stop"})


def test_a_stuck_stick_is_flagged_and_recovers(pad, clock):
    with open_device("gamepad", clock=clock) as dev:
        pad.set_axis("lefty", -0.5)
        assert dev.read().ok
        clock.t += 6.0
        s = dev.read()
        assert s.fault is Fault.STUCK and s.axes == (0.0,) * 6
        pad.set_axis("lefty", -0.52)
        assert dev.read().ok
        assert dev.stats().stuck == 1
        # Held against its stop for a long time is a person, not a fault.
        pad.set_axis("lefty", -1.0)
        dev.read()
        clock.t += 60.0
        assert dev.read().ok


def test_no_gamepad_is_a_clear_error():
    with pytest.raises(DeviceError, match="no gamepad connected: plug one in"):
        open_device("gamepad")


def test_the_mapping_is_checked_against_the_device_with_its_location(pad, tmp_path):
    cfg = tmp_path / "pad.toml"
    cfg.write_text('[device.gamepad]\naxes = ["lefty", "leftx", "axis7", "", "", ""]\n')
    with pytest.raises(MappingError) as err:
        open_device("gamepad", config=cfg)
    message = str(err.value)
    assert str(cfg) in message and "axes[2] (uz)" in message and "'axis7'" in message
    assert "leftx, lefty" in message  # what the device has instead
    cfg.write_text('[device.gamepad.buttons]\nmode = "triangle"\n')
    with pytest.raises(MappingError, match=r"buttons.mode: .*no button 'triangle'"):
        open_device("gamepad", config=cfg)


def test_list_devices_shows_connected_gamepads():
    before = [d for d in list_devices() if d.kind == "gamepad"]
    with VirtualGamepad():
        now = [d for d in list_devices() if d.kind == "gamepad"]
        assert len(now) == len(before) + 1
        new = now[-1]
        assert new.spec == f"gamepad:{len(before)}"
        assert new.name == "Virtual Controller"
        assert "lefty" in new.axes and "start" in new.buttons
        assert new.to_json()["axes"] == list(new.axes)
    assert len([d for d in list_devices() if d.kind == "gamepad"]) == len(before)
