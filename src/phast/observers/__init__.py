"""Observers of trials: the trace reports are drawn from (:mod:`~phast.observers.trace`),
rendered frames (:mod:`~phast.observers.frames`), the live terminal view
(:mod:`~phast.observers.live`), MCAP recordings (:mod:`~phast.observers.recorder`). Each is a
:class:`phast.runtime.Observer`, as are the monitors and streams other parts of PHAST attach
to a trial (docs/design.md §2). The modules are loaded when first used."""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "Frame": "phast.observers.frames",
    "FrameObserver": "phast.observers.frames",
    "LiveObserver": "phast.observers.live",
    "TreeMonitor": "phast.observers.live",
    "Recorder": "phast.observers.recorder",
    "Trace": "phast.observers.trace",
    "TraceObserver": "phast.observers.trace",
    "tree_thresholds": "phast.observers.trace",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(name)
