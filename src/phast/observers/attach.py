"""The live monitors a command attaches to a trial: Groot2 and Foxglove (docs/design.md §14).

``phast run``, ``phast teleop`` and studio runs all call :func:`live_observers` with what the
user asked for (``--groot [PORT]``, ``--foxglove [PORT]``, ``--record FILE``) and pass the
observers to :func:`phast.runtime.run_trial`. The servers bind when the observers are made, so
a port that is taken is an error before the trial starts.
"""

from __future__ import annotations

from pathlib import Path

from phast.interop.groot2.observer import Groot2Observer
from phast.observers.recorder import Recorder
from phast.runtime.observer import Observer

LOOPBACK = "127.0.0.1"


def live_observers(*, groot: int | None = None, foxglove: int | None = None,
                   record: str | Path | None = None, host: str = LOOPBACK) -> list[Observer]:
    """Observers for a Groot2 server on ``groot`` (and ``groot + 1``), Foxglove's live view on
    ``foxglove`` and a recording to ``record`` (one observer serves both Foxglove sinks).
    Raises :class:`~phast.interop.groot2.Groot2Error`,
    :class:`~phast.interop.foxglove.FoxgloveError` or
    :class:`~phast.formats.recording.RecordingError` when a server cannot listen or the file
    cannot be written; nothing stays open then."""
    out: list[Observer] = []
    try:
        if record is not None or foxglove is not None:
            out.append(Recorder(record, serve=foxglove, host=host))
        if groot is not None:
            out.append(Groot2Observer(groot, host=host))
    except BaseException:
        for obs in out:
            obs.close()
        raise
    return out
