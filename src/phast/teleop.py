"""A person teleoperating: one real-time trial driven by a device (``phast teleop``).

:func:`run_teleop` runs the closed loop of ``phast run`` — the same input stage, watchdog,
controller, safety stage and robot (docs/design.md §2) — in real time on the deadline clock
(:mod:`phast.runtime.clock`), with a person's device as the input
(:class:`~phast.devices.source.DeviceSource`), and around it:

* the live tree view in the terminal (:class:`~phast.observers.live.LiveObserver`) and the
  device's notices (``gamepad disconnected: holding``) as they happen;
* with ``view="window"``, MuJoCo's viewer (:class:`~phast.observers.viewer.ViewerObserver`)
  with the active phase and the task's features on top; the keyboard reads its keys there,
  and with any device Q or Esc in the window stops;
* ``record``: an MCAP recording (:class:`~phast.observers.recorder.Recorder`) that
  ``phast run TREE --input replay:FILE.mcap`` replays through any controller;
* ``report``: the trial's report page, as ``phast run --report``;
* further observers the caller passes (monitors for other tools).

The session ends when the task is done, at ``duration_s``, with the device's ``stop`` button,
Q or Esc in the window, closing the window, or Ctrl-C (the first one ends the trial cleanly,
a second one interrupts at once) — always with the same result as ``phast run`` and the
device's counts (:meth:`~phast.devices.source.DeviceSource.summary`).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console

from phast.controller import Controller
from phast.devices.keyboard import KEYS, KeyboardDevice
from phast.devices.keys import KeyAction
from phast.devices.source import ROTATE, DeviceSource, StopSignal
from phast.devices.viewer_keys import KeySink
from phast.observers.live import LiveObserver
from phast.robots.base import Simulation
from phast.runtime.observer import Observer, RunningTrial
from phast.runtime.result import TrialResult
from phast.runtime.trial import TrialConfig, run_trial
from phast.scene import Scene

VIEWS = ("window", "none")


@dataclass(frozen=True)
class TeleopResult:
    """A session's outcome: the trial's result, the device's summary, the notices given, and
    the report page if one was written."""

    result: TrialResult
    device: dict[str, Any]
    notices: tuple[tuple[float, str], ...] = ()
    observers: tuple[Observer, ...] = field(default=(), compare=False)

    def to_json(self) -> dict[str, Any]:
        """``phast run``'s object, ``device_dropouts``, the ``device`` summary, the notices."""
        return {**self.result.to_json(), "device_dropouts": self.device["dropouts"],
                "device": self.device,
                "notices": [{"t": round(t, 3), "text": text} for t, text in self.notices]}


class NoticeObserver(Observer):
    """Prints a device source's notices as they come (above the live view on a terminal)."""

    def __init__(self, source: DeviceSource, console: Console | None) -> None:
        self.source = source
        self.console = console
        self._shown = 0

    def on_tick(self, trial: RunningTrial) -> None:
        notices = self.source.notices
        if len(notices) > self._shown:
            for t, text in notices[self._shown:]:
                if self.console is not None:
                    self.console.print(f"[{t:7.2f} s] {text}", markup=False, highlight=False)
            self._shown = len(notices)

    def on_end(self, trial: RunningTrial, result: Any) -> None:
        self.on_tick(trial)


def device_overlay(source: DeviceSource) -> list[tuple[str, str]]:
    """The device's lines of the window's overlay: its state and, when modal, the mode."""
    state = source.state
    text = {"ok": "moving on input", "clutch": "holding: hold the clutch to move",
            "disconnected": "DISCONNECTED: holding until it is back"}.get(
        state, f"input {state}: holding")
    rows = [("device", f"{source.name}: {text}")]
    if source.modal:
        rows.append(("mode", "rotation" if source.mode == ROTATE else "translation"))
    return rows


def stop_keys(stop: StopSignal) -> KeySink:
    """Window keys for a session driven by another device: Q or Esc stops it."""
    def sink(key: str, action: KeyAction) -> None:
        if action is not KeyAction.UP and key in ("q", "escape"):
            stop.set("stopped from the viewer window")
    return sink


@contextlib.contextmanager
def interrupt_stops(stop: StopSignal) -> Iterator[None]:
    """While inside, the first Ctrl-C asks ``stop`` to end the session cleanly; a second one
    interrupts at once. (Only in the main thread; elsewhere nothing changes.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set("stopped with Ctrl-C")

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_teleop(controller: Controller, source: DeviceSource, *, scene: Scene, sim: str = "kinematic",
               rate_hz: float = 100.0, duration_s: float | None = None, view: str = "none",
               record: str | Path | None = None, report: Any = None,
               console: Console | None = None, live: bool = True,
               observers: Sequence[Observer] = (), robot: Simulation | None = None) -> TeleopResult:
    """Run one teleoperation session (see the module docstring).

    ``report`` is a ``(trace, frames)`` pair of observers to attach (the caller writes the
    page); ``robot`` a robot to drive instead of the one ``sim`` names. Raises what
    :func:`~phast.runtime.trial.run_trial` raises before the loop starts, and
    :class:`~phast.observers.viewer.ViewerError` when the window cannot open.
    """
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    stop = source.stop
    attached: list[Observer] = []
    if live:
        attached.append(LiveObserver(console=console))
    attached.append(NoticeObserver(source, console))
    if view == "window":
        from phast.observers.viewer import ViewerObserver

        device = source.device
        sink: KeySink
        if isinstance(device, KeyboardDevice):
            device.attach_window(releases=True)
            sink = device.key_event
            help_rows: Sequence[tuple[str, str]] = KEYS
        else:
            sink = stop_keys(stop)
            help_rows = (("Q or Esc", "stop"),)
        attached.append(ViewerObserver(
            key_sink=sink, overlay=lambda: device_overlay(source), help_text=help_rows,
            on_close=lambda: stop.set("the viewer window was closed")))
    if record is not None:
        from phast.observers.recorder import Recorder

        attached.append(Recorder(record))
    if report is not None:
        attached.extend(report)
    attached.extend(observers)
    config = TrialConfig(controller, scene, source, rate_hz=rate_hz, duration_s=duration_s,
                         sim=sim, realtime=True, robot=robot)
    with interrupt_stops(stop):
        result = run_trial(config, observers=attached)
    return TeleopResult(result, source.summary(), tuple(source.notices), tuple(attached))


__all__ = ["VIEWS", "NoticeObserver", "TeleopResult", "device_overlay", "interrupt_stops",
           "run_teleop"]
