"""Figures the studio draws on the server: the phase map (as ``phast check --map`` draws it)
and, at the end of a run, the trial's report. matplotlib's pyplot is not safe to use from two
threads at once; both go through :data:`PLOT_LOCK`."""

from __future__ import annotations

import tempfile
import threading
from collections.abc import Sequence
from pathlib import Path

from phast.analysis.coverage import CoverageReport

PLOT_LOCK = threading.Lock()
"""Held while matplotlib draws."""


def phase_map_svg(report: CoverageReport, features: Sequence[str] | None = None) -> bytes:
    """The tree's phase map as SVG (:func:`phast.analysis.phasemap.draw_phase_map`);
    :class:`ValueError` for an unknown feature."""
    from phast.analysis.phasemap import draw_phase_map

    with PLOT_LOCK, tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "map.svg"
        draw_phase_map(report, target, features)
        return target.read_bytes()
