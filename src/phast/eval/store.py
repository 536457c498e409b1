"""``trials.csv``: its columns, rows appended and flushed one by one, read back to resume a sweep.

The columns (:class:`Columns`) are the loop's and the task's: the trial (controller,
operator, trial, seed, sim, scene, participant, and the engine it ran on), its outcome
(success, reason, time), the task's outcome metrics (pouring: poured, spilled, left the
bottle, spill %, collision, smallest clearance), the input's and the loop's (path, mode
switches and the time they took, phase transitions, effort — what the operator meant where it
logs it —, time without a phase, rejected inputs, held ticks), the task's other metric
columns (pouring: largest tilts) and the time per phase. Nothing in a row depends on the
machine or the worker count (no wall-clock times), so the same sweep gives the same rows
anywhere; the two engines give the same rows but for the ``engine`` column.

Every finished trial is written as one complete line and flushed at once (a finished batch's
trials together), so a sweep that is interrupted (Ctrl-C, a killed process, a lost machine)
keeps every trial that finished. On opening, an existing file is read: complete rows are kept
(their keys are the finished trials), a last line cut short by the interruption is dropped,
so is a second row of a trial already read (two sweeps that wrote to one directory before it
was locked, :mod:`.lock`), and the file is rewritten only if something had to be dropped. A
file whose header is not this sweep's is refused rather than mixed.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from phast.tasks.base import Task

TRIAL_COLUMNS = ("controller", "operator", "trial", "seed", "sim", "scene", "participant",
                 "engine", "success", "reason", "time_s")
LOOP_COLUMNS = ("path_m", "mode_switches", "mode_switch_s", "phase_transitions", "input_effort",
                "no_phase_s", "rejected_inputs", "held_ticks")
PHASE_COLUMN = "phase_time_s"
_INT = {"trial", "seed", "mode_switches", "phase_transitions", "rejected_inputs", "held_ticks"}
_FLOAT = {"time_s", "path_m", "mode_switch_s", "input_effort", "no_phase_s"}


class StoreError(RuntimeError):
    """A ``trials.csv`` that cannot be resumed (another format, unreadable)."""


class RowError(ValueError):
    """A CSV row that is not a complete trial row."""


@dataclass(frozen=True)
class Columns:
    """The columns of a sweep's ``trials.csv``, in order, and how each is written and read."""

    names: tuple[str, ...]
    ints: frozenset[str]
    floats: frozenset[str]

    @classmethod
    def for_task(cls, task: type[Task]) -> Columns:
        outcome = task.columns("outcome")
        detail = task.columns("detail")
        names = (*TRIAL_COLUMNS, *(m.name for m in outcome), *LOOP_COLUMNS,
                 *(m.name for m in detail), PHASE_COLUMN)
        metrics = (*outcome, *detail)
        return cls(names, frozenset(_INT | {m.name for m in metrics if m.kind == "int"}),
                   frozenset(_FLOAT | {m.name for m in metrics if m.kind == "float"}))

    def format(self, row: Mapping[str, Any]) -> list[str]:
        out = []
        for c in self.names:
            v = row[c]
            if c == PHASE_COLUMN:
                out.append(json.dumps(v, separators=(",", ":")))
            elif c == "success":
                out.append("true" if v else "false")
            elif c in self.floats:
                out.append("" if v is None else _num(v))
            else:
                out.append(str(v))
        return out

    def parse(self, values: Mapping[str, str]) -> dict[str, Any]:
        row: dict[str, Any] = {}
        try:
            for c in self.names:
                v = values[c]
                if v is None:
                    raise RowError(f"column {c!r} is missing")
                if c in self.ints:
                    row[c] = int(v)
                elif c in self.floats:
                    row[c] = None if v == "" else float(v)
                elif c == "success":
                    if v not in ("true", "false"):
                        raise RowError(f"success must be true or false, not {v!r}")
                    row[c] = v == "true"
                elif c == PHASE_COLUMN:
                    row[c] = json.loads(v)
                else:
                    row[c] = v
        except (KeyError, ValueError, TypeError) as exc:
            raise RowError(str(exc)) from None
        return row


