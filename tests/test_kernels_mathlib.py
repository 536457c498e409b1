"""The kernels' scalar maths rounds exactly as CPython does."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from phast.geometry import quat_mul as ref_mul
from phast.geometry import quat_rotate as ref_rotate
from phast.kernels.mathlib import hamilton, hypot, py_square, rotated

finite = st.floats(allow_nan=False, allow_infinity=False)


@njit(cache=False)
def _hypots(x: np.ndarray, y: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.size):
        out[i] = hypot(x[i], y[i])


@njit(cache=False)
def _squares(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.size):
        out[i] = py_square(x[i])


def test_hypot_is_cpythons_on_a_million_pairs():
    rng = np.random.default_rng(7)
    x = rng.standard_normal(1_000_000) * rng.choice([1e-3, 0.1, 1.0, 30.0], 1_000_000)
    y = rng.standard_normal(1_000_000) * rng.choice([1e-3, 0.1, 1.0, 30.0], 1_000_000)
    out = np.empty_like(x)
    _hypots(x, y, out)
    want = np.array([math.hypot(a, b) for a, b in zip(x.tolist(), y.tolist(), strict=True)])
    assert np.array_equal(out, want)
    # naive sqrt(x² + y²) differs in the last bit often: the test can tell them apart
    assert np.count_nonzero(np.sqrt(x * x + y * y) != want) > 1000


@settings(max_examples=500, deadline=None)
@given(finite, finite)
def test_hypot_edges(a, b):
    assert hypot(a, b) == math.hypot(a, b)


@given(st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 1e-310, 1e308, -1e308, math.inf, -math.inf]),
       st.sampled_from([0.0, 3.0, 5e-324, 1e-310, 1e308, math.inf]))
def test_hypot_special_values(a, b):
    assert hypot(a, b) == math.hypot(a, b)
    assert math.isnan(hypot(math.nan, 1.0))


def test_square_is_cpythons_pow_not_a_product():
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.standard_normal(1_000_000), [0.0, -0.0, 1.0, -1.0, 3.0]])
    out = np.empty_like(x)
    _squares(x, out)
    want = np.array([v ** 2 for v in x.tolist()])
    assert np.array_equal(out, want)
    assert np.count_nonzero(x * x != want) > 0  # libm's pow is not x * x in the last bit


@given(st.lists(st.floats(-2.0, 2.0), min_size=11, max_size=11))
def test_quaternion_helpers_match_geometry(v):
    q = tuple(v[:4])
    assert rotated(*q, *v[4:7]) == ref_rotate(q, tuple(v[4:7]))
    assert hamilton(*q, *v[7:11]) == ref_mul(q, tuple(v[7:11]))
