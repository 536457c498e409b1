"""Simulated operators (docs/design.md §8): a person who wants the task done, sees the world
(possibly late), never the tree, and moves an input device, with noise.

An operator is three layers, each the same whatever the controller:

1. **What it sees** — the task's :meth:`~phast.tasks.base.Task.perceive`, looked at every
   tick and kept, so that the operator acts on what it saw its reaction time ago (and, for
   remote operation, the downlink's delay before that).
2. **What it wants** — the task's :meth:`~phast.tasks.base.Task.operator_plan`, a
   goal-seeking policy in world terms whose output is an :class:`~phast.tasks.base.Intent`.
   It is re-evaluated every ``decision_period_s``; an operator whose loop delay is half a
   second or more works by move and wait (one move, then hands off until its result is
   visible).
3. **How its hand and device add error** — the input interface of the controller
   (:mod:`phast.inputs.interfaces`) and the preset's noise (:class:`OperatorPreset`), drawn
   for the whole trial from the seed (:mod:`phast.inputs.noise`), so that every controller
   meets the same noise.

Presets (:data:`phast.inputs.registry.PRESETS`) name realistic levels; a virtual participant
(:mod:`phast.inputs.participants`) is a preset of its own, with its plan settings
(``OperatorPreset.plan``) and what a person adds (drawn per trial from the seed, each from its
own stream, so none depends on the controller): an error in the seen position of the target
(larger in depth), errors in judging fill and the onset of pouring (handed to the task's plan
as settings, :data:`PERCEPTION_SETTINGS`), attention lapses (no input meant), fatigue (noise
growing over the trial), and the mode switches' lognormal durations, failed and unmeant
switches (handed to a modal interface).

The operator **logs what it meant**: ``intent_effort`` integrates the magnitude of the axes
it meant to give (before any noise; nothing during a switch or a lapse) and ``switch_s`` the
time its mode switches took; both are in :meth:`SimulatedOperator.counts`. A decoder's
low-pass starts afresh after a change of mode (what was decoded for one mode's axes does not
leak into the other's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from phast.inputs.base import Sample, TrialView
from phast.inputs.interfaces import AssistedInterface, InputInterface, ModalInterface, make_interface
from phast.inputs.noise import ar1, dropouts, first_order_alpha, lowpass_white, tremor
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.tasks.base import STILL, OperatorPlan

PERCEPTION_SETTINGS = ("seen_offset_x_m", "seen_offset_y_m", "seen_offset_z_m", "fill_error",
                       "onset_error_deg")
# Plan settings a participant's perception errors are handed to the task's plan as (only
# when the participant has them): the error of the seen target position (m, world frame), the
# relative error of a judged fill, the error of a judged onset (deg).


@dataclass(frozen=True)
class PersonDraw:
    """What a participant adds in one trial: the plan settings of its perception errors, the
    mode switches' durations (s) and failures, the times of unmeant switches (s), and the
    mask of ticks in an attention lapse."""

    settings: tuple[tuple[str, float], ...]
    switch_s: tuple[float, ...]
    switch_fails: tuple[bool, ...]
    spurious_s: tuple[float, ...]
    lapsed: np.ndarray


def draw_person(preset: OperatorPreset, seed: int, n: int, dt: float) -> PersonDraw:
    """A participant's draws for a trial of ``n`` ticks (streams 11-15 of ``seed``)."""

    def gen(stream: int) -> np.random.Generator:
        return np.random.default_rng(np.random.SeedSequence([int(seed), stream]))

    p = preset
    settings: list[tuple[str, float]] = []
    lat, depth = p.perception_sigma_m
    if lat > 0.0 or depth > 0.0:
        e = gen(11).standard_normal(3)
        settings += [("seen_offset_x_m", float(depth * e[0])),
                     ("seen_offset_y_m", float(lat * e[1])),
                     ("seen_offset_z_m", float(lat * e[2]))]
    judge = gen(12).standard_normal(2)
    if p.fill_sigma > 0.0:
        settings.append(("fill_error", float(p.fill_sigma * judge[0])))
    if p.onset_sigma_deg > 0.0:
        settings.append(("onset_error_deg", float(p.onset_sigma_deg * judge[1])))
    k = 256  # more switches than any trial makes
    median, sigma = p.switch_time_s
    g = gen(13)
    durations = median * np.exp(sigma * g.standard_normal(k)) if sigma > 0.0 \
        else np.full(k, median)
    fails = g.uniform(size=k) < p.wrong_mode_p
    t_end = n * dt
    spurious: list[float] = []
    if p.spurious_switch_hz > 0.0:
        g = gen(14)
        t = g.exponential(1.0 / p.spurious_switch_hz)
        while t < t_end:
            spurious.append(float(t))
            t += g.exponential(1.0 / p.spurious_switch_hz)
    lapsed = np.zeros(max(n, 0), dtype=bool)
    if p.lapse_rate_hz > 0.0:
        g = gen(15)
        t = g.exponential(1.0 / p.lapse_rate_hz)
        while t < t_end:
            length = p.lapse_s[0] * math.exp(p.lapse_s[1] * g.standard_normal())
            a = int(t / dt)
            lapsed[a:min(n, int((t + length) / dt) + 1)] = True
            t += length + g.exponential(1.0 / p.lapse_rate_hz)
    return PersonDraw(tuple(settings), tuple(float(d) for d in durations),
                      tuple(bool(f) for f in fails), tuple(spurious), lapsed)


