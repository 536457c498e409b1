"""Statistics of a sweep: Wilson intervals and the summary (phast.eval.stats)."""

from __future__ import annotations

import pytest

from phast.eval import summarize, wilson_interval
from phast.tasks.pour import PourTask


@pytest.mark.parametrize(("k", "n", "lo", "hi"), [
    # (p + z²/2n ± z √(p(1−p)/n + z²/4n²)) / (1 + z²/n), z = 1.96, worked by hand
    (0, 10, 0.0, 0.2775),
    (5, 10, 0.2366, 0.7634),
    (8, 10, 0.4902, 0.9433),
    (10, 10, 0.7225, 1.0),
    (1, 1, 0.2065, 1.0),
    (95, 100, 0.8882, 0.9785),
    (30, 200, 0.1071, 0.2061),
])
def test_wilson_interval_hand_computed(k, n, lo, hi):
    a, b = wilson_interval(k, n)
    assert a == pytest.approx(lo, abs=5e-5)
    assert b == pytest.approx(hi, abs=5e-5)


def test_wilson_interval_edges():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert wilson_interval(0, 50)[0] == 0.0
    assert wilson_interval(50, 50)[1] == 1.0
    for bad in ((-1, 5), (6, 5), (1, -1)):
        with pytest.raises(ValueError):
            wilson_interval(*bad)


def _row(controller: str, operator: str, trial: int, success: bool, time_s: float,
         spilled: float = 0.0) -> dict:
    return {"controller": controller, "operator": operator, "trial": trial, "seed": trial,
            "success": success, "time_s": time_s, "poured_ml": 150.0 if success else 20.0,
            "spilled_ml": spilled, "left_bottle_ml": 160.0, "mode_switches": 2,
            "path_m": 1.0, "input_effort": 3.0, "no_phase_s": 0.0,
            "reason": "target reached" if success else "time limit"}


def test_summary_fields():
    rows = [_row("pour", "bci", 0, True, 20.0), _row("pour", "bci", 1, True, 30.0),
            _row("pour", "bci", 2, False, 60.0, spilled=16.0),
            _row("direct", "bci", 0, False, 60.0)]
    s = {(x["controller"], x["operator"]): x
         for x in summarize(rows, ["pour", "direct"], ["bci"], PourTask)}
    pour = s[("pour", "bci")]
    assert pour["trials"] == 3 and pour["successes"] == 2
    assert pour["success_rate"] == pytest.approx(2 / 3, abs=1e-4)
    assert pour["success_ci95"] == [round(x, 4) for x in wilson_interval(2, 3)]
    # Kaplan–Meier, the failure censored at 60 s: S = 2/3 after 20 s, 1/3 after 30 s.
    assert pour["median_time_s"] == 30.0
    assert pour["median_success_time_s"] == 25.0  # successful trials only
    assert pour["median_time_all_s"] == 30.0
    assert pour["mean_spilled_ml"] == pytest.approx(16.0 / 3, abs=1e-3)
    assert pour["max_spill_pct"] == pytest.approx(10.0)
    assert pour["reasons"] == {"target reached": 2, "time limit": 1}
    assert s[("direct", "bci")]["median_time_s"] is None
