"""A studio served by the real command, for tests: ``phast studio --port 0 --no-browser`` in a
subprocess, its one line read for the address and the token."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

LINE = re.compile(r"^studio: (http://([^/:]+|\[[^\]]+\]):(\d+))/\?token=([A-Za-z0-9_-]+)$")


@dataclass(frozen=True)
class LiveStudio:
    url: str  # the line's address, with the token
    base: str  # http://HOST:PORT
    host: str
    port: int
    token: str
    workspace: Path
    process: subprocess.Popen


@contextmanager
def live_studio(workspace: Path, *extra: str) -> Iterator[LiveStudio]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "phast", "studio", "--workspace", str(workspace), "--port", "0",
         "--no-browser", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline().rstrip("\n")
        match = LINE.match(line)
        if match is None:
            proc.kill()
            _, err = proc.communicate(timeout=10)
            raise AssertionError(f"unexpected first line {line!r}; stderr: {err}")
        yield LiveStudio(line.split(" ", 1)[1], match.group(1), match.group(2),
                         int(match.group(3)), match.group(4), workspace, proc)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)
