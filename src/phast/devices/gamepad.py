"""Gamepads and joysticks through SDL2 (``gamepad``, ``gamepad:N``).

``gamepad`` opens the first connected device, ``gamepad:N`` the N-th (from 0, in the order
``phast devices`` lists them). SDL knows most gamepads (Xbox, PlayStation, Switch Pro and many
more) through its game-controller database; those are read through the **game-controller
API**, whose names do not depend on the model: axes ``leftx lefty rightx righty lefttrigger
righttrigger``, buttons ``a b x y back guide start leftstick rightstick leftshoulder
rightshoulder dpup dpdown dpleft dpright`` (and ``misc1 paddle1..4 touchpad`` where present).
A device SDL does not know is read through the **joystick API**: axes ``axis0, axis1, ...``,
buttons ``button0, button1, ...`` and each hat as ``hat0up hat0down hat0left hat0right``.

Axis values are SDL's int16 divided by 32767 (sticks −1..1, triggers 0..1); SDL's y axes point
down (stick pushed forward reads negative), hence the inversions in the defaults.

Defaults (game-controller API): the left stick drives the horizontal plane (forward ``ux``,
left ``uy``), the right stick's vertical the height (``uz``); the rotation axes are not driven
(in direct teleoperation the ``mode`` button switches the stick to rotation, as on the JACO's
joystick); ``a`` is ``mode``, ``start`` is ``stop``; no ``clutch`` (set one, e.g.
``clutch = "rightshoulder"``, for a dead-man switch); deadzone 0.10, radial per stick. A joystick
read through the joystick API gets the same layout on ``axis0..axis3`` and ``button0`` as
``mode`` (only when no ``--device-config`` was given: a file's names are used as written).

**Hot-plug.** When the device goes away, ``read()`` returns a sample with ``connected=False``
(zero axes) on every call until a device comes back: the same model (same SDL GUID) for
``gamepad:N``, any device the mapping fits for ``gamepad``. ``wait=True`` opens even when no
gamepad is connected yet and picks up the first one plugged in. Polling is described in
:mod:`phast.devices.sdl`: no thread, one ``SDL_JoystickUpdate`` per read.
"""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass
from typing import Any

from phast.devices import sdl
from phast.devices.base import DISCONNECTED, Clock, Device, DeviceInfo, RawReading
from phast.devices.errors import DeviceError
from phast.devices.kind import DeviceKind, KindOption
from phast.devices.mapping import Mapping

AXIS_MAX = 32767.0
CONTROLLER_AXES: tuple[str, ...] = ("leftx", "lefty", "rightx", "righty", "lefttrigger", "righttrigger")
CONTROLLER_BUTTONS: tuple[str, ...] = (
    "a", "b", "x", "y", "back", "guide", "start", "leftstick", "rightstick", "leftshoulder",
    "rightshoulder", "dpup", "dpdown", "dpleft", "dpright", "misc1", "paddle1", "paddle2", "paddle3",
    "paddle4", "touchpad")
_HAT_BITS = (("up", 1), ("down", 4), ("left", 8), ("right", 2))  # SDL_HAT_UP/DOWN/LEFT/RIGHT

DEFAULTS_WHERE = "the defaults of gamepad"
DEFAULTS = Mapping(
    axes=("lefty", "leftx", "righty", "", "", ""),
    invert=frozenset({"ux", "uy", "uz"}),
    sticks=(("leftx", "lefty"), ("rightx", "righty")),
    buttons=(("mode", "a"), ("stop", "start")),
    where=DEFAULTS_WHERE,
)


def joystick_defaults(n_axes: int, n_buttons: int) -> Mapping:
    """The default layout for a device read through the joystick API."""
    names = [f"axis{i}" for i in range(n_axes)]
    pick = [names[1] if n_axes > 1 else "", names[0] if n_axes > 0 else "",
            names[3] if n_axes > 3 else (names[2] if n_axes > 2 else "")]
    sticks = [tuple(names[0:2])] if n_axes >= 2 else []
    if n_axes >= 4:
        sticks.append(tuple(names[2:4]))
    return Mapping(axes=(*pick, "", "", ""), invert=frozenset(a for a, s in zip(
        ("ux", "uy", "uz"), pick, strict=True) if s), sticks=tuple(sticks),
        buttons=(("mode", "button0"),) if n_buttons else (), where=DEFAULTS_WHERE)


@dataclass
class _Pad:
    """One open SDL device: its handles and how our axis/button indices map onto SDL's."""

    joystick: Any
    controller: Any  # None when read through the joystick API
    instance_id: int
    guid: str
    name: str
    axis_ids: tuple[int, ...]
    button_ids: tuple[tuple[int, int], ...]
    """(SDL button or hat index, hat bit; 0 for a plain button)."""
    axis_names: tuple[str, ...]
    button_names: tuple[str, ...]

    def close(self) -> None:
        sdl2 = sdl.load()
        if self.controller is not None:
            sdl2.SDL_GameControllerClose(self.controller)
        else:
            sdl2.SDL_JoystickClose(self.joystick)


