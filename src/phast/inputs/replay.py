"""Replay recorded input from a CSV file (docs/design.md §6, contract) or a recording.

A recording (``--input replay:FILE.mcap``, written by ``phast run --record`` or ``phast teleop
--record``) replays the input samples as they arrived, with their times: the same person's (or
operator's) input through another controller, a counterfactual replay. Its bad samples and
holds come back too, so the replay holds where the recorded run held.

Format: a header ``t,ux,uy,uz`` or ``t,ux,uy,uz,wx,wy,wz``, then one row per sample: ``t`` in
seconds from the trial's start, the components normalised to [-1, 1] (world frame), rows in
time order. Blank lines and lines starting with ``#`` are ignored.

A file that cannot be read as such (no or wrong header, a ``t`` or value that is not a
number, rows out of time order, no rows) raises :class:`ReplayError` naming the line. Values
that *are* numbers but not usable — ``nan``, ``inf``, out of [-1, 1] — and rows with the wrong
number of fields are kept: the runtime's input stage rejects them and counts them in
``rejected_inputs``, and the robot holds instead of moving on them. Between rows the last
sample holds until the watchdog's timeout; a gap longer than that holds the robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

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
        self.rows = list(rows)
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
        if not Path(argument).is_file():
            raise SourceError(f"no such file {argument}")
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


def read_replay_csv(path: str | Path) -> tuple[list[tuple[float, tuple[float, ...]]], int]:
    """Parse a replay file: the rows and the number of components the header declares."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")  # a spreadsheet's BOM is fine
    except FileNotFoundError:
        raise ReplayError(f"{name}: no such file") from None
    except IsADirectoryError:
        raise ReplayError(f"{name}: is a directory") from None
    except (OSError, UnicodeError) as exc:
        raise ReplayError(f"{name}: cannot read: {exc}") from None
    dim = 0
    rows: list[tuple[float, tuple[float, ...]]] = []
    last_t = -math.inf
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if not dim:
            key = tuple(f.lower() for f in fields)
            if key not in HEADERS:
                raise ReplayError(
                    f"{name}:{lineno}: expected the header 't,ux,uy,uz' or "
                    f"'t,ux,uy,uz,wx,wy,wz', got {line!r}"
                )
            dim = HEADERS[key]
            continue
        try:
            t = float(fields[0])
        except ValueError:
            raise ReplayError(f"{name}:{lineno}: t {fields[0]!r} is not a number") from None
        if not math.isfinite(t) or t < 0.0:
            raise ReplayError(f"{name}:{lineno}: t must be a finite time >= 0 s, got {fields[0]}")
        if t < last_t:
            raise ReplayError(
                f"{name}:{lineno}: t = {t:g} s is earlier than the previous row's "
                f"{last_t:g} s (rows must be in time order)"
            )
        last_t = t
        values = []
        for k, f in enumerate(fields[1:], 1):
            try:
                values.append(float(f))
            except ValueError:
                raise ReplayError(
                    f"{name}:{lineno}: field {k + 1} ({f!r}) is not a number "
                    "(write nan or inf for a bad sample)"
                ) from None
        rows.append((t, tuple(values)))
    if not dim:
        raise ReplayError(f"{name}: empty file (expected the header 't,ux,uy,uz')")
    if not rows:
        raise ReplayError(f"{name}: no samples after the header")
    return rows, dim
