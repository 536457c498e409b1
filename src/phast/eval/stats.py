"""Statistics of a sweep: Wilson intervals and the per controller × operator summary."""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from phast.eval.survival import km_median_s

if TYPE_CHECKING:
    from phast.tasks.base import Task

Z95 = 1.959963984540054
"""The two-sided 95 % quantile of the standard normal distribution."""


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (default 95 %).

    With ``p = k/n``: centre ``(p + z²/2n) / (1 + z²/n)``, half-width
    ``z·√(p(1−p)/n + z²/4n²) / (1 + z²/n)``. Unlike the normal approximation it stays inside
    [0, 1] and is not empty at 0 or n successes. No trials: ``(0, 1)``.
    """
    if trials < 0 or successes < 0 or successes > trials:
        raise ValueError(f"need 0 <= successes <= trials, got {successes} of {trials}")
    if trials == 0:
        return (0.0, 1.0)
    n = float(trials)
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2.0 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom
    lo = max(0.0, centre - half)
    hi = min(1.0, centre + half)
    # Exact ends where the formula has them (rounding can leave 1e-17 off 0 or 1).
    if successes == 0:
        lo = 0.0
    if successes == trials:
        hi = 1.0
    return (lo, hi)


def _median(xs: Sequence[float]) -> float | None:
    return float(statistics.median(xs)) if xs else None


def _mean(xs: Sequence[float]) -> float | None:
    return float(statistics.fmean(xs)) if xs else None


def _r(x: float | None, nd: int = 4) -> float | None:
    return None if x is None else round(x, nd)


def summarize(rows: Iterable[Mapping[str, Any]], controllers: Sequence[str] | None = None,
              operators: Sequence[str] | None = None,
              task: type[Task] | None = None) -> list[dict[str, Any]]:
    """One object per controller × operator, in the order given (else first seen).

    ``success_rate`` and ``success_ci95`` (Wilson, [low, high]) over all trials;
    ``median_time_s`` the Kaplan–Meier median time to success, failures censored at the time
    they ended (:mod:`phast.eval.survival`; ``None`` when fewer than half succeed),
    ``median_success_time_s`` the median over successful trials alone, ``median_time_all_s``
    over all; then
    the task's own figures (:meth:`~phast.tasks.base.Task.aggregate`: for pouring, mean
    volumes in ml and spill in percent of what left the bottle), then the loop's, the reasons
    trials ended and the engines they ran on (``engines``: engine → trials).
    """
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault((str(row["controller"]), str(row["operator"])), []).append(row)
    cs = list(controllers) if controllers is not None else list(dict.fromkeys(c for c, _ in groups))
    ops = list(operators) if operators is not None else list(dict.fromkeys(o for _, o in groups))
    out = []
    for c in cs:
        for o in ops:
            g = sorted(groups.get((c, o), []), key=lambda r: int(r["trial"]))
            n = len(g)
            k = sum(1 for r in g if r["success"])
            ok_times = [float(r["time_s"]) for r in g if r["success"]]
            lo, hi = wilson_interval(k, n)
            switches = [float(r["mode_switches"]) for r in g]
            out.append({
                "controller": c,
                "operator": o,
                "trials": n,
                "successes": k,
                "success_rate": _r(k / n if n else 0.0),
                "success_ci95": [round(lo, 4), round(hi, 4)],
                "median_time_s": _r(km_median_s([float(r["time_s"]) for r in g],
                                                [bool(r["success"]) for r in g]), 3),
                "median_success_time_s": _r(_median(ok_times), 3),
                "median_time_all_s": _r(_median([float(r["time_s"]) for r in g]), 3),
                **(task.aggregate(g) if task is not None else {}),
                "mean_mode_switches": _r(_mean(switches), 3),
                "median_mode_switches": _r(_median(switches), 1),
                "mean_path_m": _r(_mean([float(r["path_m"]) for r in g]), 4),
                "mean_input_effort": _r(_mean([float(r["input_effort"]) for r in g]), 4),
                "mean_no_phase_s": _r(_mean([float(r["no_phase_s"]) for r in g]), 3),
                "reasons": dict(sorted(_count(str(r["reason"]) for r in g).items())),
                "engines": dict(sorted(_count(str(r.get("engine", "reference"))
                                              for r in g).items())),
            })
    return out


def _count(xs: Iterable[str]) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in xs:
        out[x] = out.get(x, 0) + 1
    return out
