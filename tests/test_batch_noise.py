"""Operator noise drawn chunk by chunk (batch engine) is the noise the reference draws at once."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from scipy.signal import lfilter

from phast.eval.batch.noise import TrialNoise, noise_constants
from phast.inputs.noise import first_order_alpha
from phast.inputs.operators import draw_noise
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.kernels.loop import _noise
from phast.kernels.records import OPERATOR, STATE


@njit(cache=False)
def _rows(state, oper, motor, signal, decoder, tremor, k0, count, out):
    row = np.zeros(9)
    for kk in range(count):
        _noise(0, kk, state[0], oper[0], motor, signal, decoder, tremor, k0 + kk, row)
        out[k0 + kk] = row


def chunked(preset: OperatorPreset, seed: int, n: int, dt: float, chunk: int) -> tuple[np.ndarray, list]:
    """Rows ``k`` of (additive, signal, decoder) and the drop-out intervals, drawn in chunks."""
    oper = np.zeros(1, OPERATOR)
    for key, value in noise_constants(preset, dt).items():
        oper[0][key] = value
    state = np.zeros(1, STATE)
    z = TrialNoise(preset, seed, n, dt)
    bufs = [np.zeros((1, chunk, 3)) for _ in range(4)]
    out = np.zeros((n, 9))
    for k0 in range(0, n, chunk):
        count = min(chunk, n - k0)
        z.fill(k0, count, *(b[0] for b in bufs))
        _rows(state, oper, *bufs, k0, count, out)
    return out, z.drops


@pytest.mark.parametrize("name", PRESETS.names())
@pytest.mark.parametrize(("seed", "n", "chunk"), [(0, 1201, 100), (12345, 6001, 500),
                                                  (99, 333, 1)])
@pytest.mark.slow
def test_chunks_reproduce_the_whole_trials_noise(name, seed, n, chunk):
    preset = PRESETS.get(name)
    dt = 0.01
    ref = draw_noise(preset, seed, n, dt)
    rows, drops = chunked(preset, seed, n, dt, chunk)
    assert np.array_equal(rows[:, 0:3], ref.additive)
    assert np.array_equal(rows[:, 3:6], ref.signal) or not preset.signal_noise
    if not preset.signal_noise:
        assert not rows[:, 3:6].any() and not ref.signal.any()
    assert np.array_equal(rows[:, 6:9], ref.decoder)
    mask = np.zeros(n, dtype=bool)
    for a, b in drops:
        mask[a:b] = True
    assert np.array_equal(mask, ref.dropped)


def test_a_noisy_preset_is_really_compared():
    rows, _ = chunked(PRESETS.get("tremor"), 4, 500, 0.01, 64)
    assert np.abs(rows[:, 0:3]).max() > 0.05 and np.abs(rows[:, 3:6]).max() > 0.0


def test_the_kernels_filter_recursion_is_lfilter():
    """The low-pass and AR(1) recursions (carried state, one tick at a time) give lfilter's
    numbers bit for bit, including the first row."""
    rng = np.random.default_rng(1)
    x = rng.standard_normal((2000, 3))
    a = first_order_alpha(5.0, 0.01)
    want = lfilter([a], [1.0, -(1.0 - a)], x, axis=0)
    z = np.zeros(3)
    got = np.empty_like(x)
    for k in range(len(x)):
        y = z + a * x[k]
        z = y * (1.0 - a)
        got[k] = y
    assert np.array_equal(got, want)
