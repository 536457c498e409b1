"""An operator's noise (phast.inputs.noise, phast.arith.operator.noise_tick): drawn a chunk at a
time and filtered tick by tick, it is the whole trial's noise that scipy's filters compute, in
Python and compiled alike, whatever the chunk."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy.signal import lfilter

import phast.kernels  # noqa: F401  (the arithmetic compiles)
from phast.arith.operator import OPERATOR, OPERATOR_STATE, noise_tick
from phast.inputs.noise import TrialNoise, first_order_alpha, intervals, noise_constants, stream
from phast.inputs.presets import PRESETS, OperatorPreset


def whole_trial(p: OperatorPreset, seed: int, n: int, dt: float) -> dict[str, np.ndarray]:
    """The trial's noise drawn at once and filtered with scipy: the oracle."""
    def white(k: int) -> np.ndarray:
        return stream(seed, k).standard_normal((n, 3))

    additive = np.zeros((n, 3))
    if p.motor_sigma > 0.0:
        a = first_order_alpha(p.motor_cutoff_hz, dt)
        x = white(1)
        additive = p.motor_sigma * x if a >= 1.0 else \
            lfilter([a], [1.0, -(1.0 - a)], x, axis=0) * (p.motor_sigma / math.sqrt(a / (2 - a)))
    if p.tremor_amplitude > 0.0:
        rng = stream(seed, 2)
        f = rng.uniform(*p.tremor_band_hz)
        phase = rng.uniform(0.0, 2.0 * math.pi)
        direction = rng.standard_normal(3)
        direction /= np.linalg.norm(direction)
        am = rng.uniform(0.0, 2.0 * math.pi)
        t = np.arange(n) * dt
        env = p.tremor_amplitude * (1.0 + 0.3 * np.sin(2.0 * math.pi * 0.3 * t + am))
        additive = additive + (env * np.sin(2.0 * math.pi * f * t + phase))[:, None] \
            * direction[None, :]
    signal = white(3) * p.signal_noise if p.signal_noise else np.zeros((n, 3))
    decoder = np.zeros((n, 3))
    if p.decoder_sigma > 0.0:
        phi = math.exp(-dt / p.decoder_tau_s)
        eps = white(4)
        drive = math.sqrt(1.0 - phi * phi) * p.decoder_sigma * eps
        drive[0] = p.decoder_sigma * eps[0]
        decoder = lfilter([1.0], [1.0, -phi], drive, axis=0)
    return {"additive": additive, "signal": signal, "decoder": decoder}


@njit(cache=False)
def _compiled(state, oper, motor, signal, decoder, tremor, k0, count, out):  # type: ignore[no-untyped-def]
    for kk in range(count):
        out[k0 + kk] = noise_tick(state[0], oper[0], k0 + kk, motor[kk], signal[kk], decoder[kk],
                                  tremor[kk])


def chunked(preset: OperatorPreset, seed: int, n: int, dt: float, chunk: int,
            compiled: bool) -> np.ndarray:
    """Rows ``k`` of (additive, signal, decoder), drawn in chunks, filtered tick by tick."""
    op = OPERATOR.new(**noise_constants(preset, dt))
    s = OPERATOR_STATE.new()
    oper = OPERATOR.zeros(1)
    OPERATOR.put(op, oper[0])
    state = OPERATOR_STATE.zeros(1)
    z = TrialNoise(preset, seed, n, dt)
    bufs = [np.zeros((chunk, 3)) for _ in range(4)]
    out = np.zeros((n, 9))
    for k0 in range(0, n, chunk):
        count = min(chunk, n - k0)
        z.fill(k0, count, *bufs)
        if compiled:
            _compiled(state, oper, *bufs, k0, count, out)
        else:
            rows = [b.tolist() for b in bufs]
            for kk in range(count):
                out[k0 + kk] = noise_tick(s, op, k0 + kk, *(r[kk] for r in rows))
    return out


@pytest.mark.parametrize("name", PRESETS.names())
@pytest.mark.parametrize(("seed", "n", "chunk", "compiled"),
                         [(0, 1201, 100, True), (12345, 6001, 500, False), (99, 333, 1, True),
                          (7, 900, 1000, False)])
def test_chunks_filtered_tick_by_tick_are_the_whole_trials_noise(name, seed, n, chunk, compiled):
    preset = PRESETS.get(name)
    want = whole_trial(preset, seed, n, 0.01)
    rows = chunked(preset, seed, n, 0.01, chunk, compiled)
    assert np.array_equal(rows[:, 0:3], want["additive"])
    assert np.array_equal(rows[:, 3:6], want["signal"])
    assert np.array_equal(rows[:, 6:9], want["decoder"])


def test_a_noisy_preset_is_really_compared():
    rows = chunked(PRESETS.get("tremor"), 4, 500, 0.01, 64, True)
    assert np.abs(rows[:, 0:3]).max() > 0.05 and np.abs(rows[:, 3:6]).max() > 0.0
    rows = chunked(PRESETS.get("bci"), 4, 500, 0.01, 64, False)
    assert np.abs(rows[:, 6:9]).max() > 0.05


def test_dropouts_are_intervals_at_their_rate():
    bci = PRESETS.get("bci")
    z = TrialNoise(bci, 3, 60_000, 0.01)
    assert z.drops and all(0 <= a < b <= 60_000 for a, b in z.drops)
    assert all(a1 >= a0 for (a0, _), (a1, _) in zip(z.drops, z.drops[1:], strict=False))
    rate = len(z.drops) / 600.0
    assert 0.1 < rate < 0.3  # 0.2 per second, with the time spent inside one
    lengths = [(b - a) * 0.01 for a, b in z.drops]
    assert min(lengths) >= 0.2 - 0.011 and max(lengths) <= 1.0 + 0.011
    assert intervals(stream(3, 5), 10, 0.01, 0.0, (0.2, 1.0)) == []
