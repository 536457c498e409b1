"""What a virtual participant adds to one trial, drawn from the trial's seed (docs/design.md §8).

Each from its own stream of the seed (11-15), so none depends on the controller: the errors of
the participant's perception (handed to the task's plan as settings), the durations and
failures of its mode switches, the times of unmeant switches and the tick intervals of its
attention lapses. A built-in preset draws nothing of it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from phast.inputs.noise import intervals, stream
from phast.inputs.presets import OperatorPreset

SWITCH_DRAWS = 256
"""Mode switches with a drawn duration and failure per trial (more than any trial makes;
later switches take the interface's fixed time and always take)."""

PERCEPTION_SETTINGS = ("seen_offset_x_m", "seen_offset_y_m", "seen_offset_z_m", "fill_error",
                       "onset_error_deg")
"""Plan settings a participant's perception errors are handed to the task's plan as (only
when the participant has them): the error of the seen target position (m, world frame), the
relative error of a judged fill, the error of a judged onset (deg)."""


def person_settings(preset: OperatorPreset, seed: int) -> tuple[tuple[str, float], ...]:
    """The plan settings of a participant's perception errors in the trial of ``seed``: the
    seen offset of the target (m, world frame; larger in depth, along x), the relative error
    of a judged fill, the error of a judged onset (deg); empty for a preset without them."""
    p = preset
    settings: list[tuple[str, float]] = []
    lat, depth = p.perception_sigma_m
    if lat > 0.0 or depth > 0.0:
        e = stream(seed, 11).standard_normal(3)
        settings += [("seen_offset_x_m", float(depth * e[0])),
                     ("seen_offset_y_m", float(lat * e[1])),
                     ("seen_offset_z_m", float(lat * e[2]))]
    if p.fill_sigma > 0.0 or p.onset_sigma_deg > 0.0:
        judge = stream(seed, 12).standard_normal(2)
        if p.fill_sigma > 0.0:
            settings.append(("fill_error", float(p.fill_sigma * judge[0])))
        if p.onset_sigma_deg > 0.0:
            settings.append(("onset_error_deg", float(p.onset_sigma_deg * judge[1])))
    return tuple(settings)


def plan_settings(preset: OperatorPreset, seed: int,
                  known: Iterable[str]) -> dict[str, float]:
    """The settings a trial's plan gets: the preset's own, and the participant's perception
    errors (:func:`person_settings`) that the task's plan has (``known``: a plan that judges
    no fill takes no fill error)."""
    names = set(known)
    return dict(preset.plan) | {k: v for k, v in person_settings(preset, seed) if k in names}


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
    """The draws of a trial of ``n`` ticks of period ``dt`` (streams 13-15); the switches'
    only when ``switches`` (a modal interface whose switches are the operator's)."""
    p = preset
    durations: np.ndarray | None = None
    fails: np.ndarray | None = None
    if switches:
        median, sigma = p.switch_time_s
        durations = np.full(SWITCH_DRAWS, median)
        fails = np.zeros(SWITCH_DRAWS, dtype=np.bool_)
        if sigma > 0.0 or p.wrong_mode_p > 0.0:
            g = stream(seed, 13)
            if sigma > 0.0:
                durations = median * np.exp(sigma * g.standard_normal(SWITCH_DRAWS))
            if p.wrong_mode_p > 0.0:
                fails = g.uniform(size=SWITCH_DRAWS) < p.wrong_mode_p
    t_end = n * dt
    spurious: list[float] = []
    if p.spurious_switch_hz > 0.0:
        g = stream(seed, 14)
        t = g.exponential(1.0 / p.spurious_switch_hz)
        while t < t_end:
            spurious.append(float(t))
            t += g.exponential(1.0 / p.spurious_switch_hz)
    lapses = intervals(stream(seed, 15), n, dt, p.lapse_rate_hz, lognormal_s=p.lapse_s)
    return TrialPerson(durations, fails, tuple(spurious), tuple(lapses))
