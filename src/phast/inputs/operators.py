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
is a preset of its own, with its plan settings (``OperatorPreset.plan``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from phast.inputs.base import Sample, TrialView
from phast.inputs.interfaces import AssistedInterface, ModalInterface, make_interface
from phast.inputs.noise import ar1, dropouts, first_order_alpha, lowpass_white, tremor
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.tasks.base import STILL, OperatorPlan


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
        self.interface: AssistedInterface | ModalInterface = AssistedInterface()
        self.plan: OperatorPlan | None = None
        self.mode_switches = 0

    def start(self, view: TrialView, seed: int) -> None:
        task = view.task
        self.plan = task.operator_plan(dict(self.preset.plan))
        self._perceive = task.perceive
        self.interface = make_interface(view.interface)
        self.interface.reset()
        p = self.preset
        dt = view.dt
        n = view.n_ticks + 1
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
        axes = device.axes(self._intent, t)
        self.mode_switches = device.mode_switches
        sample: tuple[float, tuple[float, ...]] | None
        if axes is None:
            sample = (t, device.sample((0.0, 0.0, 0.0)))
        else:
            x, y, z = axes
            if self._decoding:
                e = self._decoder[k]
                a = self._alpha
                lp = self._lp
                lp = (lp[0] + a * (x + e[0] - lp[0]), lp[1] + a * (y + e[1] - lp[1]),
                      lp[2] + a * (z + e[2] - lp[2]))
                self._lp = lp
                x, y, z = lp
            n = self._additive[k]
            s = self._sd_list[k]
            mag = math.sqrt(x * x + y * y + z * z)
            x += n[0] + mag * s[0]
            y += n[1] + mag * s[1]
            z += n[2] + mag * s[2]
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
