"""Node statuses. ``NOT_TICKED`` marks nodes a tick skipped (docs/design.md §3.2)."""

from __future__ import annotations

from enum import IntEnum


class Status(IntEnum):
    NOT_TICKED = 0
    SUCCESS = 1
    FAILURE = 2
    RUNNING = 3

    @property
    def symbol(self) -> str:
        return _SYMBOLS[self]


_SYMBOLS = {
    Status.NOT_TICKED: "·",
    Status.SUCCESS: "✓",
    Status.FAILURE: "✗",
    Status.RUNNING: "…",
}