@dataclass(frozen=True)
class NoiseDraw:
    """A trial's noise, one row per tick: what the hand adds (``additive``: motor noise and
    tremor), the unit draws scaled by the commanded deflection (``signal``), the decoder's
    AR(1) noise (``decoder``) and the drop-out mask (``dropped``)."""

    additive: np.ndarray
    signal: np.ndarray
    decoder: np.ndarray
    dropped: np.ndarray


def draw_noise(preset: OperatorPreset, seed: int, n: int, dt: float) -> NoiseDraw:
    """The noise of ``n`` ticks of period ``dt`` for ``preset`` and ``seed``.

    Each process has its own random stream (``SeedSequence([seed, k])``), so it depends on
    the seed, the preset, the rate and the duration only — never on the controller or on
    what happened in the trial.
    """

    def gen(stream: int) -> np.random.Generator:
        return np.random.default_rng(np.random.SeedSequence([int(seed), stream]))

    p = preset
    additive = lowpass_white(gen(1), n, dt, p.motor_sigma, p.motor_cutoff_hz)
    additive = additive + tremor(gen(2), n, dt, p.tremor_amplitude, p.tremor_band_hz)
    signal = gen(3).standard_normal((n, 3)) * p.signal_noise
    decoder = ar1(gen(4), n, dt, p.decoder_sigma, p.decoder_tau_s)
    dropped = dropouts(gen(5), n, dt, p.dropout_rate_hz, p.dropout_s)
    return NoiseDraw(additive, signal, decoder, dropped)


