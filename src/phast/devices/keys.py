"""Key names and key events, shared by the keyboard device and its sources (the terminal, MuJoCo's
viewer window, a browser).

A key is named in lower case (``"w"``, ``"3"``) or by its role (``"space"``, ``"tab"``,
``"enter"``, ``"escape"``, ``"backspace"``, ``"shift"``); :func:`normalize_key` also reads the
names browsers give (``"KeyW"``, ``"Digit3"``, ``" "``, ``"Escape"``, ``"ShiftLeft"``).
"""

from __future__ import annotations

from enum import Enum

KEY_NAMES: tuple[str, ...] = (
    *"abcdefghijklmnopqrstuvwxyz", *"0123456789",
    "space", "tab", "enter", "escape", "backspace", "shift")
"""Every key the keyboard device knows (its buttons, in this order)."""

_ALIASES = {" ": "space", "spacebar": "space", "esc": "escape", "return": "enter", "\t": "tab",
            "\r": "enter", "\n": "enter", "shiftleft": "shift", "shiftright": "shift",
            "left_shift": "shift", "right_shift": "shift", "lshift": "shift", "rshift": "shift"}


class KeyAction(Enum):
    """What a key source reports about a key."""

    DOWN = "down"
    """Pressed (or auto-repeated by a source that reports releases): held until ``UP``."""
    UP = "up"
    PULSE = "pulse"
    """A press or an auto-repeat from a source that reports no releases."""


def normalize_key(name: str) -> str | None:
    """A key's name as the keyboard device knows it (``"W"`` → ``"w"``, ``" "`` → ``"space"``,
    ``"KeyW"``/``"Digit1"`` as browsers name codes), or None for a key it does not use."""
    if not name:
        return None
    if len(name) == 1 and name not in _ALIASES:
        low = name.lower()
        return low if low in KEY_NAMES else None
    low = name.lower()
    if low in _ALIASES:
        return _ALIASES[low]
    if low.startswith("key") and len(low) == 4:
        return low[3] if low[3] in KEY_NAMES else None
    if low.startswith("digit") and len(low) == 6:
        return low[5]
    return low if low in KEY_NAMES else None


__all__ = ["KEY_NAMES", "KeyAction", "normalize_key"]
