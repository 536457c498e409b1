"""Time to success with failures censored at the time limit (docs/design.md §16).

A failed trial says only that success did not come before it ended: its time is right-
censored (at the time limit, or when it ended by a collision or an empty bottle, at that
time). The Kaplan–Meier estimate of the survival function ``S(t) = P(no success by t)``
(scipy's :func:`~scipy.stats.ecdf` of :class:`~scipy.stats.CensoredData`) gives the median
time to success: the smallest ``t`` with ``S(t) ≤ 1/2``; ``None`` when fewer than half the
trials succeed by the last event (the median is not reached). The median of the successes
alone would favour a controller that fails its hard trials.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def km_curve(times_s: Sequence[float], success: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    """The Kaplan–Meier step function of the time to success: event times (s) and ``1 − S``
    (the share succeeded by then) just after each, ascending."""
    t = np.asarray(times_s, dtype=float)
    ok = np.asarray(success, dtype=bool)
    if not ok.any():
        return np.zeros(0), np.zeros(0)
    # Imported here: scipy.stats takes a second to import, and the command line imports this
    # module for every command.
    from scipy.stats import CensoredData, ecdf

    data = CensoredData(uncensored=t[ok], right=t[~ok])
    res = ecdf(data)
    return np.asarray(res.sf.quantiles), 1.0 - np.asarray(res.sf.probabilities)


def km_median_s(times_s: Sequence[float], success: Sequence[bool]) -> float | None:
    """The Kaplan–Meier median time to success (s), ``None`` if not reached."""
    q, done = km_curve(times_s, success)
    for t, f in zip(q, done, strict=True):
        if f >= 0.5 - 1e-12:
            return float(t)
    return None
