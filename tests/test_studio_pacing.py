"""Real-time pacing of studio runs, with pause (phast.studio.pacing), on a fake clock."""

from __future__ import annotations

import threading
import time

import pytest

from phast.studio.pacing import Pacer


class FakePacer(Pacer):
    """A pacer whose clock is a number that its waits advance."""

    def __init__(self) -> None:
        self.now = 0.0
        super().__init__(clock=lambda: self.now)
        self.waits: list[float | None] = []
        self._dt = 0.01

    def _wait(self, timeout_s: float | None) -> None:
        self.waits.append(timeout_s)
        if timeout_s is None:
            super()._wait(5.0)  # paused: block (for real) until resumed
        else:
            self.now += timeout_s


def test_each_tick_waits_for_its_absolute_deadline():
    p = FakePacer()
    p._t0 = 0.0
    for k in range(1, 4):
        p.wait_for(k * 0.01)
        p.now += 0.002  # the next tick's work
    assert p.waits == pytest.approx([0.01, 0.008, 0.008])
    assert p.now == pytest.approx(0.032) and p.missed == 0


def test_a_late_tick_goes_at_once_and_counts_as_missed():
    p = FakePacer()
    p.now = 0.05
    p.wait_for(0.01)
    assert p.waits == [] and p.missed == 1 and p.max_late_s == pytest.approx(0.04)
    p.wait_for(0.02)  # caught up with: no wait, the grid stays
    assert p.waits == [] and p.missed == 2


def test_a_stall_moves_the_grid_rather_than_rushing_through_the_missed_ticks():
    p = FakePacer()
    p.now = 1.01  # tick 1 came back a second late
    p.wait_for(0.01)
    assert p.stalls == 1 and p.missed == 0 and p.waits == []
    p.wait_for(0.02)  # the next tick waits its period from there
    assert p.waits == pytest.approx([0.01]) and p.now == pytest.approx(1.02)


def test_paused_time_is_not_trial_time():
    p = FakePacer()
    p.wait_for(0.01)
    p.pause()
    done = threading.Event()
    worker = threading.Thread(target=lambda: (p.wait_for(0.02), done.set()))
    worker.start()
    while None not in p.waits:  # the worker is holding
        time.sleep(0.001)
    assert not done.is_set()
    p.now += 5.0  # five seconds paused
    p.resume()
    worker.join(5)
    assert done.is_set()
    # the deadline of trial time 0.02 moved by the pause: no catching up, nothing missed
    assert p.waits[-1] == pytest.approx(0.01) and p.missed == 0 and p.now == pytest.approx(5.02)


def test_release_ends_every_wait():
    p = FakePacer()
    p.pause()
    worker = threading.Thread(target=lambda: p.wait_for(100.0))
    worker.start()
    p.release()
    worker.join(5)
    assert not worker.is_alive()
    p.wait_for(1000.0)
    assert p.now == 0.0
