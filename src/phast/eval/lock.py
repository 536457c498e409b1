"""One sweep at a time per output directory: an exclusive lock on ``DIR/.phast-eval.lock``.

Two ``phast eval`` runs writing the same ``trials.csv`` would both run every trial and write
it twice. :class:`OutputLock` takes an exclusive ``flock`` on a lock file in the directory for
as long as the sweep writes there, and writes into it who holds it (pid, host, start time).
The lock belongs to the open file, so it goes when the process ends however it ends (even
killed with SIGKILL): a lock file left behind holds nothing. A second sweep on the same
directory gets :class:`LockedError`, which says who holds it.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path
from typing import Any

LOCK_NAME = ".phast-eval.lock"


class LockedError(RuntimeError):
    """The output directory is in use by another sweep."""


class OutputLock:
    """The exclusive lock of the sweep output directory ``out`` (a context manager)."""

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.path = Path(out) / LOCK_NAME
        self._fd = -1

    def acquire(self) -> OutputLock:
        import fcntl

        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = _holder(fd)
            os.close(fd)
            raise LockedError(f"{self.path.parent} is in use by another phast eval ({holder}); "
                              "wait for it to finish or use another --out directory") from None
        info = {"pid": os.getpid(), "host": socket.gethostname(),
                "started": time.strftime("%Y-%m-%d %H:%M:%S %z")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)  # closing the file drops the lock
            self._fd = -1

    def __enter__(self) -> OutputLock:
        return self.acquire() if self._fd < 0 else self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _holder(fd: int) -> str:
    """Who holds the lock, as its file says."""
    try:
        info: Any = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
    except (OSError, ValueError):
        info = {}
    if not isinstance(info, dict) or "pid" not in info:
        return "a process that has not said who it is yet"
    return f"pid {info.get('pid')} on {info.get('host', '?')}, started {info.get('started', '?')}"