def _guid(sdl2: Any, index: int) -> str:
    buf = ctypes.create_string_buffer(33)
    sdl2.SDL_JoystickGetGUIDString(sdl2.SDL_JoystickGetDeviceGUID(index), buf, 33)
    return buf.value.decode()


def _open_index(index: int) -> _Pad:
    """Open SDL device ``index`` through the game-controller API if SDL knows it."""
    sdl2 = sdl.load()
    guid = _guid(sdl2, index)
    if sdl2.SDL_IsGameController(index):
        gc = sdl2.SDL_GameControllerOpen(index)
        if not gc:
            raise DeviceError(f"cannot open gamepad {index}: {sdl.text(sdl2.SDL_GetError())}")
        js = sdl2.SDL_GameControllerGetJoystick(gc)
        axes = [a for a in range(sdl2.SDL_CONTROLLER_AXIS_MAX) if sdl2.SDL_GameControllerHasAxis(gc, a)]
        buttons = [b for b in range(sdl2.SDL_CONTROLLER_BUTTON_MAX)
                   if sdl2.SDL_GameControllerHasButton(gc, b)]
        return _Pad(
            joystick=js, controller=gc, instance_id=sdl2.SDL_JoystickInstanceID(js), guid=guid,
            name=sdl.text(sdl2.SDL_GameControllerName(gc)) or "gamepad",
            axis_ids=tuple(axes), button_ids=tuple((b, 0) for b in buttons),
            axis_names=tuple(sdl.text(sdl2.SDL_GameControllerGetStringForAxis(a)) for a in axes),
            button_names=tuple(sdl.text(sdl2.SDL_GameControllerGetStringForButton(b)) for b in buttons))
    js = sdl2.SDL_JoystickOpen(index)
    if not js:
        raise DeviceError(f"cannot open joystick {index}: {sdl.text(sdl2.SDL_GetError())}")
    n_axes = max(0, sdl2.SDL_JoystickNumAxes(js))
    n_buttons = max(0, sdl2.SDL_JoystickNumButtons(js))
    n_hats = max(0, sdl2.SDL_JoystickNumHats(js))
    button_ids = [(b, 0) for b in range(n_buttons)]
    names = [f"button{b}" for b in range(n_buttons)]
    for h in range(n_hats):
        for direction, bit in _HAT_BITS:
            button_ids.append((h, bit))
            names.append(f"hat{h}{direction}")
    return _Pad(
        joystick=js, controller=None, instance_id=sdl2.SDL_JoystickInstanceID(js), guid=guid,
        name=sdl.text(sdl2.SDL_JoystickName(js)) or "joystick",
        axis_ids=tuple(range(n_axes)), button_ids=tuple(button_ids),
        axis_names=tuple(f"axis{i}" for i in range(n_axes)), button_names=tuple(names))


