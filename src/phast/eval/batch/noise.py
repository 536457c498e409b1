"""A trial's operator noise for the batch engine, drawn a chunk of ticks at a time.

The reference engine draws a trial's whole noise at its start
(:func:`phast.inputs.operators.draw_noise`): one random stream per process
(``SeedSequence([seed, k])``), white Gaussian rows through first-order filters, a tremor
sinusoid, drop-out intervals. :class:`TrialNoise` consumes the same streams in the same
order but only as far as the trial runs, a chunk at a time, so a batch holds
``trials × chunk`` rows instead of ``trials × ticks``:

* stream 1 (hand noise) and stream 4 (decoder noise): unit Gaussian rows; the filters
  (low-pass, AR(1)) run in the kernel with their state carried from tick to tick, the same
  recursions ``scipy.signal.lfilter`` computes;
* stream 2 (tremor): its frequency, phase, direction and envelope phase are drawn at the
  start; the sinusoid of a chunk is computed with numpy, element for element as the
  reference computes the whole trial's;
* stream 3 (signal-dependent noise): unit Gaussian rows, scaled in the kernel;
* stream 5 (drop-outs): the intervals, drawn at the start (a few numbers per trial).
"""

from __future__ import annotations

import math

import numpy as np

from phast.inputs.noise import first_order_alpha
from phast.inputs.presets import OperatorPreset


def _gen(seed: int, stream: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), stream]))


def noise_constants(preset: OperatorPreset, dt: float) -> dict[str, float | int]:
    """The operator record's noise fields (filter coefficients and scales)."""
    p = preset
    out: dict[str, float | int] = {
        "motor": int(p.motor_sigma > 0.0), "motor_filtered": 0, "motor_a": 1.0,
        "motor_c": 0.0, "motor_scale": 0.0, "motor_sigma": p.motor_sigma,
        "tremor": int(p.tremor_amplitude > 0.0),
        "signal": int(p.signal_noise != 0.0), "signal_noise": p.signal_noise,
        "decoder": int(p.decoder_sigma > 0.0), "decoder_phi": 0.0, "decoder_drive": 0.0,
        "decoder_sigma": p.decoder_sigma,
    }
    if p.motor_sigma > 0.0:
        a = first_order_alpha(p.motor_cutoff_hz, dt)
        if a < 1.0:
            out.update(motor_filtered=1, motor_a=a, motor_c=1.0 - a,
                       motor_scale=p.motor_sigma / math.sqrt(a / (2.0 - a)))
    if p.decoder_sigma > 0.0:
        phi = math.exp(-dt / p.decoder_tau_s)
        out.update(decoder_phi=phi,
                   decoder_drive=math.sqrt(1.0 - phi * phi) * p.decoder_sigma)
    return out


class TrialNoise:
    """The noise streams of one trial (``preset``, ``seed``, ``n`` noise rows of period
    ``dt``: the reference draws ``n = ticks + 1``)."""

    def __init__(self, preset: OperatorPreset, seed: int, n: int, dt: float) -> None:
        p = preset
        self.dt = dt
        self.motor = _gen(seed, 1) if p.motor_sigma > 0.0 and n > 0 else None
        self.signal = _gen(seed, 3) if p.signal_noise != 0.0 and n > 0 else None
        self.decoder = _gen(seed, 4) if p.decoder_sigma > 0.0 and n > 0 else None
        self.tremor = p.tremor_amplitude > 0.0 and n > 0
        if self.tremor:
            rng = _gen(seed, 2)
            self.amplitude = p.tremor_amplitude
            self.freq = rng.uniform(*p.tremor_band_hz)
            self.phase = rng.uniform(0.0, 2.0 * math.pi)
            direction = rng.standard_normal(3)
            direction /= np.linalg.norm(direction)
            self.direction = direction
            self.am_phase = rng.uniform(0.0, 2.0 * math.pi)
        self.drops = self._dropouts(p, seed, n, dt)
        self.silent = not (self.motor or self.signal or self.decoder or self.tremor)
        """No stream to draw per chunk (the ideal operator)."""

    @staticmethod
    def _dropouts(p: OperatorPreset, seed: int, n: int, dt: float) -> list[tuple[int, int]]:
        """The drop-out intervals ``[a, b)`` of ticks (``phast.inputs.noise.dropouts``)."""
        if p.dropout_rate_hz <= 0.0 or n <= 0:
            return []
        rng = _gen(seed, 5)
        out = []
        t_end = n * dt
        t = rng.exponential(1.0 / p.dropout_rate_hz)
        while t < t_end:
            length = rng.uniform(*p.dropout_s)
            a = int(t / dt)
            b = min(n, int((t + length) / dt) + 1)
            if b > a:
                out.append((a, b))
            t += length + rng.exponential(1.0 / p.dropout_rate_hz)
        return out

    def fill(self, k0: int, count: int, motor: np.ndarray, signal: np.ndarray,
             decoder: np.ndarray, tremor: np.ndarray) -> None:
        """Rows ``k0 .. k0 + count - 1`` into the first ``count`` rows of each buffer
        (C-contiguous ``(rows, 3)``); buffers of streams the preset lacks are left alone."""
        if self.motor is not None:
            self.motor.standard_normal(out=motor[:count])
        if self.signal is not None:
            self.signal.standard_normal(out=signal[:count])
        if self.decoder is not None:
            self.decoder.standard_normal(out=decoder[:count])
        if self.tremor:
            t = np.arange(k0, k0 + count) * self.dt
            envelope = self.amplitude * (1.0 + 0.3 * np.sin(2.0 * math.pi * 0.3 * t
                                                             + self.am_phase))
            tremor[:count] = (envelope * np.sin(2.0 * math.pi * self.freq * t + self.phase)
                              )[:, None] * self.direction[None, :]
