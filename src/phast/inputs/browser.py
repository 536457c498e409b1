"""Input from a browser page: the studio's keyboard and gamepad operator.

See docs/design.md §12 (devices) and docs/design.md §13 (the studio).

The page reads its keyboard or a gamepad (the browser's Gamepad API), maps it to the six axes
``ux uy uz wx wy wz`` (world frame, each in [-1, 1]) and sends them over the run's websocket
a few dozen times a second, also while nothing is pressed. The server puts each message into
a :class:`BrowserLink` — a mailbox holding the newest axes and buttons — and the trial's
:class:`BrowserInput` reads it once per tick like any other source: a new message is one
sample, stamped with the tick's time; no new message is no sample. So the page goes through
the same input stage as every device: a sample that is not finite or out of range is
rejected and the robot holds, and when the page stops sending (a closed tab, a lost
connection) the watchdog holds the robot after the scene's timeout.

Links are found by name (``browser:NAME`` in :data:`phast.inputs.SOURCES`; the studio names
one per run). A link is written from the server's thread and read from the trial's: each
update replaces one tuple, which Python does atomically, so neither side takes a lock.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from typing import NamedTuple

from phast.inputs.base import Sample, SourceError, TrialView

AXES = 6
"""Components the page sends: ``ux uy uz wx wy wz``."""


class BrowserReading(NamedTuple):
    """The newest message of a page: its number (0: none yet), when it arrived (monotonic s),
    the axes (floats; ``nan`` for what was not a number) and the buttons held (by name)."""

    seq: int
    t: float
    axes: tuple[float, ...]
    buttons: frozenset[str]
    connected: bool


class BrowserLink:
    """The mailbox between one page and one trial (see the module docstring)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._reading = BrowserReading(0, 0.0, (0.0,) * AXES, frozenset(), False)

    def push(self, axes: Sequence[object], buttons: Iterable[object] = ()) -> None:
        """Take one message of the page. Axes that are not numbers become ``nan`` (the input
        stage rejects the sample); buttons are kept by name."""
        values = tuple(_number(v) for v in axes)
        held = frozenset(str(b) for b in buttons)
        self._reading = BrowserReading(self._reading.seq + 1, time.monotonic(), values, held,
                                       True)

    def disconnect(self) -> None:
        """The page went away: no more samples until it sends again."""
        r = self._reading
        self._reading = BrowserReading(r.seq, r.t, r.axes, frozenset(), False)

    def reading(self) -> BrowserReading:
        """The newest message (what a device kind polls)."""
        return self._reading


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    return float(value)


class BrowserInput:
    """An :class:`~phast.inputs.base.InputSource` reading a :class:`BrowserLink`: one sample
    per new message, stamped with the tick's time."""

    mode_switches = 0

    def __init__(self, link: BrowserLink) -> None:
        self.link = link
        self.name = f"browser:{link.name}"
        self._seen = 0

    @classmethod
    def from_spec(cls, argument: str) -> BrowserInput:
        """The source of ``browser:NAME``: the link the studio opened as ``NAME``."""
        link = LINKS.get(argument)
        if link is None:
            names = ", ".join(sorted(LINKS)) or "none is open"
            raise SourceError(f"no browser page is connected as {argument!r} ({names}); "
                              "browser input comes from a run started in phast studio")
        return cls(link)

    def start(self, view: TrialView | None = None, seed: int = 0) -> None:
        self._seen = self.link.reading().seq

    def read(self, t: float) -> Sequence[Sample]:
        r = self.link.reading()
        if r.seq == self._seen or not r.connected:
            return ()
        self._seen = r.seq
        return ((t, r.axes),)


LINKS: dict[str, BrowserLink] = {}
"""The open links by name."""


def open_link(name: str) -> BrowserLink:
    """Open (or return) the link called ``name``."""
    link = LINKS.get(name)
    if link is None:
        link = LINKS[name] = BrowserLink(name)
    return link


def close_link(name: str) -> None:
    """Forget the link called ``name`` (a trial reading it gets no more samples)."""
    link = LINKS.pop(name, None)
    if link is not None:
        link.disconnect()
