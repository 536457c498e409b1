"""Replay recorded input from a CSV file (docs/design.md §6, contract) or a recording.

A recording (``--input replay:FILE.mcap``, written by ``phast run --record`` or ``phast teleop
--record``) replays the input samples as they arrived, with their times: the same person's (or
operator's) input through another controller, a counterfactual replay. Its bad samples and
holds come back too, so the replay holds where the recorded run held.

Format: a header ``t,ux,uy,uz`` or ``t,ux,uy,uz,wx,wy,wz``, then one row per sample: ``t`` in
seconds from the trial's start, the components normalised to [-1, 1] (world frame), rows in
time order. Blank lines and lines starting with ``#`` are ignored.

A file that cannot be read as such (not a regular file, larger than
:data:`MAX_REPLAY_BYTES`, no or wrong header, a row whose number of fields is not the
header's, a ``t`` or value that is not a decimal number, rows out of time order, no rows)
raises :class:`ReplayError` naming the line. Values that *are* numbers but not usable —
``nan``, ``inf``, out of [-1, 1] — are kept: the runtime's input stage rejects them and counts
them in ``rejected_inputs``, and the robot holds instead of moving on them. The file is read
line by line into two arrays of doubles (:class:`ReplayRows`), about as large as the file.
Between rows the last
sample holds until the watchdog's timeout; a gap longer than that holds the robot.
"""

from __future__ import annotations

import math
import re
from array import array
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, overload

from phast.files import MIB, UserFileError, is_regular_file, open_text
from phast.inputs.base import Sample, SourceError, TrialView

HEADERS = {
    ("t", "ux", "uy", "uz"): 3,
    ("t", "ux", "uy", "uz", "wx", "wy", "wz"): 6,
}


class ReplayError(ValueError):
    """A replay file that cannot be used; the message names the file and line."""


class ReplaySource:
    """Samples from a list of ``(t_s, values)`` rows, delivered when the trial reaches ``t``."""

    mode_switches = 0

    def __init__(self, rows: Sequence[tuple[float, tuple[float, ...]]], dim: int = 3,
                 source: str = "<rows>") -> None:
        self.rows = rows if isinstance(rows, ReplayRows) else list(rows)
        self.dim = dim
        self.source = source
        self.name = f"replay:{source}"
        self._i = 0

    @classmethod
    def from_csv(cls, path: str | Path) -> ReplaySource:
        return cls(*read_replay_csv(path), source=str(path))

    @classmethod
    def from_mcap(cls, path: str | Path) -> ReplaySource:
        """The input of a recording (raises :class:`ReplayError` for a file that is not one)."""
        from phast.formats.recording import (
            RAW_INPUT,
            RecordingError,
            read_recording,
            recorded_input,
        )

        try:
            rows = recorded_input(read_recording(path, topics=(RAW_INPUT,)))
        except RecordingError as exc:
            raise ReplayError(str(exc)) from None
        if not rows:
            raise ReplayError(f"{path}: the recording holds no input samples")
        dim = max((len(values) for _, values in rows), default=3)
        return cls(rows, dim=6 if dim == 6 else 3, source=str(path))

    @classmethod
    def from_spec(cls, argument: str) -> ReplaySource:
        """The source of ``--input replay:FILE.csv`` or ``replay:FILE.mcap`` (``argument`` is
        the file); a missing file is a :class:`~phast.inputs.base.SourceError`."""
        if not argument:
            raise SourceError("replay: name the file, replay:FILE.csv or replay:FILE.mcap")
        if not Path(argument).exists():
            raise SourceError(f"no such file {argument}")
        if not is_regular_file(argument):
            raise SourceError(f"{argument}: not a regular file")
        if argument.lower().endswith(".mcap"):
            return cls.from_mcap(argument)
        return cls.from_csv(argument)

    @property
    def duration_s(self) -> float:
        return self.rows[-1][0] if self.rows else 0.0

    def start(self, view: TrialView | None = None, seed: int = 0) -> None:
        self._i = 0

    def read(self, t: float) -> Sequence[Sample]:
        rows = self.rows
        i = j = self._i
        n = len(rows)
        limit = t + 1e-9
        while j < n and rows[j][0] <= limit:
            j += 1
        if j == i:
            return []
        self._i = j
        return rows[i:j]


MAX_REPLAY_BYTES = 256 * MIB
"""The largest replay CSV read: about a million samples a minute for an hour's trial."""


