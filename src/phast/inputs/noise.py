"""The noise of a simulated operator's hand and device, drawn a chunk of ticks at a time.

A trial's noise depends on its seed, the preset, the rate and the duration only — never on
what the controller did: every process has its own random stream (``SeedSequence([seed,
k])``), so every controller meets the same noise. :class:`TrialNoise` draws, for both
engines, only as far as the trial runs, a chunk at a time (memory does not grow with the
trial's length):

* stream 1 (the hand's noise) and stream 4 (the decoder's): unit Gaussian rows; the filters
  — the hand's first-order low-pass, scaled to ``motor_sigma`` (stationary), and the
  decoder's AR(1) ``e_k = φ e_{k−1} + √(1 − φ²) σ ε_k``, ``φ = exp(−dt/τ)``, stationary from
  the first tick — run tick by tick (:func:`phast.arith.operator.noise_tick`), the
  recursions ``scipy.signal.lfilter`` computes;
* stream 2 (tremor): a sinusoid of a frequency drawn in the preset's band, along a random
  direction, with a slowly wandering amplitude (±30 %, about 0.3 Hz); its frequency, phase,
  direction and envelope phase are drawn at the start;
* stream 3 (signal-dependent noise): unit Gaussian rows, scaled by the commanded deflection;
* stream 5 (drop-outs): intervals of ticks, onsets a Poisson process of ``dropout_rate_hz``,
  each lasting a duration drawn uniformly in ``dropout_s`` (drawn at the start).
"""

from __future__ import annotations

import math

import numpy as np

from phast.inputs.presets import OperatorPreset


def first_order_alpha(cutoff_hz: float, dt: float) -> float:
    """Smoothing factor of the discrete first-order low-pass ``y += α (x − y)``."""
    if cutoff_hz <= 0.0:
        return 1.0
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def stream(seed: int, k: int) -> np.random.Generator:
    """Random stream ``k`` of the trial with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), k]))


def noise_constants(preset: OperatorPreset, dt: float) -> dict[str, float | int]:
    """The operator record's noise fields (:data:`phast.arith.operator.OPERATOR`): which
    streams there are, the filters' coefficients and scales."""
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
            # y_k = (1 − a) y_{k−1} + a x_k has variance a / (2 − a) for unit white input;
            # the filter starts at rest.
            out.update(motor_filtered=1, motor_a=a, motor_c=1.0 - a,
                       motor_scale=p.motor_sigma / math.sqrt(a / (2.0 - a)))
    if p.decoder_sigma > 0.0:
        phi = math.exp(-dt / p.decoder_tau_s)
        out.update(decoder_phi=phi,
                   decoder_drive=math.sqrt(1.0 - phi * phi) * p.decoder_sigma)
    return out


def intervals(rng: np.random.Generator, n: int, dt: float, rate_hz: float,
              duration_s: tuple[float, float] | None = None,
              lognormal_s: tuple[float, float] | None = None) -> list[tuple[int, int]]:
    """Tick intervals ``[a, b)`` within ``n`` ticks of ``dt``: onsets a Poisson process of
    ``rate_hz``, each lasting a duration drawn uniformly in ``duration_s`` or lognormally
    (``lognormal_s``: median, sigma of ln)."""
    out: list[tuple[int, int]] = []
    if rate_hz <= 0.0 or n <= 0:
        return out
    t_end = n * dt
    t = rng.exponential(1.0 / rate_hz)
    while t < t_end:
        if lognormal_s is not None:
            length = lognormal_s[0] * math.exp(lognormal_s[1] * rng.standard_normal())
        else:
            assert duration_s is not None
            length = rng.uniform(*duration_s)
        a = int(t / dt)
        b = min(n, int((t + length) / dt) + 1)
        if b > a:
            out.append((a, b))
        t += length + rng.exponential(1.0 / rate_hz)
    return out


class TrialNoise:
    """The noise streams of one trial (``preset``, ``seed``, ``n`` noise rows of period
    ``dt``: a trial of ``N`` ticks draws ``N + 1``)."""

    def __init__(self, preset: OperatorPreset, seed: int, n: int, dt: float) -> None:
        p = preset
        self.dt = dt
        self.motor = stream(seed, 1) if p.motor_sigma > 0.0 and n > 0 else None
        self.signal = stream(seed, 3) if p.signal_noise != 0.0 and n > 0 else None
        self.decoder = stream(seed, 4) if p.decoder_sigma > 0.0 and n > 0 else None
        self.tremor = p.tremor_amplitude > 0.0 and n > 0
        if self.tremor:
            rng = stream(seed, 2)
            self.amplitude = p.tremor_amplitude
            self.freq = rng.uniform(*p.tremor_band_hz)
            self.phase = rng.uniform(0.0, 2.0 * math.pi)
            direction = rng.standard_normal(3)
            direction /= np.linalg.norm(direction)
            self.direction = direction
            self.am_phase = rng.uniform(0.0, 2.0 * math.pi)
        self.drops = intervals(stream(seed, 5), n, dt, p.dropout_rate_hz, p.dropout_s)
        self.silent = not (self.motor or self.signal or self.decoder or self.tremor)
        """No stream to draw per chunk (the ideal operator)."""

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
