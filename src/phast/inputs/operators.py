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
   from the seed a chunk of ticks at a time (:mod:`phast.inputs.noise`), so that every
   controller meets the same noise.

Presets (:data:`phast.inputs.registry.PRESETS`) name realistic levels; a virtual participant
(:mod:`phast.inputs.participants`) is a preset of its own, with its plan settings
(``OperatorPreset.plan``) and what a person adds (drawn per trial from the seed, each from its
own stream, so none depends on the controller; :mod:`phast.inputs.person`): an error in the
seen position of the target (larger in depth), errors in judging fill and the onset of pouring
(handed to the task's plan as settings), attention lapses (no input meant), fatigue (noise
growing over the trial), and the mode switches' lognormal durations, failed and unmeant
switches (handed to a modal interface).

Every tick's arithmetic is :func:`phast.arith.operator.operator_read`, on the operator's
records (:data:`~phast.arith.operator.OPERATOR`, :data:`~phast.arith.operator.OPERATOR_STATE`)
and the task's: the batch kernels compile the same function.

The operator **logs what it meant**: ``intent_effort`` integrates the magnitude of the axes
it meant to give (before any noise; nothing during a switch or a lapse) and ``switch_s`` the
time its mode switches took; both are in :meth:`SimulatedOperator.counts`. A decoder's
low-pass starts afresh after a change of mode (what was decoded for one mode's axes does not
leak into the other's).
"""

from __future__ import annotations

from typing import Any

from phast.arith.operator import (
    OPERATOR,
    OPERATOR_STATE,
    SAMPLE_FIELDS,
    interval_cursor,
    next_switch,
    noise_tick,
    operator_read,
)
from phast.inputs.base import Sample, TrialView
from phast.inputs.interfaces import interface_constants, operator_switches
from phast.inputs.noise import TrialNoise, first_order_alpha, noise_constants
from phast.inputs.person import SWITCH_DRAWS, TrialPerson, draw_trial_person, plan_settings
from phast.inputs.presets import PRESETS, OperatorPreset

DECISION_PERIOD_S = 0.02
"""How often the plan is re-evaluated (50 Hz: a person's visual corrections take a tenth of a
second or more); the noise is added every tick."""
CHUNK_TICKS = 500
"""Ticks of noise drawn at a time."""
_ZERO_ROW = (0.0, 0.0, 0.0)


def operator_constants(preset: OperatorPreset, interface: str, dt: float,
                       decision_period_s: float = DECISION_PERIOD_S) -> Any:
    """The :data:`~phast.arith.operator.OPERATOR` record of ``preset`` driving ``interface``
    at the period ``dt``: its delays in ticks, its noise filters, its interface."""
    p = preset
    rec = OPERATOR.new(
        see=max(0, round((p.reaction_s + p.downlink_s) / dt)),
        send=max(0, round(p.uplink_s / dt)),
        every=max(1, round(decision_period_s / dt)),
        move_wait=int(p.loop_delay_s >= 0.5), loop_delay_s=p.loop_delay_s,
        decoding=int(p.decoder_sigma > 0.0 or p.decoder_cutoff_hz > 0.0),
        decoder_alpha=first_order_alpha(p.decoder_cutoff_hz, dt),
        fatigue=p.fatigue_per_min / 60.0, dt=dt,
        switch_draws=SWITCH_DRAWS if operator_switches(interface) else 0,
        **noise_constants(p, dt), **interface_constants(interface))
    return rec


class SimulatedOperator:
    """An :class:`~phast.inputs.base.InputSource`: the task's plan and perception, the
    controller's input interface and a preset's noise and delay (see the module docstring).

    Deterministic: the same preset, seed, rate and duration give the same noise, whatever the
    controller. ``decision_period_s`` is how often the plan is re-evaluated.
    """

    def __init__(self, preset: OperatorPreset | str = "ideal",
                 decision_period_s: float = DECISION_PERIOD_S) -> None:
        if isinstance(preset, str):
            preset = PRESETS.get(preset)
        self.preset = preset
        self.decision_period_s = decision_period_s
        self.name = self.preset.name
        self.state: Any = OPERATOR_STATE.new()

    @property
    def mode_switches(self) -> int:
        """The operator's mode switches so far."""
        return int(self.state.mode_switches)

    @property
    def intent_effort(self) -> float:
        """The effort it meant so far (full deflection × s)."""
        return float(self.state.intent_effort)

    def counts(self) -> dict[str, float | int]:
        """What the operator logged: the effort it meant (full deflection × s), the time its
        mode switches took (s), its unmeant and the system's switches."""
        s = self.state
        return {"intent_effort": round(float(s.intent_effort), 4),
                "mode_switch_s": round(float(s.switch_s), 4),
                "spurious_switches": int(s.spurious_switches),
                "auto_switches": int(s.auto_switches)}

    def start(self, view: TrialView, seed: int) -> None:
        task = view.task
        p = self.preset
        dt = view.dt
        n = view.n_ticks + 1
        self.op = operator_constants(p, view.interface, dt, self.decision_period_s)
        self.state = OPERATOR_STATE.new()
        self.person: TrialPerson = draw_trial_person(p, seed, n, dt,
                                                     operator_switches(view.interface))
        task.operator_plan(plan_settings(p, seed, getattr(task, "PLAN_SETTINGS", ())))
        self.task = task
        self._controlled = view.world.get(view.world.controlled)
        self._obs = [[0.0] * task.OBS_FIELDS for _ in range(self.op.see + 1)]
        self._sent = [[0.0] * SAMPLE_FIELDS for _ in range(self.op.send + 1)]
        self._out = [0.0] * SAMPLE_FIELDS
        self._noise = TrialNoise(p, seed, n, dt)
        self._n = n
        self._rows = (_ZERO_ROW,), (_ZERO_ROW,), (_ZERO_ROW,), (_ZERO_ROW,)
        self._k0 = 0
        self._kend = 0
        self._durations = [] if self.person.switch_s is None else self.person.switch_s.tolist()
        self._fails = [] if self.person.switch_fail is None \
            else self.person.switch_fail.tolist()
        self.k = 0

    def _chunk(self, k: int) -> None:
        """Draw the noise of ticks ``k …`` (a chunk)."""
        import numpy as np

        z = self._noise
        count = max(1, min(CHUNK_TICKS, self._n - k))
        buffers = [np.zeros((count, 3)) for _ in range(4)]
        z.fill(k, count, *buffers)
        self._rows = tuple(b.tolist() for b in buffers)  # type: ignore[assignment]
        self._k0 = k
        self._kend = k + count

    def read(self, t: float) -> list[Sample]:
        k = self.k
        self.k = k + 1
        s, op, z = self.state, self.op, self._noise
        if z.silent:
            noise: Any = (0.0,) * 9
        else:
            if not self._k0 <= k < self._kend:
                self._chunk(k)
            i = k - self._k0
            motor, signal, decoder, tremor = self._rows
            noise = noise_tick(s, op, k, motor[i], signal[i], decoder[i], tremor[i])
        drops = z.drops
        dropped = False
        if drops:
            s.drop_next, dropped = interval_cursor(drops, len(drops), s.drop_next, k)
        person = self.person
        lapsed = False
        if person.lapses:
            s.lapse_next, lapsed = interval_cursor(person.lapses, len(person.lapses),
                                                   s.lapse_next, k)
        spurious = False
        j = s.spurious_next
        if j < len(person.spurious_s) and t >= person.spurious_s[j]:
            s.spurious_next = j + 1
            spurious = True
        d_switch, fails = next_switch(s, op, self._durations, self._fails)
        task = self.task
        out = self._out
        operator_read(s, op, task.params, task.state, k, t, self._controlled.pose, self._obs,
                      self._sent, noise, dropped, lapsed, spurious, d_switch, fails, task.data,
                      out)
        if out[0] == 0.0:
            return []
        dims = int(out[1])
        return [(t, tuple(out[2:2 + dims]))]
