"""Paired comparisons of two controllers' successes on the same trials (docs/design.md §16).

Two controllers ``a`` and ``b`` ran the same trials (scene, participant, seed). The pairs form
a 2×2 table: both succeeded (``n11``), only ``a`` (``only_a``), only ``b`` (``only_b``),
neither (``n00``), ``n`` pairs in all.

- :func:`mcnemar_exact`: the exact McNemar test, a two-sided binomial test of the discordant
  pairs, ``only_a ~ Bin(only_a + only_b, 1/2)`` under no difference (scipy's
  :func:`~scipy.stats.binomtest`).
- :func:`newcombe_paired_interval`: Newcombe's interval for the paired difference of
  proportions ``θ = (only_a − only_b)/n`` (method 10 of Newcombe, "Improved confidence
  intervals for the difference between binomial proportions based on paired data", Stat Med
  1998): with Wilson intervals ``(l₁, u₁)`` of ``p_a`` and ``(l₂, u₂)`` of ``p_b`` and the
  correlation ``φ``, ``L = θ − √((p_a − l₁)² − 2φ(p_a − l₁)(u₂ − p_b) + (u₂ − p_b)²)``,
  ``U = θ + √((u₁ − p_a)² − 2φ(u₁ − p_a)(p_b − l₂) + (p_b − l₂)²)``; ``φ = C/√(efgh)`` of the
  table's margins, with ``C = ad − bc − n/2`` if ``ad − bc > n/2``, ``0`` if
  ``0 ≤ ad − bc ≤ n/2``, ``ad − bc`` if negative; ``φ = 0`` when a margin is empty.
- :func:`holm`: Holm's step-down adjustment of a family of p-values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from phast.eval.stats import wilson_interval


@dataclass(frozen=True)
class PairedTable:
    """The 2×2 table of paired outcomes (see the module docstring)."""

    n11: int
    only_a: int
    only_b: int
    n00: int

    @property
    def n(self) -> int:
        return self.n11 + self.only_a + self.only_b + self.n00

    @classmethod
    def of(cls, a: Sequence[bool], b: Sequence[bool]) -> PairedTable:
        if len(a) != len(b):
            raise ValueError("paired outcomes of different lengths")
        n11 = sum(1 for x, y in zip(a, b, strict=True) if x and y)
        oa = sum(1 for x, y in zip(a, b, strict=True) if x and not y)
        ob = sum(1 for x, y in zip(a, b, strict=True) if y and not x)
        return cls(n11, oa, ob, len(a) - n11 - oa - ob)


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value of the discordant counts (1 with none)."""
    k = only_a + only_b
    if k == 0:
        return 1.0
    from scipy.stats import binomtest  # imported here: a second to import (see survival)

    return float(min(1.0, binomtest(only_a, k, 0.5, alternative="two-sided").pvalue))


def newcombe_paired_interval(t: PairedTable, z: float | None = None) -> tuple[float, float]:
    """Newcombe's 95 % interval (method 10) for ``p_a − p_b`` (see the module docstring)."""
    n = t.n
    if n == 0:
        return (-1.0, 1.0)
    a, b, c, d = t.n11, t.only_a, t.only_b, t.n00
    pa, pb = (a + b) / n, (a + c) / n
    l1, u1 = wilson_interval(a + b, n) if z is None else wilson_interval(a + b, n, z)
    l2, u2 = wilson_interval(a + c, n) if z is None else wilson_interval(a + c, n, z)
    margins = (a + b) * (c + d) * (a + c) * (b + d)
    phi = 0.0
    if margins > 0:
        cross = a * d - b * c
        num = cross - n / 2.0 if cross > n / 2.0 else (0.0 if cross >= 0 else float(cross))
        phi = num / math.sqrt(margins)
    theta = (b - c) / n
    lower = theta - math.sqrt(max(0.0, (pa - l1) ** 2 - 2.0 * phi * (pa - l1) * (u2 - pb)
                                  + (u2 - pb) ** 2))
    upper = theta + math.sqrt(max(0.0, (u1 - pa) ** 2 - 2.0 * phi * (u1 - pa) * (pb - l2)
                                  + (pb - l2) ** 2))
    return (max(-1.0, lower), min(1.0, upper))


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm-adjusted p-values, in the order given: the ``i``-th smallest ``p`` becomes
    ``max over j ≤ i of min(1, (m − j + 1)·p_(j))``."""
    m = len(pvalues)
    order = sorted(range(m), key=lambda i: pvalues[i])
    out = [0.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * pvalues[i]))
        out[i] = running
    return out
