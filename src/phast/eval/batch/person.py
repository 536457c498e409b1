"""What virtual participants add to a batch's trials (:mod:`phast.inputs.person`: each trial's
draws, as the reference engine's operator draws them), one row per trial, as the kernels read
them: :class:`PersonArrays`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from phast.inputs.person import SWITCH_DRAWS, TrialPerson


class PersonArrays(NamedTuple):
    """A batch's participant draws, one row per trial (what the kernels read).

    ``switch_s`` ``[i, j]`` the duration (s) of trial ``i``'s switch ``j`` and ``switch_fail``
    whether it fails to take (``SWITCH_DRAWS`` columns, or one when no trial's interface
    switches the operator's way); ``spurious_s`` ``[i, j]`` the time (s) of its ``j``-th
    unmeant switch, ``n_spurious`` ``[i]`` how many; ``lapses`` ``[i, j] = (a, b)`` its
    ``j``-th lapse's ticks, ``n_lapses`` ``[i]`` how many.
    """

    switch_s: np.ndarray
    switch_fail: np.ndarray
    spurious_s: np.ndarray
    n_spurious: np.ndarray
    lapses: np.ndarray
    n_lapses: np.ndarray


def person_arrays(people: Sequence[TrialPerson]) -> PersonArrays:
    """The draws of a batch's trials as :class:`PersonArrays`."""
    n = len(people)
    k = SWITCH_DRAWS if any(p.switch_s is not None for p in people) else 1
    switch_s = np.zeros((n, k))
    switch_fail = np.zeros((n, k), dtype=np.bool_)
    n_spurious = np.array([len(p.spurious_s) for p in people], dtype=np.int64)
    n_lapses = np.array([len(p.lapses) for p in people], dtype=np.int64)
    spurious_s = np.zeros((n, max(1, int(n_spurious.max(initial=0)))))
    lapses = np.zeros((n, max(1, int(n_lapses.max(initial=0))), 2), dtype=np.int64)
    for i, p in enumerate(people):
        if p.switch_s is not None and p.switch_fail is not None:
            switch_s[i] = p.switch_s
            switch_fail[i] = p.switch_fail
        if p.spurious_s:
            spurious_s[i, :len(p.spurious_s)] = p.spurious_s
        if p.lapses:
            lapses[i, :len(p.lapses)] = p.lapses
    return PersonArrays(switch_s, switch_fail, spurious_s, n_spurious, lapses, n_lapses)
