"""Paired statistics against hand-computed and scipy values; censored medians by hand."""

from __future__ import annotations

import math

import pytest
from scipy.stats import binomtest

from phast.eval.paired import PairedTable, holm, mcnemar_exact, newcombe_paired_interval
from phast.eval.survival import km_median_s


def test_exact_mcnemar_by_hand_and_against_scipy():
    # 9 pairs only a, 2 only b: p = 2 · (C(11,0) + C(11,1) + C(11,2)) / 2^11 = 134/2048.
    assert mcnemar_exact(9, 2) == pytest.approx(134 / 2048, abs=1e-12)
    assert mcnemar_exact(2, 9) == pytest.approx(134 / 2048, abs=1e-12)
    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(5, 5) == 1.0
    assert mcnemar_exact(3, 17) == pytest.approx(binomtest(3, 20, 0.5).pvalue)


def _wilson(k, n):
    ci = binomtest(k, n).proportion_ci(method="wilson")
    return ci.low, ci.high


@pytest.mark.parametrize("cells", [(10, 15, 5, 20), (30, 2, 9, 9), (0, 4, 0, 6), (5, 0, 0, 5)])
def test_newcombe_paired_interval_matches_its_formula_with_scipys_wilson(cells):
    a, b, c, d = cells
    n = a + b + c + d
    p1, p2 = (a + b) / n, (a + c) / n
    l1, u1 = _wilson(a + b, n)
    l2, u2 = _wilson(a + c, n)
    margins = (a + b) * (c + d) * (a + c) * (b + d)
    cross = a * d - b * c
    if margins == 0:
        phi = 0.0
    elif cross > n / 2:
        phi = (cross - n / 2) / math.sqrt(margins)
    elif cross >= 0:
        phi = 0.0
    else:
        phi = cross / math.sqrt(margins)
    theta = (b - c) / n
    lo = theta - math.sqrt((p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2)
    hi = theta + math.sqrt((u1 - p1) ** 2 - 2 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2) ** 2)
    got = newcombe_paired_interval(PairedTable(a, b, c, d))
    assert got == pytest.approx((max(-1.0, lo), min(1.0, hi)), abs=1e-9)
    assert got[0] <= theta <= got[1]


def test_newcombe_on_a_table_by_hand():
    # 10 both, 15 only a, 5 only b, 20 neither (n = 50): θ = 0.2; Wilson 95 % of 25/50 is
    # 0.5 ± 0.1336 and of 15/50 (0.1910, 0.4375); ad − bc = 125 > n/2, φ = 100/√(25·25·15·35).
    lo, hi = newcombe_paired_interval(PairedTable(10, 15, 5, 20))
    assert lo == pytest.approx(0.0258, abs=1e-4) and hi == pytest.approx(0.3569, abs=1e-4)


def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04, 0.5 → 4·0.01, max(., 3·0.03), max(., 2·0.04), max(., 0.5)
    assert holm([0.01, 0.04, 0.03, 0.5]) == pytest.approx([0.04, 0.09, 0.09, 0.5])
    assert holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])
    assert holm([]) == []


def test_kaplan_meier_median_censors_failures():
    # Successes at 2, 3, 3, 5 s; two failures censored at the 10 s limit. S drops to 5/6
    # after 2 s and to 3/6 = 0.5 after 3 s: the median is 3 s. The median of the successes
    # alone would be 3 s too, but here the failures decide:
    assert km_median_s([2, 3, 3, 5, 10, 10], [1, 1, 1, 1, 0, 0]) == 3.0
    # 2 of 5 succeed (at 1 and 2 s), 3 censored at 10: S never reaches 0.5: not reached,
    # while the successes alone have a median of 1.5 s.
    assert km_median_s([1, 2, 10, 10, 10], [1, 1, 0, 0, 0]) is None
    # A failure censored early (a collision at 1 s) leaves the risk set: successes at 2 and
    # 4 s of 3 at risk after it: S = 2/3 after 2 s, 1/3 after 4 s: median 4 s.
    assert km_median_s([1, 2, 4, 10], [0, 1, 1, 0]) == 4.0
    assert km_median_s([], []) is None
