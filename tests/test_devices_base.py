"""What every device does with its driver's readings: validation, faults, counters."""

from __future__ import annotations

import math

import pytest

from phast.devices import DISCONNECTED, Device, DeviceError, DeviceInfo, Fault, Mapping, RawReading


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class Scripted(Device):
    """A device whose driver readings a test sets one by one."""

    kind = "scripted"
    raw_limit = 2.0

    def __init__(self, clock: Clock, mapping: Mapping | None = None) -> None:
        info = DeviceInfo("scripted", "scripted", "Scripted", ("a", "b", "c", "junk"), ("go", "halt"))
        mapping = mapping or Mapping(axes=("a", "b", "c", "", "", ""), sticks=(("a", "b"),),
                                     buttons=(("clutch", "go"), ("stop", "halt")), stuck_s=5.0)
        super().__init__(info, mapping, clock=clock)
        self.next: RawReading | None = None
        self.closed = 0

    def _poll(self) -> RawReading | None:
        return self.next

    def _close(self) -> None:
        self.closed += 1


@pytest.fixture
def clock() -> Clock:
    return Clock()


def test_a_good_reading_becomes_a_sample(clock):
    dev = Scripted(clock)
    dev.next = RawReading((0.0, 0.5, 0.0, 0.0), 0b01)
    s = dev.read()
    assert s is not None and s.ok
    assert s.t == 100.0
    assert s.axes[:3] == pytest.approx((0.0, (0.5 - 0.1) / 0.9, 0.0))
    assert s.buttons == frozenset({"clutch"})
    assert dev.stats().samples == 1


def test_nothing_new_reads_none(clock):
    dev = Scripted(clock)
    assert dev.read() is None
    assert dev.stats().samples == 0
    assert dev.stats().last_input_t is None


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 2.5, -7.0])
def test_non_finite_or_out_of_range_values_are_rejected(clock, bad):
    dev = Scripted(clock)
    dev.next = RawReading((0.3, bad, 0.0, 0.0), 0b10)
    s = dev.read()
    assert s is not None and s.connected and not s.ok
    assert s.fault is Fault.REJECTED
    assert s.axes == (0.0,) * 6
    assert s.buttons == frozenset({"stop"})  # a stop button still counts on a bad reading
    assert dev.stats().rejected == 1
    assert dev.stats().samples == 0


def test_values_between_one_and_the_raw_limit_are_saturation(clock):
    dev = Scripted(clock)
    dev.next = RawReading((1.8, 0.0, 0.0, 0.0), 0)
    s = dev.read()
    assert s.ok and s.axes[0] == pytest.approx(1.0)


def test_a_bad_axis_nothing_uses_is_ignored(clock):
    dev = Scripted(clock)
    dev.next = RawReading((0.0, 0.0, 0.0, math.nan), 0)
    assert dev.read().ok


def test_a_short_or_malformed_reading_is_rejected(clock):
    dev = Scripted(clock)
    dev.next = RawReading((0.0,), 0)
    assert dev.read().fault is Fault.REJECTED
    dev.next = RawReading(("x", 0.0, 0.0, 0.0), 0)
    assert dev.read().fault is Fault.REJECTED
    assert dev.stats().rejected == 2


def test_a_frozen_deflected_reading_becomes_stuck_and_recovers(clock):
    dev = Scripted(clock)
    dev.next = RawReading((0.0, 0.5, 0.0, 0.0), 0)
    assert dev.read().ok
    clock.t += 4.9
    assert dev.read().ok
    clock.t += 0.2  # 5.1 s without any change
    s = dev.read()
    assert s.fault is Fault.STUCK and s.axes == (0.0,) * 6 and s.connected
    assert dev.stats().stuck == 1
    dev.next = RawReading((0.0, 0.5001, 0.0, 0.0), 0)
    assert dev.read().ok


def test_a_saturated_or_centred_reading_never_counts_as_stuck(clock):
    dev = Scripted(clock)
    for values in ((0.0, 1.0, 0.0, 0.0), (0.0, 0.02, 0.0, 0.0)):
        dev.next = RawReading(values, 0)
        dev.read()
        clock.t += 60.0
        assert dev.read().ok


def test_stuck_check_off_with_zero(clock):
    dev = Scripted(clock, Mapping(axes=("a", "", "", "", "", ""), stuck_s=0.0))
    dev.next = RawReading((0.5, 0.0, 0.0, 0.0), 0)
    dev.read()
    clock.t += 60.0
    assert dev.read().ok


def test_disconnect_counts_one_dropout_and_reconnect(clock):
    dev = Scripted(clock)
    dev.next = RawReading((0.0, 0.5, 0.0, 0.0), 0b01)
    dev.read()
    dev.next = DISCONNECTED
    for _ in range(3):
        s = dev.read()
        assert not s.connected and not s.ok
        assert s.axes == (0.0,) * 6 and s.buttons == frozenset()
    assert not dev.connected
    dev.next = RawReading((0.0, 0.5, 0.0, 0.0), 0)
    assert dev.read().ok
    st = dev.stats()
    assert (st.dropouts, st.reconnects, st.disconnected_reads) == (1, 1, 3)


def test_close_is_idempotent_and_reading_after_it_is_an_error(clock):
    dev = Scripted(clock)
    with dev:
        pass
    dev.close()
    assert dev.closed == 1
    with pytest.raises(DeviceError, match="closed"):
        dev.read()


def test_stats_serialise(clock):
    dev = Scripted(clock)
    assert set(dev.stats().to_json()) == {"samples", "rejected", "stuck", "dropouts", "reconnects",
                                          "disconnected_reads", "last_input_t"}