class SimulatedOperator:
    """An :class:`~phast.inputs.base.InputSource`: the task's plan and perception, the
    controller's input interface and a preset's noise and delay (see the module docstring).

    Deterministic: the same preset, seed, rate and duration give the same noise, whatever the
    controller. ``decision_period_s`` is how often the plan is re-evaluated (50 Hz: a
    person's visual corrections take a tenth of a second or more); the noise is added every
    tick.
    """

    def __init__(self, preset: OperatorPreset | str = "ideal",
                 decision_period_s: float = 0.02) -> None:
        if isinstance(preset, str):
            preset = PRESETS.get(preset)
        self.preset = preset
        self.decision_period_s = decision_period_s
        self.name = self.preset.name
        self.interface: InputInterface = AssistedInterface()
        self.plan: OperatorPlan | None = None
        self.mode_switches = 0
        self.intent_effort = 0.0

    def counts(self) -> dict[str, float | int]:
        """What the operator logged: the effort it meant (full deflection × s), the time its
        mode switches took (s), its unmeant and the system's switches."""
        device = self.interface
        return {"intent_effort": round(self.intent_effort, 4),
                "mode_switch_s": round(float(device.switch_s), 4),
                "spurious_switches": int(getattr(device, "spurious_switches", 0)),
                "auto_switches": int(getattr(device, "auto_switches", 0))}

    def start(self, view: TrialView, seed: int) -> None:
        task = view.task
        p = self.preset
        dt = view.dt
        n = view.n_ticks + 1
        person = draw_person(p, seed, n, dt)
        self.plan = task.operator_plan(dict(self.preset.plan) | dict(person.settings))
        self._perceive = task.perceive
        controlled = view.world.get(view.world.controlled)
        self.interface = make_interface(view.interface, lambda: controlled.pose.quat)
        self.interface.reset()
        if isinstance(self.interface, ModalInterface):
            self.interface.set_draws(person.switch_s, person.switch_fails)
        self._spurious = list(person.spurious_s)
        self._lapsed = person.lapsed.tolist()
        self._fatigue = p.fatigue_per_min / 60.0
        self._mode = self.interface.mode
        self.intent_effort = 0.0
        self.dt = dt
        self.k = 0

        noise = draw_noise(p, seed, n, dt)
        self.noise = noise
        self._additive = [tuple(r) for r in noise.additive.tolist()]
        self._sd_list = [tuple(r) for r in noise.signal.tolist()]
        self._decoder = [tuple(r) for r in noise.decoder.tolist()]
        self._decoding = p.decoder_sigma > 0.0 or p.decoder_cutoff_hz > 0.0
        self._alpha = first_order_alpha(p.decoder_cutoff_hz, dt)
        self._lp = (0.0, 0.0, 0.0)
        self._drop = noise.dropped.tolist()
        self._see = max(0, round((p.reaction_s + p.downlink_s) / dt))
        self._send = max(0, round(p.uplink_s / dt))
        self._obs: list[object] = []
        self._out: list[tuple[float, tuple[float, ...]] | None] = []
        self._every = max(1, round(self.decision_period_s / dt))
        self._intent = STILL
        self._move_wait = p.loop_delay_s >= 0.5
        self._hold_until = -1.0
        self._wait_until = -1.0
        self.mode_switches = 0

    def read(self, t: float) -> list[Sample]:
        k = self.k
        self.k = k + 1
        obs_list = self._obs
        obs_list.append(self._perceive())
        seen = obs_list[k - self._see] if k >= self._see else obs_list[0]
        plan = self.plan
        assert plan is not None
        if self._move_wait:
            if t >= self._wait_until:
                intent, hold = plan.decide(seen, t)
                self._intent = intent
                self._hold_until = t + hold
                self._wait_until = self._hold_until + self.preset.loop_delay_s + 0.1
            elif t >= self._hold_until:
                self._intent = STILL._replace(toward=self._intent.toward)
        elif k % self._every == 0:
            self._intent = plan.decide(seen, t)[0]
        device = self.interface
        spurious = self._spurious
        if spurious and t >= spurious[0]:
            spurious.pop(0)
            if isinstance(device, ModalInterface):
                device.spurious(t)
        lapsed = self._lapsed[k] if k < len(self._lapsed) else False
        axes = device.axes(STILL._replace(toward=self._intent.toward) if lapsed
                           else self._intent, t)
        self.mode_switches = device.mode_switches
        if device.mode != self._mode:
            self._mode = device.mode
            self._lp = (0.0, 0.0, 0.0)  # the decoder starts afresh in the new mode
        sample: tuple[float, tuple[float, ...]] | None
        if axes is None:
            sample = (t, device.sample((0.0, 0.0, 0.0)))
        else:
            x, y, z = axes
            self.intent_effort += math.sqrt(x * x + y * y + z * z) * self.dt
            grow = 1.0 + self._fatigue * t
            if self._decoding:
                e = self._decoder[k]
                a = self._alpha
                lp = self._lp
                lp = (lp[0] + a * (x + grow * e[0] - lp[0]), lp[1] + a * (y + grow * e[1] - lp[1]),
                      lp[2] + a * (z + grow * e[2] - lp[2]))
                self._lp = lp
                x, y, z = lp
            n = self._additive[k]
            s = self._sd_list[k]
            mag = math.sqrt(x * x + y * y + z * z)
            x += grow * (n[0] + mag * s[0])
            y += grow * (n[1] + mag * s[1])
            z += grow * (n[2] + mag * s[2])
            x = -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)
            y = -1.0 if y < -1.0 else (1.0 if y > 1.0 else y)
            z = -1.0 if z < -1.0 else (1.0 if z > 1.0 else z)
            sample = None if self._drop[k] else (t, device.sample((x, y, z)))
        if self._send:
            out = self._out
            out.append(sample)
            if k < self._send:
                return []
            sent = out[k - self._send]
            if sent is None:
                return []
            return [(t, sent[1])]
        return [] if sample is None else [sample]
