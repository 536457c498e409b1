"""One sweep at a time per output directory: an exclusive lock on ``DIR/.phast-eval.lock``.

Two ``phast eval`` runs writing the same ``trials.csv`` would both run every trial and write
it twice. :class:`OutputLock` takes an exclusive ``flock`` on a lock file in the directory for
as long as the sweep writes there, and writes into it who holds it (pid, host, start time).
The lock belongs to the open file, so it goes when the process ends however it ends (even
killed with SIGKILL): a lock file left behind by a killed sweep holds nothing. A sweep that
ends (done, failed or interrupted) removes the file while it still holds the lock. A second
sweep on the same directory gets :class:`LockedError`, which says who holds it; one that
opened the file just before it was removed finds, once it holds the lock, that the path no
longer names the file it locked, and tries again with the new one.
"""

from __future__ import annotations

import contextlib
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

        for _ in range(100):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = _holder(fd)
                os.close(fd)
                raise LockedError(f"{self.path.parent} is in use by another phast eval "
                                  f"({holder}); wait for it to finish or use another --out "
                                  "directory") from None
            if _same_file(fd, self.path):
                break
            os.close(fd)  # removed by the sweep that held it: lock the file there now
        else:  # pragma: no cover - a directory whose lock file is replaced without end
            raise LockedError(f"{self.path}: keeps being replaced; use another --out directory")
        info = {"pid": os.getpid(), "host": socket.gethostname(),
                "started": time.strftime("%Y-%m-%d %H:%M:%S %z")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd >= 0:
            if _same_file(self._fd, self.path):
                with contextlib.suppress(OSError):
                    self.path.unlink()  # still holding the lock: nobody else has it now
            os.close(self._fd)  # closing the file drops the lock
            self._fd = -1

    def __enter__(self) -> OutputLock:
        return self.acquire() if self._fd < 0 else self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the open file ``fd``."""
    try:
        here, there = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


def _holder(fd: int) -> str:
    """Who holds the lock, as its file says."""
    try:
        info: Any = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
    except (OSError, ValueError):
        info = {}
    if not isinstance(info, dict) or "pid" not in info:
        return "a process that has not said who it is yet"
    return f"pid {info.get('pid')} on {info.get('host', '?')}, started {info.get('started', '?')}"