class GamepadDevice(Device):
    """A gamepad or joystick read through SDL (see the module docstring)."""

    kind = "gamepad"
    raw_limit = 1.0001  # int16 −32768 / 32767

    def __init__(self, index: int | None, mapping: Mapping, *, clock: Clock = time.monotonic,
                 wait: bool = False) -> None:
        self._sdl = sdl.acquire()
        self._index = index
        self._user_mapping = mapping
        self._pad: _Pad | None = None
        self._failed: set[int] = set()
        self._spec = "gamepad" if index is None else f"gamepad:{index}"
        try:
            sdl.update()
            count = self._sdl.SDL_NumJoysticks()
            want = 0 if index is None else index
            if want < count:
                pad = _open_index(want)
            elif wait:
                pad = None
            elif count == 0:
                raise DeviceError(
                    "no gamepad connected: plug one in (USB or Bluetooth), check that this user "
                    "may read /dev/input/event* (the 'input' group), and run 'phast devices'; "
                    "or open it with wait=True to pick it up when it appears")
            else:
                raise DeviceError(f"{self._spec}: only {count} gamepad(s) connected "
                                  f"(gamepad:0 to gamepad:{count - 1}); 'phast devices' lists them")
        except BaseException:
            sdl.release()
            raise
        self._guid = pad.guid if pad is not None else ""
        if pad is None:
            info = DeviceInfo(self._spec, "gamepad", "gamepad (not connected yet)", CONTROLLER_AXES,
                              CONTROLLER_BUTTONS)
            mapping_now = mapping
        else:
            info = self._info(pad)
            mapping_now = self._mapping_for(pad)
        try:
            super().__init__(info, mapping_now, clock=clock)
        except BaseException:
            if pad is not None:
                pad.close()
            sdl.release()
            raise
        self._pad = pad
        self._connected = pad is not None
        self._reader = self._bind_reader()

    def _info(self, pad: _Pad) -> DeviceInfo:
        return DeviceInfo(self._spec, "gamepad", pad.name, pad.axis_names, pad.button_names)

    def _mapping_for(self, pad: _Pad) -> Mapping:
        if pad.controller is None and self._user_mapping.where == DEFAULTS_WHERE:
            return joystick_defaults(len(pad.axis_ids), sum(1 for _, bit in pad.button_ids if bit == 0))
        return self._user_mapping

    @property
    def api(self) -> str:
        """``"game-controller"``, ``"joystick"`` or ``""`` when nothing is connected."""
        if self._pad is None:
            return ""
        return "game-controller" if self._pad.controller is not None else "joystick"

    def _bind_reader(self) -> tuple[Any, Any, tuple[tuple[int, int], ...], tuple[tuple[int, int, int], ...]]:
        """What ``_poll`` needs, resolved once: the SDL getters and the indices to read."""
        pad = self._pad
        sdl2 = self._sdl
        if pad is None:
            return (None, None, (), ())
        if pad.controller is not None:
            get_axis = sdl2.SDL_GameControllerGetAxis
            get_button = sdl2.SDL_GameControllerGetButton
            handle = pad.controller
        else:
            get_axis = sdl2.SDL_JoystickGetAxis
            get_button = sdl2.SDL_JoystickGetButton
            handle = pad.joystick
        axes = tuple((i, pad.axis_ids[i]) for i in self.used_axes)
        buttons = tuple((bit, pad.button_ids[bit][0], pad.button_ids[bit][1]) for bit in self.used_buttons)
        return ((handle, get_axis, get_button), sdl2.SDL_JoystickGetHat, axes, buttons)

    def _poll(self) -> RawReading:
        sdl.update()
        pad = self._pad
        if pad is not None and not self._sdl.SDL_JoystickGetAttached(pad.joystick):
            pad.close()
            self._pad = pad = None
            self._reader = self._bind_reader()
        if pad is None:
            if not self._reattach():
                return DISCONNECTED
            pad = self._pad
            assert pad is not None
        getters, get_hat, axes_to_read, buttons_to_read = self._reader
        handle, get_axis, get_button = getters
        values = [0.0] * len(pad.axis_ids)
        for i, sdl_axis in axes_to_read:
            values[i] = get_axis(handle, sdl_axis) / AXIS_MAX
        mask = 0
        for bit, sdl_id, hat_bit in buttons_to_read:
            if hat_bit:
                if get_hat(pad.joystick, sdl_id) & hat_bit:
                    mask |= 1 << bit
            elif get_button(handle, sdl_id):
                mask |= 1 << bit
        return RawReading(tuple(values), mask)

    def _reattach(self) -> bool:
        """Open a device that appeared, if one fits (see the module docstring)."""
        sdl2 = self._sdl
        count = sdl2.SDL_NumJoysticks()
        for index in range(count):
            instance = sdl2.SDL_JoystickGetDeviceInstanceID(index)
            if instance in self._failed:
                continue
            if self._index is not None and self._guid and _guid(sdl2, index) != self._guid:
                continue
            try:
                pad = _open_index(index)
            except DeviceError:
                self._failed.add(instance)
                continue
            try:
                self._rebind(self._info(pad), self._mapping_for(pad))
            except DeviceError as exc:
                pad.close()
                self._failed.add(instance)
                self.notes.append(f"ignored {pad.name!r}: {exc}")
                continue
            self._pad = pad
            if not self._guid:
                self._guid = pad.guid
            self._reader = self._bind_reader()
            return True
        return False

    def _close(self) -> None:
        if self._pad is not None:
            self._pad.close()
            self._pad = None
        sdl.release()


def open_gamepad(arg: str | None, mapping: Mapping, *, clock: Clock = time.monotonic,
                 wait: bool = False) -> GamepadDevice:
    index = None
    if arg is not None:
        if not arg.isdigit():
            raise DeviceError(f"gamepad:{arg}: N must be a number from 0 (gamepad:0 is the first)")
        index = int(arg)
    return GamepadDevice(index, mapping, clock=clock, wait=wait)


def list_gamepads() -> list[DeviceInfo]:
    """Every connected gamepad and joystick, as ``gamepad:N``."""
    try:
        sdl2 = sdl.acquire()
    except DeviceError:
        return []
    try:
        sdl.update()
        found = []
        for index in range(sdl2.SDL_NumJoysticks()):
            try:
                pad = _open_index(index)
            except DeviceError:
                continue
            try:
                found.append(DeviceInfo(f"gamepad:{index}", "gamepad", pad.name, pad.axis_names,
                                        pad.button_names))
            finally:
                pad.close()
        return found
    finally:
        sdl.release()


KIND = DeviceKind(
    name="gamepad",
    open=open_gamepad,
    defaults=DEFAULTS,
    description="a gamepad or joystick through SDL2",
    list=list_gamepads,
    options=(KindOption("wait", False, bool, "open even when no gamepad is connected yet"),),
    arg="N: the N-th connected gamepad, from 0",
)
