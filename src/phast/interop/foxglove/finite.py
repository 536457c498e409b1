"""The guard that keeps non-finite numbers out of every message.

JSON has no NaN or infinity (Python's ``json`` writes ``NaN``, which other readers reject),
and a NaN pose in Foxglove's 3D panel makes a frame vanish without a word. So before anything
is logged: typed messages (poses, transforms, joint states) are built only from finite values
— a builder returns ``None`` instead, and the caller logs that it dropped the message — and
JSON messages go through :func:`json_safe`, which writes a non-finite number as ``null``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np


def all_finite(values: Iterable[float]) -> bool:
    """Whether every value is a finite number."""
    isfinite = math.isfinite
    try:
        return all(isfinite(v) for v in values)
    except TypeError:
        return False


def array_finite(values: np.ndarray) -> bool:
    """Whether every element of a numeric array is finite."""
    return bool(np.isfinite(values).all())


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` (JSON ``null``), NumPy scalars
    and arrays turned into plain numbers and lists, tuples into lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        return json_safe(value.item())
    return str(value)
