"""What a virtual participant adds to a batch trial (:func:`phast.inputs.operators.draw_person`),
in a form the kernels read with bounded memory.

The reference draws, per trial and each from its own stream of the seed (11-15): the errors of
the participant's perception (plan settings), the durations and failures of its mode switches,
the times of unmeant switches and a mask of the ticks in an attention lapse. The batch engine
draws the same streams in the same order, but only those the participant has (a built-in
preset draws nothing), and keeps the lapses as tick intervals ``[a, b)`` (like the drop-outs,
:mod:`phast.eval.batch.noise`) and the unmeant switches as a short array of times, each read
by a cursor in the trial's state. :class:`PersonArrays` holds a batch's draws, one row per
trial.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from phast.inputs.presets import OperatorPreset

SWITCH_DRAWS = 256
"""Mode switches with a drawn duration and failure per trial (``draw_person`` draws as many;
later switches take the interface's fixed time and always take)."""


def _gen(seed: int, stream: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), stream]))


def person_settings(preset: OperatorPreset, seed: int) -> tuple[tuple[str, float], ...]:
    """The plan settings of a participant's perception errors in the trial of ``seed``
    (``PersonDraw.settings``: the seen offset of the target in m, world frame, the relative
    error of a judged fill, the error of a judged onset in deg); empty for a preset without
    them."""
    p = preset
    settings: list[tuple[str, float]] = []
    lat, depth = p.perception_sigma_m
    if lat > 0.0 or depth > 0.0:
        e = _gen(seed, 11).standard_normal(3)
        settings += [("seen_offset_x_m", float(depth * e[0])),
                     ("seen_offset_y_m", float(lat * e[1])),
                     ("seen_offset_z_m", float(lat * e[2]))]
    if p.fill_sigma > 0.0 or p.onset_sigma_deg > 0.0:
        judge = _gen(seed, 12).standard_normal(2)
        if p.fill_sigma > 0.0:
            settings.append(("fill_error", float(p.fill_sigma * judge[0])))
        if p.onset_sigma_deg > 0.0:
            settings.append(("onset_error_deg", float(p.onset_sigma_deg * judge[1])))
    return tuple(settings)


@dataclass(frozen=True)
class TrialPerson:
    """One trial's draws: the switches' durations (s) and failures (``None``: the interface
    switches no modes the operator's way), the unmeant switches' times (s) and the lapses'
    tick intervals ``[a, b)``."""

    switch_s: np.ndarray | None
    switch_fail: np.ndarray | None
    spurious_s: tuple[float, ...]
    lapses: tuple[tuple[int, int], ...]


def draw_trial_person(preset: OperatorPreset, seed: int, n: int, dt: float,
                      switches: bool) -> TrialPerson:
    """The draws of a trial of ``n`` ticks of period ``dt`` (``draw_person``'s streams 13-15);
    the switches' only when ``switches`` (a modal interface whose switches are the
    operator's)."""
    p = preset
    durations: np.ndarray | None = None
    fails: np.ndarray | None = None
    if switches:
        median, sigma = p.switch_time_s
        durations = np.full(SWITCH_DRAWS, median)
        fails = np.zeros(SWITCH_DRAWS, dtype=np.bool_)
        if sigma > 0.0 or p.wrong_mode_p > 0.0:
            g = _gen(seed, 13)
            if sigma > 0.0:
                durations = median * np.exp(sigma * g.standard_normal(SWITCH_DRAWS))
            if p.wrong_mode_p > 0.0:
                fails = g.uniform(size=SWITCH_DRAWS) < p.wrong_mode_p
    t_end = n * dt
    spurious: list[float] = []
    if p.spurious_switch_hz > 0.0:
        g = _gen(seed, 14)
        t = g.exponential(1.0 / p.spurious_switch_hz)
        while t < t_end:
            spurious.append(float(t))
            t += g.exponential(1.0 / p.spurious_switch_hz)
    lapses: list[tuple[int, int]] = []
    if p.lapse_rate_hz > 0.0:
        g = _gen(seed, 15)
        t = g.exponential(1.0 / p.lapse_rate_hz)
        while t < t_end:
            length = p.lapse_s[0] * math.exp(p.lapse_s[1] * g.standard_normal())
            a = int(t / dt)
            b = min(n, int((t + length) / dt) + 1)
            if b > a:
                lapses.append((a, b))
            t += length + g.exponential(1.0 / p.lapse_rate_hz)
    return TrialPerson(durations, fails, tuple(spurious), tuple(lapses))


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
