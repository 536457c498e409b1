"""A person's device as the input of a trial: :class:`DeviceSource`, an input source (docs/design.md §12).

Each tick the runtime calls :meth:`DeviceSource.read` with the tick's time; the source reads
the device once (:meth:`~phast.devices.base.Device.read`) and turns its sample into the
trial's input, stamped with the tick's time (the device was read at the tick's deadline, so a
recording replays tick for tick):

* **Hold at once** — the sample is :data:`~phast.inputs.base.HOLD` (the input stage holds in
  the same tick) when the device is disconnected, when its reading was rejected or is stuck
  (:class:`~phast.devices.base.Fault`), or when a ``clutch`` is configured and not held (the
  dead-man switch). Each such tick is counted by cause; the first tick of each episode leaves a
  notice (``gamepad disconnected: holding``), and so does the return.
* **Stop** — the ``stop`` button (pressed, not held from the start), or :class:`StopSignal`
  set by Ctrl-C or a closed window, ends the trial cleanly with the reason
  (:class:`~phast.inputs.base.InputEnded`).
* **Mode** — for a controller driven through a modal interface (direct teleoperation, as with
  the JACO's joystick), the ``mode`` button switches the device's linear axes between
  translation and rotation: in rotation mode ``(ux, uy, uz)`` drive ``(wx, wy, wz)``. Switches
  are counted (``mode_switches``, as ``phast eval`` counts a simulated operator's), and so is
  the time they cost: from the press until the person moves again (``mode_switch_s``).
* Otherwise the sample's axes are the input: the linear three for a tree or assisted
  controller, all six for a modal one.

A device with nothing new (a network device that has not sent) gives no sample: the input
stage's watchdog holds when the last one is too old, and a notice says that nothing came.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Any

from phast.devices.base import Device, DeviceSample, Fault
from phast.devices.errors import DeviceError
from phast.devices.registry import open_device
from phast.inputs.base import HOLD, InputEnded, InputError, Sample, TrialView

TRANSLATE, ROTATE = 0, 1
SILENT_NOTICE_S = 1.0
"""After this long without any sample a notice says the device sends nothing."""


class StopSignal:
    """Ends a running device session from anywhere (a signal handler, a window's thread)."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.reason = ""

    def set(self, reason: str) -> None:
        if not self._event.is_set():
            self.reason = reason
            self._event.set()

    def is_set(self) -> bool:
        return self._event.is_set()


class DeviceSource:
    """A device as an :class:`~phast.inputs.base.InputSource` (see the module docstring).

    ``notices`` collects ``(t_s, text)`` for a person to read (the command line prints them);
    the per-cause hold counters and :meth:`summary` are what the session's summary shows.
    """

    def __init__(self, device: Device, *, stop: StopSignal | None = None) -> None:
        self.device = device
        self.name = device.info.spec
        self.stop = stop if stop is not None else StopSignal()
        self.notices: list[tuple[float, str]] = []
        self._has_clutch = bool(device.mapping.buttons_for("clutch"))
        self.start(None, 0)

    def start(self, view: TrialView | None, seed: int) -> None:
        """Reset for a trial (``view.interface == "modal"`` turns the mode button on)."""
        self.modal = view is not None and view.interface == "modal"
        self.mode = TRANSLATE
        self.mode_switches = 0
        self.mode_switch_s = 0.0
        self.disconnected_ticks = 0
        self.fault_ticks = 0
        self.clutch_ticks = 0
        self.samples = 0
        self._switch_t: float | None = None
        self._previous: frozenset[str] | None = None
        self._state = "ok"
        self._last_t = 0.0
        self._silent_noted = False
        self._has_clutch = bool(self.device.mapping.buttons_for("clutch"))

    @property
    def clutch(self) -> bool:
        """Whether a clutch (dead-man switch) is configured."""
        return self._has_clutch

    @property
    def state(self) -> str:
        """``ok``, ``disconnected``, ``rejected``, ``stuck`` or ``clutch`` (why it holds)."""
        return self._state

    def read(self, t: float) -> Sequence[Sample]:
        """This tick's input (see the module docstring)."""
        if self.stop.is_set():
            raise InputEnded(self.stop.reason or "stopped")
        self._last_t = t
        try:
            s = self.device.read()
        except DeviceError as exc:
            raise InputError(str(exc)) from None
        if s is None:
            if self.samples == 0 and not self._silent_noted and t >= SILENT_NOTICE_S:
                self._silent_noted = True
                self._notice(t, f"nothing from {self.name} yet: is it on and sending?")
            return ()
        self.samples += 1
        buttons = s.buttons
        previous = self._previous
        self._previous = buttons
        if "stop" in buttons and previous is not None and "stop" not in previous:
            raise InputEnded(f"stopped with the {self.name} stop button")
        if not s.connected:
            self.disconnected_ticks += 1
            self._enter(t, "disconnected")
            return ((t, HOLD),)
        if s.fault is not Fault.NONE:
            self.fault_ticks += 1
            self._enter(t, "stuck" if s.fault is Fault.STUCK else "rejected")
            return ((t, HOLD),)
        if self.modal and "mode" in buttons and (previous is None or "mode" not in previous):
            self.mode = ROTATE if self.mode == TRANSLATE else TRANSLATE
            self.mode_switches += 1
            if self._switch_t is None:
                self._switch_t = t
        if self._has_clutch and "clutch" not in buttons:
            self.clutch_ticks += 1
            self._enter(t, "clutch")
            return ((t, HOLD),)
        self._enter(t, "ok")
        return ((t, self._values(s, t)),)

    def _values(self, s: DeviceSample, t: float) -> tuple[float, ...]:
        a = s.axes
        if not self.modal:
            return (a[0], a[1], a[2])
        if self._switch_t is not None and (a[0] or a[1] or a[2] or a[3] or a[4] or a[5]):
            self.mode_switch_s += t - self._switch_t
            self._switch_t = None
        if self.mode == TRANSLATE:
            return a
        return (0.0, 0.0, 0.0, _clip(a[3] + a[0]), _clip(a[4] + a[1]), _clip(a[5] + a[2]))

    def _enter(self, t: float, state: str) -> None:
        if state == self._state:
            return
        was = self._state
        self._state = state
        if state == "ok":
            text = {"disconnected": f"{self.name} is back", "clutch": "clutch held: moving"}.get(
                was, f"{self.name} input is good again")
        elif state == "disconnected":
            text = f"{self.name} disconnected: holding until it is back"
        elif state == "clutch":
            text = "clutch let go: holding (hold the clutch to move)"
        else:
            text = f"{self.name} input {state}: holding"
        self._notice(t, text)

    def _notice(self, t: float, text: str) -> None:
        self.notices.append((t, text))

    def summary(self) -> dict[str, Any]:
        """The device's part of a session's summary (counts; times in seconds)."""
        stats = self.device.stats()
        elapsed = max(self._last_t, 1e-9)
        return {
            "spec": self.name,
            "name": self.device.info.name,
            "samples": stats.samples,
            "rejected": stats.rejected,
            "stuck": stats.stuck,
            "dropouts": stats.dropouts,
            "reconnects": stats.reconnects,
            "holds": {"disconnected": self.disconnected_ticks, "fault": self.fault_ticks,
                      "clutch": self.clutch_ticks},
            "clutch": self._has_clutch,
            "mode_switches": self.mode_switches,
            "mode_switch_s": round(self.mode_switch_s, 3),
            "mode_switch_share": round(self.mode_switch_s / elapsed, 4) if self.modal else 0.0,
            "sent_nothing": stats.last_input_t is None and self.samples == 0,
        }

    def close(self) -> None:
        self.device.close()


def _clip(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def open_source(spec: str, **options: Any) -> DeviceSource:
    """The input source of ``--input SPEC`` for a device spec (``gamepad:0``, ``keyboard``).

    Raises :class:`~phast.inputs.base.SourceError` when the device cannot be opened.
    """
    from phast.inputs.base import SourceError

    try:
        return DeviceSource(open_device(spec, **options))
    except DeviceError as exc:
        raise SourceError(str(exc)) from None


__all__ = ["ROTATE", "TRANSLATE", "DeviceSource", "StopSignal", "open_source"]
