"""The input stage: validation, deadband, watchdog (phast.runtime.input_stage)."""

from __future__ import annotations

import math

import pytest

from phast.runtime.input_stage import InputStage


def test_input_stage_rejects_bad_samples_and_holds():
    stage = InputStage(deadband=0.05, timeout_s=0.25)
    u, ok = stage.update(0.0, [(0.0, (0.5, 0.0, 0.0))])
    assert ok and u[0] > 0
    for bad in [(math.nan, 0.0, 0.0), (math.inf, 0, 0), (1.5, 0, 0), (0.1, 0.2),
                (0.1, 0.2, 0.3, 0.4), ("x", 0, 0), (-1e300, 0, 0)]:
        u, ok = stage.update(0.01, [(0.01, bad)])
        assert not ok and u == (0.0, 0.0, 0.0)
    assert stage.rejected == 7
    u, ok = stage.update(0.02, [(0.02, (0.0, -0.5, 0.0, 0.0, 0.0, 0.3))])
    assert ok and len(u) == 6


def test_deadband_is_radial_continuous_and_keeps_full_deflection():
    stage = InputStage(deadband=0.1, timeout_s=1.0)
    assert stage.filter((0.05, 0.05, 0.0)) == (0.0, 0.0, 0.0)
    just_above = stage.filter((0.1001, 0.0, 0.0))
    assert 0.0 < just_above[0] < 1e-3
    assert stage.filter((1.0, 0.0, 0.0)) == (1.0, 0.0, 0.0)
    assert stage.filter((1.0, 1.0, -1.0)) == (1.0, 1.0, -1.0)
    half = stage.filter((0.55, 0.0, 0.0))
    assert half[0] == pytest.approx(0.5)
    # direction is kept
    x, y, _ = stage.filter((0.3, 0.4, 0.0))
    assert y / x == pytest.approx(0.4 / 0.3)


def test_watchdog_holds_on_stale_input_and_recovers():
    stage = InputStage(deadband=0.0, timeout_s=0.25)
    assert stage.update(0.0, [(0.0, (0.2, 0.0, 0.0))])[1]
    assert stage.update(0.2, [])[1]  # the last sample holds until the timeout
    assert not stage.update(0.3, [])[1]
    assert stage.stale and stage.stale_ticks == 1
    assert stage.update(0.31, [(0.31, (0.2, 0.0, 0.0))])[1]
    assert not stage.stale


def test_a_source_that_says_hold_holds_at_once_without_a_rejection():
    from phast.inputs.base import HOLD

    stage = InputStage(deadband=0.0, timeout_s=1.0)
    assert stage.update(0.0, [(0.0, (0.5, 0.0, 0.0))]) == ((0.5, 0.0, 0.0), True)
    assert stage.update(0.01, [(0.01, HOLD)]) == ((0.0, 0.0, 0.0), False)  # the same tick
    assert not stage.update(0.02, [])[1]  # and until a valid sample comes
    assert stage.source_holds == 1 and stage.rejected == 0 and not stage.stale
    assert stage.update(0.03, [(0.03, [])])[1] is False  # a recording's empty list is one too
    assert stage.update(0.04, [(0.04, (0.1, 0.0, 0.0))]) == ((0.1, 0.0, 0.0), True)
    assert stage.source_holds == 2