class ReplayRows(Sequence[tuple[float, tuple[float, ...]]]):
    """The rows of a replay CSV, held compactly: the times and the values in two arrays of
    doubles (8 bytes a number), not a tuple of floats per row. Indexing and slicing give
    ``(t, values)`` rows as a list of tuples would."""

    __slots__ = ("_t", "_u", "dim")

    def __init__(self, dim: int) -> None:
        self.dim = dim
        self._t = array("d")
        self._u = array("d")

    def append(self, t: float, values: Sequence[float]) -> None:
        self._t.append(t)
        self._u.extend(values)

    def __len__(self) -> int:
        return len(self._t)

    def _row(self, k: int) -> tuple[float, tuple[float, ...]]:
        d = self.dim
        return self._t[k], tuple(self._u[k * d:(k + 1) * d])

    @overload
    def __getitem__(self, index: int) -> tuple[float, tuple[float, ...]]: ...

    @overload
    def __getitem__(self, index: slice) -> list[tuple[float, tuple[float, ...]]]: ...

    def __getitem__(self, index: int | slice) -> Any:
        if isinstance(index, slice):
            return [self._row(k) for k in range(*index.indices(len(self._t)))]
        n = len(self._t)
        if not -n <= index < n:
            raise IndexError(index)
        return self._row(index % n)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Sequence):
            return len(other) == len(self) and all(a == b for a, b in zip(self, other, strict=True))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]


def read_replay_csv(path: str | Path) -> tuple[ReplayRows, int]:
    """Parse a replay file: the rows and the number of components the header declares.

    The file is read line by line (a regular file of at most :data:`MAX_REPLAY_BYTES`); every
    row must have the header's number of fields."""
    name = str(path)
    try:
        f = open_text(path, MAX_REPLAY_BYTES, encoding="utf-8-sig")  # a spreadsheet's BOM is fine
    except UserFileError as exc:
        raise ReplayError(str(exc)) from None
    with f:
        try:
            return _parse(f, name)
        except UnicodeDecodeError as exc:
            raise ReplayError(f"{name}: is not UTF-8 text (byte {exc.start} of a line)") from None
        except OSError as exc:
            raise ReplayError(f"{name}: cannot read: {exc.strerror or exc}") from None


def _parse(lines: Iterable[str], name: str) -> tuple[ReplayRows, int]:
    dim = 0
    rows = ReplayRows(3)
    last_t = -math.inf
    for lineno, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if not dim:
            key = tuple(f.lower() for f in fields)
            if key not in HEADERS:
                shown = line if len(line) <= 80 else line[:77] + "..."
                raise ReplayError(
                    f"{name}:{lineno}: expected the header 't,ux,uy,uz' or "
                    f"'t,ux,uy,uz,wx,wy,wz', got {shown!r}"
                )
            dim = HEADERS[key]
            rows = ReplayRows(dim)
            continue
        if len(fields) != dim + 1:
            raise ReplayError(
                f"{name}:{lineno}: {len(fields)} fields, but the header declares {dim + 1} "
                f"(t and {dim} components)"
            )
        t = _number(fields[0], name, lineno, 1)
        if not math.isfinite(t) or t < 0.0:
            raise ReplayError(f"{name}:{lineno}: t must be a finite time >= 0 s, got {fields[0]}")
        if t < last_t:
            raise ReplayError(
                f"{name}:{lineno}: t = {t:g} s is earlier than the previous row's "
                f"{last_t:g} s (rows must be in time order)"
            )
        last_t = t
        rows.append(t, [_number(f, name, lineno, k) for k, f in enumerate(fields[1:], 2)])
    if not dim:
        raise ReplayError(f"{name}: empty file (expected the header 't,ux,uy,uz')")
    if not rows:
        raise ReplayError(f"{name}: no samples after the header")
    return rows, dim


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:inf|infinity|nan)",
                     re.IGNORECASE)
"""A decimal number, ``inf`` or ``nan``: what a spreadsheet writes (no ``1_0``, no hex)."""


def _number(text: str, name: str, lineno: int, field: int) -> float:
    if _NUMBER.fullmatch(text) is None:
        shown = text if len(text) <= 40 else text[:37] + "..."
        what = "t" if field == 1 else f"field {field}"
        hint = "" if field == 1 else " (write nan or inf for a bad sample)"
        raise ReplayError(f"{name}:{lineno}: {what} ({shown!r}) is not a number{hint}")
    return float(text)
