"""Workers that end with the sweep: a worker process exits when the process that started it
is gone, however it went (SIGKILL included), instead of running trials for nobody.

:func:`exit_with_parent` is called first thing in every worker (the process pool's
initializer; on the Dask cluster that ``phast eval --dask local`` starts, run on every worker). It asks
Linux to kill the worker when its parent dies (``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through
:mod:`ctypes`) and, everywhere, starts a daemon thread that checks once a second whether the
parent is still the one it was, and ends the process at once if not.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1
WATCH_PERIOD_S = 1.0
"""How often the watchdog thread looks at the parent (s)."""


def _parent_death_signal() -> bool:
    """Ask the kernel for SIGKILL when the parent dies (Linux); whether it was granted."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        return int(libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def _gone(parent_pid: int) -> bool:
    return os.getppid() != parent_pid


def _watch(parent_pid: int, period_s: float) -> None:
    while True:
        if _gone(parent_pid):
            os._exit(1)
        time.sleep(period_s)


def exit_with_parent(parent_pid: int | None = None, period_s: float = WATCH_PERIOD_S) -> None:
    """Make this process end when its parent (``parent_pid``, by default the present one)
    ends (see the module docstring)."""
    pid = os.getppid() if parent_pid is None else parent_pid
    _parent_death_signal()
    if _gone(pid):  # it died before the signal was asked for
        os._exit(1)
    threading.Thread(target=_watch, args=(pid, period_s), name="phast-parent-watch",
                     daemon=True).start()


def worker_init(parent_pid: int) -> None:
    """A local worker's initializer: end with the sweep; leave Ctrl-C to it."""
    exit_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
