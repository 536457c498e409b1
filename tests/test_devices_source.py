"""A device as a trial's input: holds, stop, clutch, the mode button, notices and counts."""

from __future__ import annotations

import pytest

from phast.devices import DISCONNECTED, Device, DeviceError, DeviceInfo, Mapping, RawReading
from phast.devices.source import ROTATE, TRANSLATE, DeviceSource, StopSignal
from phast.inputs.base import HOLD, InputEnded, InputError


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class Hand(Device):
    """A scripted device: two stick axes, an up/down axis, and buttons."""

    kind = "hand"

    def __init__(self, clutch: bool = False) -> None:
        buttons = [("mode", "m"), ("stop", "s")] + ([("clutch", "c")] if clutch else [])
        super().__init__(DeviceInfo("hand:0", "hand", "Test Hand", ("x", "y", "z"), ("m", "s", "c")),
                         Mapping(axes=("x", "y", "z", "", "", ""), deadzone=0.0, buttons=buttons,
                                 stuck_s=0.0), clock=Clock())
        self.next: RawReading | None = RawReading((0.0, 0.0, 0.0), 0)
        self.fail = False

    def _poll(self) -> RawReading | None:
        if self.fail:
            raise DeviceError("the driver crashed")
        return self.next

    def set(self, x=0.0, y=0.0, z=0.0, buttons=0) -> None:
        self.next = RawReading((x, y, z), buttons)


class View:
    def __init__(self, interface: str) -> None:
        self.interface = interface


M, S, C = 1, 2, 4


def source(interface="assisted", clutch=False):
    hand = Hand(clutch)
    src = DeviceSource(hand)
    src.start(View(interface), 0)
    return hand, src


def test_a_good_sample_is_the_input_at_the_ticks_time():
    hand, src = source()
    hand.set(0.5, -0.25, 1.0)
    assert src.read(0.37) == ((0.37, (0.5, -0.25, 1.0)),)
    assert src.state == "ok"


def test_disconnecting_holds_in_the_same_tick_and_says_so():
    hand, src = source()
    hand.set(1.0)
    src.read(0.0)
    hand.next = DISCONNECTED
    assert src.read(0.01) == ((0.01, HOLD),)
    assert src.read(0.02) == ((0.02, HOLD),)
    hand.set(1.0)
    assert src.read(0.03) == ((0.03, (1.0, 0.0, 0.0)),)
    assert [text for _, text in src.notices] == ["hand:0 disconnected: holding until it is back",
                                                 "hand:0 is back"]
    summary = src.summary()
    assert summary["dropouts"] == 1 and summary["reconnects"] == 1
    assert summary["holds"]["disconnected"] == 2


def test_bad_input_holds():
    hand, src = source()
    hand.set(float("nan"))
    assert src.read(0.0) == ((0.0, HOLD),)
    assert src.state == "rejected"
    assert src.summary()["rejected"] == 1 and src.summary()["holds"]["fault"] == 1


def test_the_stop_button_ends_the_trial_when_pressed():
    hand, src = source()
    hand.set(buttons=S)  # held from the start: not a press
    src.read(0.0)
    hand.set()
    src.read(0.01)
    hand.set(buttons=S)
    with pytest.raises(InputEnded, match="stopped with the hand:0 stop button"):
        src.read(0.02)


def test_a_stop_signal_ends_the_trial_with_its_reason():
    hand, src = source()
    stop = StopSignal()
    src = DeviceSource(hand, stop=stop)
    src.read(0.0)
    stop.set("stopped with Ctrl-C")
    stop.set("something else")  # the first reason stays
    with pytest.raises(InputEnded, match="stopped with Ctrl-C"):
        src.read(0.01)


def test_the_clutch_is_a_dead_man_switch():
    hand, src = source(clutch=True)
    assert src.clutch
    hand.set(1.0)
    assert src.read(0.0) == ((0.0, HOLD),)
    hand.set(1.0, buttons=C)
    assert src.read(0.01) == ((0.01, (1.0, 0.0, 0.0)),)
    hand.set(1.0)
    assert src.read(0.02) == ((0.02, HOLD),)
    assert src.summary()["holds"]["clutch"] == 2
    assert "clutch let go: holding (hold the clutch to move)" in [t for _, t in src.notices]


def test_the_mode_button_switches_the_stick_to_rotation_in_direct_teleoperation():
    hand, src = source("modal")
    hand.set(0.5, 0.0, -0.5)
    assert src.read(0.0) == ((0.0, (0.5, 0.0, -0.5, 0.0, 0.0, 0.0)),)
    hand.set(buttons=M)  # the hand leaves the stick for the button
    src.read(0.1)
    assert src.mode == ROTATE and src.mode_switches == 1
    hand.set()  # released, not yet moving
    src.read(0.3)
    hand.set(0.0, 0.4, 0.0)  # moving again, now rotating about y
    assert src.read(0.6) == ((0.6, (0.0, 0.0, 0.0, 0.0, 0.4, 0.0)),)
    hand.set(0.0, 0.4, 0.0, buttons=M)  # held: one switch only
    src.read(0.7)
    src.read(0.8)
    assert src.mode == TRANSLATE and src.mode_switches == 2
    summary = src.summary()
    assert summary["mode_switches"] == 2
    assert summary["mode_switch_s"] == pytest.approx(0.5 + 0.0)  # 0.1 → 0.6, then moving at once
    assert summary["mode_switch_share"] == pytest.approx(0.5 / 0.8)


def test_the_mode_button_does_nothing_for_an_assisted_controller():
    hand, src = source("assisted")
    hand.set(0.5, buttons=M)
    assert src.read(0.0) == ((0.0, (0.5, 0.0, 0.0)),)
    assert src.mode_switches == 0


def test_a_device_that_sends_nothing_gives_no_samples_and_a_notice():
    hand, src = source()
    hand.next = None
    assert src.read(0.5) == ()
    assert src.read(1.5) == ()
    assert [t for t, _ in src.notices] == [1.5]
    assert "nothing from hand:0 yet" in src.notices[0][1]
    assert src.summary()["sent_nothing"]


def test_a_failing_driver_ends_the_trial_as_an_input_error():
    hand, src = source()
    hand.fail = True
    with pytest.raises(InputError, match="the driver crashed"):
        src.read(0.0)
