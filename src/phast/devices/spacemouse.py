"""3Dconnexion SpaceMice through ``pyspacemouse`` (``spacemouse``, ``spacemouse:N``).

An optional extra: ``pip install 'phast-teleop[spacemouse]'``, plus the system's hidapi library
(Debian/Ubuntu ``apt-get install libhidapi-hidraw0``, macOS ``brew install hidapi``) and, on
Linux, read access to the device's ``/dev/hidraw*`` node (a udev rule granting it, e.g.
``KERNEL=="hidraw*", ATTRS{idVendor}=="256f", MODE="0660", TAG+="uaccess"``).

pyspacemouse decodes the device's HID reports (through ``easyhid``, a binding of hidapi) into six
axes and its buttons. PHAST opens it in its ROS axis convention — x forward (push the cap away
from you), y left, z up (lift the cap), rotations right-handed about them — which is PHAST's
world frame when the SpaceMouse sits square in front of you facing the robot's forward. The axes
are named ``x y z roll pitch yaw``; the buttons have the model's names (``LEFT RIGHT`` on a
SpaceNavigator or SpaceMouse Compact, ``MENU FIT ... BTN_1 ...`` on the larger ones;
``phast devices`` lists them).

Each ``read()`` drains the reports that arrived since the last one (a SpaceMouse sends about
60–125 reports a second per channel) without blocking, so no stale report waits in the queue.
Values are the raw counts / 350, pyspacemouse's scale; full deflection reaches about ±1, so
values up to ±3 are clipped as saturation and larger ones rejected as corrupt. Unplugging makes
hidapi's read fail: ``read()`` then reports ``connected=False`` and tries to reopen the same
model every ``reopen_s`` seconds.

Defaults: all six axes (translation ``ux uy uz`` from ``x y z``, rotation ``wx wy wz`` from
``roll pitch yaw``); deadzone 0.10, radial over translation and over rotation; ``mode`` on the
first button (``LEFT`` where the model has it), no ``clutch``, no ``stop`` (Ctrl-C ends a session).
"""

from __future__ import annotations

import contextlib
import io
import time
from typing import Any

from phast.devices.base import DISCONNECTED, Clock, Device, DeviceInfo, RawReading
from phast.devices.errors import DeviceError
from phast.devices.kind import DeviceKind, KindOption
from phast.devices.mapping import Mapping

SPACEMOUSE_AXES: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")
DEFAULTS_WHERE = "the defaults of spacemouse"
DEFAULTS = Mapping(
    axes=SPACEMOUSE_AXES,
    sticks=(("x", "y", "z"), ("roll", "pitch", "yaw")),
    buttons=(("mode", "LEFT"),),
    where=DEFAULTS_WHERE,
)
REOPEN_S = 0.5
_MAX_REPORTS_PER_READ = 64

_INSTALL = ("the SpaceMouse needs the optional extra: pip install 'phast-teleop[spacemouse]'")
_HIDAPI = ("the SpaceMouse needs the hidapi library: apt-get install libhidapi-hidraw0 "
           "(Debian/Ubuntu), brew install hidapi (macOS)")
_PERMISSION = ("cannot open the SpaceMouse: on Linux this user needs read access to its "
               "/dev/hidraw* node (a udev rule: KERNEL==\"hidraw*\", ATTRS{idVendor}==\"256f\", "
               "MODE=\"0660\", TAG+=\"uaccess\"), or another program holds it")


def _pyspacemouse() -> Any:
    try:
        import pyspacemouse
    except ImportError:
        raise DeviceError(_INSTALL) from None
    return pyspacemouse


def connected_models() -> list[str]:
    """The model names of the connected SpaceMice, in pyspacemouse's order (``spacemouse:N``)."""
    psm = _pyspacemouse()
    try:
        return list(psm.get_connected_devices())
    except (RuntimeError, AttributeError, OSError):
        raise DeviceError(_HIDAPI) from None


def _quiet_open(psm: Any, model: str, index_of_model: int) -> Any:
    """``pyspacemouse.open`` without its "found" line on stdout."""
    with contextlib.redirect_stdout(io.StringIO()):
        return psm.open(device=model, device_index=index_of_model,
                        axis_convention=psm.AxisConvention.ROS, nonblocking=True)