def _num(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else str(x)


def _line(values: Iterable[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(list(values))
    return buf.getvalue()


def read_rows(path: Path, columns: Columns) -> tuple[list[dict[str, Any]], int]:
    """Complete rows of ``path`` and how many lines were dropped (cut short, malformed, or a
    trial already read: the first row of a trial is kept)."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise StoreError(f"{path}: not a text file ({exc})") from None
    if not text:
        return [], 0
    lines = text.splitlines(keepends=True)
    header = next(csv.reader([lines[0]]))
    if tuple(header) != columns.names:
        raise StoreError(
            f"{path}: its header is not that of this sweep's trials.csv "
            f"(expected {','.join(columns.names)}); use another --out directory"
        )
    rows: list[dict[str, Any]] = []
    seen: set[tuple[str, str, int]] = set()
    dropped = 0
    for line in lines[1:]:
        if not line.endswith("\n"):
            dropped += 1  # the write the interruption cut short
            continue
        values = next(csv.reader([line]), [])
        if len(values) != len(columns.names):
            dropped += 1
            continue
        try:
            row = columns.parse(dict(zip(columns.names, values, strict=True)))
        except RowError:
            dropped += 1
            continue
        key = (row["controller"], row["operator"], row["seed"])
        if key in seen:  # a trial written twice (two sweeps on one directory): counted once
            dropped += 1
            continue
        seen.add(key)
        rows.append(row)
    return rows, dropped


class ResultStore:
    """Append-only ``trials.csv`` with the keys of the trials it already holds."""

    def __init__(self, path: str | os.PathLike[str], columns: Columns) -> None:
        self.path = Path(path)
        self.columns = columns
        self.rows: list[dict[str, Any]] = []
        self.dropped = 0
        if self.path.exists():
            self.rows, self.dropped = read_rows(self.path, columns)
            if self.dropped:
                self._rewrite()
        self.keys = {(r["controller"], r["operator"], r["seed"]) for r in self.rows}
        self._f: io.TextIOWrapper | None = None

    def _rewrite(self) -> None:
        tmp = self.path.with_name(self.path.name + ".tmp")
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(_line(self.columns.names))
            for row in self.rows:
                f.write(_line(self.columns.format(row)))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)

    def open(self) -> ResultStore:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._f = open(self.path, "a", encoding="utf-8", newline="")  # noqa: SIM115
        if new:
            self._f.write(_line(self.columns.names))
            self._f.flush()
        return self

    def __enter__(self) -> ResultStore:
        return self.open() if self._f is None else self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def has(self, key: tuple[str, str, int]) -> bool:
        return key in self.keys

    def append(self, row: Mapping[str, Any]) -> bool:
        """Write one row and flush it; a key already present is not written twice."""
        key = (row["controller"], row["operator"], row["seed"])
        if key in self.keys:
            return False
        if self._f is None:
            self.open()
        assert self._f is not None
        self._f.write(_line(self.columns.format(row)))
        self._f.flush()
        self.keys.add(key)
        self.rows.append(dict(row))
        return True

    def extend(self, rows: Iterable[Mapping[str, Any]]) -> int:
        """Write rows (a finished batch) as complete lines and flush once; keys already
        present are not written twice. Returns how many were written."""
        if self._f is None:
            self.open()
        assert self._f is not None
        lines = []
        for row in rows:
            key = (row["controller"], row["operator"], row["seed"])
            if key in self.keys:
                continue
            lines.append(_line(self.columns.format(row)))
            self.keys.add(key)
            self.rows.append(dict(row))
        self._f.write("".join(lines))
        self._f.flush()
        return len(lines)

    def close(self) -> None:
        if self._f is not None:
            self._f.flush()
            os.fsync(self._f.fileno())
            self._f.close()
            self._f = None
