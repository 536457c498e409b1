"""Input: simulated operators, their interfaces and noise, replayed recordings, the registry.

:mod:`phast.inputs.base` says what a source is; :mod:`phast.inputs.operators` (simulated
operators: delay, noise, interface; plan and perception from the task),
:mod:`phast.inputs.presets`, :mod:`phast.inputs.interfaces`, :mod:`phast.inputs.noise` and
:mod:`phast.inputs.replay` are the sources; :mod:`phast.inputs.registry` names them. The
simulated operators import numpy and scipy; they are loaded when first used.
"""

from __future__ import annotations

import importlib
from typing import Any

from phast.inputs.base import HOLD, InputEnded, InputError, InputSource, Sample, SourceError, TrialView
from phast.inputs.presets import OperatorPreset
from phast.inputs.registry import PRESETS, SOURCES

_LAZY = {
    "SimulatedOperator": "phast.inputs.operators",
    "TrialNoise": "phast.inputs.noise",
    "ReplayError": "phast.inputs.replay",
    "ReplaySource": "phast.inputs.replay",
    "read_replay_csv": "phast.inputs.replay",
}

__all__ = [
    "HOLD",
    "PRESETS",
    "SOURCES",
    "InputEnded",
    "InputError",
    "InputSource",
    "OperatorPreset",
    "ReplayError",
    "ReplaySource",
    "Sample",
    "SimulatedOperator",
    "SourceError",
    "TrialNoise",
    "TrialView",
    "read_replay_csv",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(name)