class SpaceMouseDevice(Device):
    """A SpaceMouse read through pyspacemouse (see the module docstring)."""

    kind = "spacemouse"
    raw_limit = 3.0

    def __init__(self, index: int | None, mapping: Mapping, *, clock: Clock = time.monotonic,
                 reopen_s: float = REOPEN_S) -> None:
        self._psm = _pyspacemouse()
        from easyhid import HIDException

        self._hid_errors: tuple[type[BaseException], ...] = (HIDException, OSError)
        models = connected_models()
        spec = "spacemouse" if index is None else f"spacemouse:{index}"
        want = 0 if index is None else index
        if not models:
            raise DeviceError("no SpaceMouse connected: plug it in and run 'phast devices' "
                              "(on Linux, see that this user may read /dev/hidraw*)")
        if want >= len(models):
            raise DeviceError(f"{spec}: only {len(models)} SpaceMouse(s) connected "
                              f"(spacemouse:0 to spacemouse:{len(models) - 1})")
        self._model = models[want]
        self._index_of_model = models[:want].count(self._model)
        self._reopen_s = float(reopen_s)
        self._next_reopen = 0.0
        self._mouse = self._open()
        names = tuple(self._mouse.info.button_names)
        if mapping.where == DEFAULTS_WHERE:
            mapping = mapping.with_button("mode", *(names[:1] if "LEFT" not in names else ("LEFT",)))
        try:
            super().__init__(DeviceInfo(spec, "spacemouse", self._model, SPACEMOUSE_AXES, names),
                             mapping, clock=clock)
        except BaseException:
            self._mouse.close()
            raise

    def _open(self) -> Any:
        try:
            return _quiet_open(self._psm, self._model, self._index_of_model)
        except RuntimeError as exc:
            if "not found" in str(exc) or "No connected" in str(exc):
                raise DeviceError(f"the SpaceMouse {self._model} is not connected") from None
            raise DeviceError(_PERMISSION) from None
        except self._hid_errors:
            raise DeviceError(_PERMISSION) from None

    def _poll(self) -> RawReading | None:
        mouse = self._mouse
        if mouse is None:
            now = self.clock()
            if now < self._next_reopen:
                return DISCONNECTED
            self._next_reopen = now + self._reopen_s
            try:
                if self._model not in connected_models():
                    return DISCONNECTED
                mouse = self._mouse = self._open()
            except DeviceError:
                return DISCONNECTED
        try:
            state = mouse.read()  # one report (or none); its time tells whether one arrived
            for _ in range(_MAX_REPORTS_PER_READ):
                before = state.t
                state = mouse.read()
                if state.t == before:
                    break
        except self._hid_errors:
            with contextlib.suppress(*self._hid_errors):
                mouse.close()
            self._mouse = None
            self._next_reopen = self.clock() + self._reopen_s
            return DISCONNECTED
        mask = 0
        buttons = state.buttons
        for bit in self.used_buttons:
            if bit < len(buttons) and buttons[bit]:
                mask |= 1 << bit
        return RawReading((state.x, state.y, state.z, state.roll, state.pitch, state.yaw), mask)

    def _close(self) -> None:
        if self._mouse is not None:
            with contextlib.suppress(*self._hid_errors):
                self._mouse.close()
            self._mouse = None


def open_spacemouse(arg: str | None, mapping: Mapping, *, clock: Clock = time.monotonic,
                    reopen_s: float = REOPEN_S) -> SpaceMouseDevice:
    index = None
    if arg is not None:
        if not arg.isdigit():
            raise DeviceError(f"spacemouse:{arg}: N must be a number from 0")
        index = int(arg)
    return SpaceMouseDevice(index, mapping, clock=clock, reopen_s=reopen_s)


def list_spacemice() -> list[DeviceInfo]:
    """Every connected SpaceMouse, as ``spacemouse:N`` (empty without the extra or hidapi)."""
    try:
        models = connected_models()
        specs = _pyspacemouse().get_device_specs()
    except DeviceError:
        return []
    return [DeviceInfo(f"spacemouse:{i}", "spacemouse", model, SPACEMOUSE_AXES,
                       tuple(specs[model].button_names) if model in specs else ())
            for i, model in enumerate(models)]


KIND = DeviceKind(
    name="spacemouse",
    open=open_spacemouse,
    defaults=DEFAULTS,
    description="a 3Dconnexion SpaceMouse through pyspacemouse (optional extra)",
    list=list_spacemice,
    options=(KindOption("reopen_s", REOPEN_S, float, "seconds between attempts to reopen it"),),
    arg="N: the N-th connected SpaceMouse, from 0",
    extra="spacemouse",
)
