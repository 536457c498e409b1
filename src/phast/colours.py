"""The colours of phases, one map for every figure: reports, the evaluation and phase maps.

A phase gets the colour of its position in the order phases are first met (matplotlib's
``tab10`` cycle without its grey, written out so that no plotting library is imported to know
it); "no phase active" (the robot holds) is grey. The same phase name keeps its colour across the trees and
state machines drawn in one figure.
"""

from __future__ import annotations

from collections.abc import Iterable

PHASE_CYCLE: tuple[str, ...] = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#bcbd22", "#17becf",
)
"""Phase colours in the order phases are met."""
NO_PHASE = "#bdbdbd"
"""The colour of ticks in which no phase was active (hold)."""


def phase_colours(*name_lists: Iterable[str]) -> dict[str | None, str]:
    """Phase name → colour for the phases of one or more trees (``None``: no phase)."""
    out: dict[str | None, str] = {None: NO_PHASE}
    k = 0
    for names in name_lists:
        for name in names:
            if name not in out:
                out[name] = PHASE_CYCLE[k % len(PHASE_CYCLE)]
                k += 1
    return out
