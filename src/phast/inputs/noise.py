"""Noise processes for simulated input, drawn for a whole trial at once.

Every function takes a :class:`numpy.random.Generator`, the number of ticks ``n`` and the
period ``dt`` (s) and returns an array with one row per tick, so that a trial's noise depends
only on its seed, the preset, the rate and the duration — never on what the controller did.
The same seed gives every controller the same noise.
"""

from __future__ import annotations

import math

import numpy as np


def first_order_alpha(cutoff_hz: float, dt: float) -> float:
    """Smoothing factor of the discrete first-order low-pass ``y += α (x − y)``."""
    if cutoff_hz <= 0.0:
        return 1.0
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def lowpass_white(rng: np.random.Generator, n: int, dt: float, sigma: float,
                  cutoff_hz: float, dims: int = 3) -> np.ndarray:
    """White Gaussian noise through a first-order low-pass, scaled to standard deviation
    ``sigma`` (stationary, per component)."""
    if sigma <= 0.0 or n <= 0:
        return np.zeros((max(n, 0), dims))
    a = first_order_alpha(cutoff_hz, dt)
    x = rng.standard_normal((n, dims))
    if a >= 1.0:
        return sigma * x
    # y_k = (1 − a) y_{k−1} + a x_k has variance a / (2 − a) for unit white input; the
    # filter starts at rest.
    from scipy.signal import lfilter  # here: importing scipy.signal costs about a second

    y = lfilter([a], [1.0, -(1.0 - a)], x, axis=0)
    return y * (sigma / math.sqrt(a / (2.0 - a)))


def ar1(rng: np.random.Generator, n: int, dt: float, sigma: float, tau_s: float,
        dims: int = 3) -> np.ndarray:
    """AR(1) noise ``e_k = φ e_{k−1} + √(1 − φ²) σ ε_k`` with ``φ = exp(−dt/τ)``.

    Stationary from the first tick (``e_0 ~ N(0, σ²)``), correlation time ``tau_s`` whatever
    the rate.
    """
    if sigma <= 0.0 or n <= 0:
        return np.zeros((max(n, 0), dims))
    phi = math.exp(-dt / tau_s)
    eps = rng.standard_normal((n, dims))
    drive = math.sqrt(1.0 - phi * phi) * sigma * eps
    drive[0] = sigma * eps[0]
    from scipy.signal import lfilter

    return lfilter([1.0], [1.0, -phi], drive, axis=0)


def tremor(rng: np.random.Generator, n: int, dt: float, amplitude: float,
           band_hz: tuple[float, float], dims: int = 3) -> np.ndarray:
    """A tremor: a sinusoid of a frequency drawn in ``band_hz``, along a random direction,
    with a slowly wandering amplitude (±30 %, about 0.3 Hz) around ``amplitude``."""
    if amplitude <= 0.0 or n <= 0:
        return np.zeros((max(n, 0), dims))
    f = rng.uniform(*band_hz)
    phase = rng.uniform(0.0, 2.0 * math.pi)
    direction = rng.standard_normal(dims)
    direction /= np.linalg.norm(direction)
    t = np.arange(n) * dt
    am_phase = rng.uniform(0.0, 2.0 * math.pi)
    envelope = amplitude * (1.0 + 0.3 * np.sin(2.0 * math.pi * 0.3 * t + am_phase))
    return (envelope * np.sin(2.0 * math.pi * f * t + phase))[:, None] * direction[None, :]


def dropouts(rng: np.random.Generator, n: int, dt: float, rate_hz: float,
             duration_s: tuple[float, float]) -> np.ndarray:
    """Boolean mask of ticks inside a drop-out: onsets form a Poisson process of ``rate_hz``,
    each lasting a duration drawn uniformly in ``duration_s``."""
    mask = np.zeros(max(n, 0), dtype=bool)
    if rate_hz <= 0.0 or n <= 0:
        return mask
    t_end = n * dt
    t = rng.exponential(1.0 / rate_hz)
    while t < t_end:
        length = rng.uniform(*duration_s)
        a = int(t / dt)
        b = min(n, int((t + length) / dt) + 1)
        mask[a:b] = True
        t += length + rng.exponential(1.0 / rate_hz)
    return mask
