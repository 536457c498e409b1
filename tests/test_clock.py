"""Pacing of the loop: real time on absolute deadlines (phast.runtime.clock)."""

from __future__ import annotations

import pytest

from phast.runtime import clock as clock_module
from phast.runtime.clock import RealTimeClock


def test_realtime_clock_counts_missed_deadlines(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(clock_module.time, "perf_counter", lambda: now[0])

    def sleep(s: float) -> None:
        now[0] += s

    monkeypatch.setattr(clock_module.time, "sleep", sleep)
    clock = RealTimeClock(0.01, spin_s=0.0)
    clock.start()
    clock.wait(0)  # on time
    now[0] += 0.004  # work shorter than the period
    clock.wait(1)
    assert now[0] == pytest.approx(100.01) and clock.missed == 0
    now[0] += 0.025  # work overran two periods
    clock.wait(2)
    assert clock.missed == 1
    clock.wait(3)  # still late: the grid is kept, no catching up by sleeping
    assert clock.missed == 2
    clock.wait(5)
    assert now[0] == pytest.approx(100.05) and clock.missed == 2
