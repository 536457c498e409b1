"""A participant's draws (phast.inputs.person) against the distributions they are drawn from
(an oracle drawing the whole trial at once), and as the batch engine keeps them
(phast.eval.batch.person)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest

from phast.eval.batch.person import person_arrays
from phast.inputs.noise import stream
from phast.inputs.participants import draw_participant
from phast.inputs.person import SWITCH_DRAWS, draw_trial_person, person_settings
from phast.inputs.presets import PRESETS, OperatorPreset

DT = 0.01

BUSY = dataclasses.replace(PRESETS.get("bci"), name="busy", spurious_switch_hz=0.7,
                           lapse_rate_hz=0.5, lapse_s=(0.4, 0.8), wrong_mode_p=0.4,
                           switch_time_s=(0.7, 0.3))


def presets() -> list[OperatorPreset]:
    out = [PRESETS.get(n) for n in PRESETS.names()]
    out += [draw_participant(PRESETS.get(n), i, seed=11) for n in PRESETS.names()
            for i in range(3)]
    out += [BUSY, dataclasses.replace(BUSY, switch_time_s=(0.5, 0.0)),
            dataclasses.replace(BUSY, wrong_mode_p=0.0)]
    return out


@dataclass(frozen=True)
class Drawn:
    settings: tuple[tuple[str, float], ...]
    switch_s: tuple[float, ...]
    switch_fails: tuple[bool, ...]
    spurious_s: tuple[float, ...]
    lapsed: np.ndarray


def draw_person(p: OperatorPreset, seed: int, n: int, dt: float) -> Drawn:
    """The oracle: a trial's draws at once, each from its stream (11-15), a mask of lapses."""
    settings: list[tuple[str, float]] = []
    lat, depth = p.perception_sigma_m
    if lat > 0.0 or depth > 0.0:
        e = stream(seed, 11).standard_normal(3)
        settings += [("seen_offset_x_m", float(depth * e[0])),
                     ("seen_offset_y_m", float(lat * e[1])), ("seen_offset_z_m", float(lat * e[2]))]
    judge = stream(seed, 12).standard_normal(2)
    if p.fill_sigma > 0.0:
        settings.append(("fill_error", float(p.fill_sigma * judge[0])))
    if p.onset_sigma_deg > 0.0:
        settings.append(("onset_error_deg", float(p.onset_sigma_deg * judge[1])))
    median, sigma = p.switch_time_s
    g = stream(seed, 13)
    durations = median * np.exp(sigma * g.standard_normal(SWITCH_DRAWS)) if sigma > 0.0 \
        else np.full(SWITCH_DRAWS, median)
    fails = g.uniform(size=SWITCH_DRAWS) < p.wrong_mode_p
    spurious: list[float] = []
    if p.spurious_switch_hz > 0.0:
        g = stream(seed, 14)
        t = g.exponential(1.0 / p.spurious_switch_hz)
        while t < n * dt:
            spurious.append(float(t))
            t += g.exponential(1.0 / p.spurious_switch_hz)
    lapsed = np.zeros(n, dtype=bool)
    if p.lapse_rate_hz > 0.0:
        g = stream(seed, 15)
        t = g.exponential(1.0 / p.lapse_rate_hz)
        while t < n * dt:
            length = p.lapse_s[0] * math.exp(p.lapse_s[1] * g.standard_normal())
            lapsed[int(t / dt):min(n, int((t + length) / dt) + 1)] = True
            t += length + g.exponential(1.0 / p.lapse_rate_hz)
    return Drawn(tuple(settings), tuple(durations.tolist()), tuple(fails.tolist()),
                 tuple(spurious), lapsed)


def lapse_mask(lapses: tuple[tuple[int, int], ...], n: int) -> np.ndarray:
    mask = np.zeros(n, dtype=bool)
    for a, b in lapses:
        mask[a:b] = True
    return mask


@pytest.mark.parametrize("preset", presets(), ids=lambda p: p.name + p.description[-3:])
@pytest.mark.parametrize(("seed", "n"), [(0, 6001), (987654, 1201), (5, 3)])
def test_the_draws_are_the_distributions_draws(preset, seed, n):
    ref = draw_person(preset, seed, n, DT)
    assert person_settings(preset, seed) == ref.settings
    got = draw_trial_person(preset, seed, n, DT, switches=True)
    assert got.switch_s is not None and got.switch_fail is not None
    assert len(ref.switch_s) == SWITCH_DRAWS
    assert tuple(got.switch_s.tolist()) == ref.switch_s
    assert tuple(got.switch_fail.tolist()) == ref.switch_fails
    assert got.spurious_s == ref.spurious_s
    assert np.array_equal(lapse_mask(got.lapses, n), ref.lapsed)
    assert all(b > a for a, b in got.lapses)
    ends = [b for _, b in got.lapses]
    assert ends == sorted(ends)  # the kernel's cursor needs them in order


def test_the_busy_participant_really_draws():
    ref = draw_person(BUSY, 3, 6001, DT)
    assert len(ref.spurious_s) > 10 and ref.lapsed.sum() > 100 and any(ref.switch_fails)
    assert len(set(ref.switch_s)) == SWITCH_DRAWS
    assert {k for k, _ in draw_person(draw_participant(PRESETS.get("bci"), 0, 1), 3, 10,
                                      DT).settings} == {"seen_offset_x_m", "seen_offset_y_m",
                                                        "seen_offset_z_m", "fill_error",
                                                        "onset_error_deg"}


def test_a_built_in_preset_draws_nothing_and_switches_take_their_fixed_time():
    for name in PRESETS.names():
        p = PRESETS.get(name)
        assert person_settings(p, 1) == ()
        got = draw_trial_person(p, 1, 6001, DT, switches=True)
        assert got.spurious_s == () and got.lapses == ()
        assert got.switch_s is not None and (got.switch_s == 0.5).all()
        assert got.switch_fail is not None and not got.switch_fail.any()
        assert draw_trial_person(p, 1, 6001, DT, switches=False).switch_s is None


def test_a_batch_of_draws_is_one_row_per_trial():
    people = [draw_trial_person(BUSY, s, 2001, DT, switches=True) for s in range(4)]
    people.append(draw_trial_person(PRESETS.get("ideal"), 0, 2001, DT, switches=True))
    arrays = person_arrays(people)
    assert arrays.switch_s.shape == (5, SWITCH_DRAWS)
    for i, p in enumerate(people):
        assert p.switch_s is not None
        assert np.array_equal(arrays.switch_s[i], p.switch_s)
        assert arrays.n_spurious[i] == len(p.spurious_s)
        assert tuple(arrays.spurious_s[i, :arrays.n_spurious[i]]) == p.spurious_s
        assert arrays.n_lapses[i] == len(p.lapses)
        assert [tuple(r) for r in arrays.lapses[i, :arrays.n_lapses[i]]] == list(p.lapses)
    assert arrays.n_spurious[4] == 0 and arrays.n_lapses[4] == 0
    quiet = person_arrays([draw_trial_person(PRESETS.get("ideal"), 0, 10, DT, switches=False)])
    assert quiet.switch_s.shape == (1, 1) and quiet.spurious_s.shape == (1, 1)
