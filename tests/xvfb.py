"""A virtual X display for tests that open windows (Xvfb, installed by .ci/run)."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path


def _die_with_parent() -> None:
    """In the child: be sent SIGTERM when the test process dies (Linux), so no display is left
    behind by a crashed run."""
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


@contextlib.contextmanager
def xvfb_display(width: int = 1280, height: int = 800) -> Iterator[str]:
    """Start Xvfb on a free display number; yield its name (``":93"``); stop it afterwards."""
    exe = shutil.which("Xvfb")
    if exe is None:
        raise RuntimeError("Xvfb is not installed (apt-get install xvfb; .ci/run does it)")
    for number in range(93, 140):
        if Path(f"/tmp/.X11-unix/X{number}").exists() or Path(f"/tmp/.X{number}-lock").exists():
            continue
        command = [exe, f":{number}", "-screen", "0", f"{width}x{height}x24", "-nolisten", "tcp"]
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and proc.poll() is None:
            if Path(f"/tmp/.X11-unix/X{number}").exists():
                break
            time.sleep(0.05)
        if proc.poll() is not None:
            continue  # lost a race for that number: try the next
        try:
            yield f":{number}"
        finally:
            proc.terminate()
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
        return
    raise RuntimeError("no free X display number for Xvfb")


def xdotool(display: str, *args: str) -> str:
    """Run xdotool on ``display`` (installed by .ci/run); its output."""
    done = subprocess.run(["xdotool", *args], check=True, env={**os.environ, "DISPLAY": display},
                          capture_output=True, text=True, timeout=20)
    return done.stdout


def window_box(display: str, name: str) -> tuple[int, int, int, int]:
    """The screen box (left, top, right, bottom) of the first window whose name has ``name``."""
    out = xdotool(display, "search", "--name", name, "getwindowgeometry", "--shell")
    values = dict(line.split("=", 1) for line in out.split() if "=" in line)
    x, y, w, h = (int(values[k]) for k in ("X", "Y", "WIDTH", "HEIGHT"))
    return (x, y, x + w, y + h)


def screenshot(display: str, path: Path, box: tuple[int, int, int, int] | None = None) -> Path:
    """Save the display (or a box of it) as a PNG."""
    from PIL import ImageGrab

    image = ImageGrab.grab(xdisplay=display)
    if box is not None:
        image = image.crop(box)
    image.save(path)
    return path
