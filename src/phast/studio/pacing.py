"""Real-time pacing of a studio run, with pause: :class:`Pacer`.

A studio run is simulated tick by tick as fast as the computer goes, and the pacer — an
observer, called after every tick — holds the trial's thread until the wall clock has caught
up with the trial: after the tick that ends at trial time ``t`` it waits until
``t0 + t + paused`` (``t0`` the wall time of the start, ``paused`` the time spent paused).
Deadlines are absolute, so lateness never accumulates into drift, as with
:class:`~phast.runtime.clock.RealTimeClock`; a tick that comes back after the next deadline
counts as missed (``missed``), and the trial goes on at once. A tick later than
:data:`MAX_CATCH_UP_S` (the computer stalled: a slow first step, a busy machine) is a
*stall* (``stalls``): the grid moves by the delay, as for a pause, instead of the trial
rushing through the missed ticks — a person watching sees the scene stop, never jump.

:meth:`Pacer.pause` holds the trial's thread after the current tick until :meth:`resume`;
paused time is not trial time, so a paused trial neither moves nor catches up afterwards.
:meth:`Pacer.release` lets a paused or waiting trial go on at once (to be stopped).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from phast.runtime.observer import Observer, RunningTrial

MAX_CATCH_UP_S = 0.1
"""The most a run catches up at once after being late (s); beyond it the grid moves."""


class Pacer(Observer):
    """Holds a trial to wall-clock time; pause and resume (see the module docstring)."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self.clock = clock
        self._wake = threading.Event()
        self._paused = False
        self._released = False
        self._t0 = 0.0
        self._paused_s = 0.0
        self.missed = 0
        self.stalls = 0
        self.max_late_s = 0.0
        self._dt = 0.0

    @property
    def paused(self) -> bool:
        return self._paused

    def pause(self) -> None:
        self._paused = True
        self._wake.set()

    def resume(self) -> None:
        self._paused = False
        self._wake.set()

    def release(self) -> None:
        """No more waiting: the trial runs on as fast as it can (to be stopped)."""
        self._released = True
        self._paused = False
        self._wake.set()

    def on_start(self, trial: RunningTrial) -> None:
        self._dt = trial.config.dt
        self._t0 = self.clock()

    def on_tick(self, trial: RunningTrial) -> None:
        self.wait_for(trial.t)

    def wait_for(self, t: float) -> None:
        """Return when the wall clock reaches trial time ``t`` (s), holding while paused."""
        clock = self.clock
        wake = self._wake
        while not self._released:
            if self._paused:
                began = clock()
                while self._paused and not self._released:
                    self._wait(None)
                self._paused_s += clock() - began
                continue
            rest = self._t0 + self._paused_s + t - clock()
            if rest <= 0.0:
                late = -rest
                self.max_late_s = max(self.max_late_s, late)
                if late > MAX_CATCH_UP_S:
                    self.stalls += 1
                    self._paused_s += late
                elif late > self._dt:
                    self.missed += 1
                return
            self._wait(rest)
        wake.clear()

    def _wait(self, timeout_s: float | None) -> None:
        """Sleep up to ``timeout_s`` (``None``: until woken) or until pause, resume or
        release."""
        if self._wake.wait(timeout_s):
            self._wake.clear()

    def on_end(self, trial: RunningTrial, result: Any) -> None:
        self._released = True
