"""The input stage: validate, deadband and watch every sample before it reaches a tree.

A *sample* is ``(t_s, values)``: the time it was produced (seconds from the trial's start)
and its components, 3 (linear) or 6 (linear then angular), each normalised to [-1, 1] in the
world frame (docs/design.md §3.4).

Per tick, :meth:`InputStage.update` takes the samples that arrived since the last tick:

* a sample of the wrong length, with a non-finite component, or with a component outside
  [-1, 1] is **rejected** (counted in ``rejected``); until a valid sample arrives the stage
  reports *hold*, and the robot holds instead of moving on it;
* a valid sample goes through a **radial deadband** (separately on the linear and angular
  parts): magnitudes up to ``deadband`` become zero, magnitudes between it and 1 are
  rescaled linearly onto (0, 1) (no jump at the edge), and magnitudes of 1 or more pass
  unchanged, so every component stays within [-1, 1];
* the newest valid sample is used until it is older than ``timeout_s`` (the **watchdog**);
  then the stage reports *hold* (counted in ``stale_ticks``) until a fresh sample arrives;
* a sample without components (:data:`~phast.inputs.base.HOLD`) is its source saying *hold
  now* (a device unplugged, a dead-man switch let go): the stage holds until a valid sample
  arrives, counting it in ``source_holds``, not as rejected.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from phast.arith.stages import components_valid, radial_deadband, stale
from phast.inputs.base import Sample


class InputStage:
    """Validation, deadband and watchdog (see the module docstring)."""

    __slots__ = (
        "_stale",
        "_t",
        "_u",
        "_zero",
        "accepted",
        "deadband",
        "dims",
        "rejected",
        "source_holds",
        "stale_ticks",
        "timeout_s",
    )

    def __init__(self, deadband: float = 0.05, timeout_s: float = 0.25,
                 dims: Iterable[int] = (3, 6)) -> None:
        if not 0.0 <= deadband < 1.0:
            raise ValueError("deadband must be in [0, 1)")
        if not timeout_s > 0.0:
            raise ValueError("timeout_s must be positive")
        self.deadband = float(deadband)
        self.timeout_s = float(timeout_s)
        self.dims = frozenset(dims)
        self.rejected = 0
        self.accepted = 0
        self.stale_ticks = 0
        self.source_holds = 0
        self._zero = (0.0, 0.0, 0.0)
        self._u: tuple[float, ...] | None = None
        self._t = -math.inf
        self._stale = False

    @property
    def stale(self) -> bool:
        """Whether the last :meth:`update` held because the newest sample was too old."""
        return self._stale

    def valid(self, values: Sequence[float]) -> bool:
        """Right length, every component finite and within [-1, 1]."""
        n = len(values)
        return n in self.dims and components_valid(values, 0, n)

    def filter(self, values: Sequence[float]) -> tuple[float, ...]:
        """The radial deadband on the linear (and angular) part of a valid sample."""
        db = self.deadband
        out: tuple[float, ...] = radial_deadband(values[0], values[1], values[2], db)
        if len(values) == 6:
            out = out + radial_deadband(values[3], values[4], values[5], db)
        return out

    def update(self, t: float, samples: Iterable[Sample]) -> tuple[tuple[float, ...], bool]:
        """Take the samples that arrived; return ``(u, ok)``. ``ok`` False means hold."""
        for ts, values in samples:
            try:
                good = self.valid(values)
            except TypeError:
                good = False
            if good:
                self._u = self.filter(values)
                self._t = float(ts)
                self.accepted += 1
            elif values is not None and len(values) == 0:
                self.source_holds += 1
                self._u = None
            else:
                self.rejected += 1
                self._u = None
        u = self._u
        if u is None:
            self._stale = False
            return self._zero, False
        if stale(t, self._t, self.timeout_s):
            self.stale_ticks += 1
            self._stale = True
            return self._zero, False
        self._stale = False
        return u, True
