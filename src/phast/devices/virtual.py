"""A gamepad that exists only in software: SDL's virtual joystick.

``VirtualGamepad`` plugs a device into SDL (``SDL_JoystickAttachVirtual``) that a program moves:
``gamepad`` devices see it exactly as they see a USB gamepad — through the game-controller API
(``layout="controller"``: SDL's standard layout, axes ``leftx lefty rightx righty lefttrigger
righttrigger`` and buttons ``a b x y back guide start leftstick rightstick leftshoulder
rightshoulder dpup dpdown dpleft dpright``) or the joystick API (``layout="joystick"``).
It needs no display, no /dev/uinput and no privileges, so tests, benchmarks and scripted demos
use it. Values set here are seen at the gamepad's next ``read()``.
"""

from __future__ import annotations

from phast.devices import sdl
from phast.devices.errors import DeviceError
from phast.devices.gamepad import CONTROLLER_AXES, CONTROLLER_BUTTONS

_TRIGGERS = ("lefttrigger", "righttrigger")
_STANDARD_BUTTONS = 15  # a .. dpright: the buttons of SDL's virtual controller layout


class VirtualGamepad:
    """A software gamepad (see the module docstring). Use from the thread that reads gamepads."""

    def __init__(self, layout: str = "controller", *, axes: int = 6, buttons: int = 15,
                 hats: int = 0, name: str = "") -> None:
        if layout not in ("controller", "joystick"):
            raise ValueError("layout is 'controller' or 'joystick'")
        self.layout = layout
        self.n_axes = axes if layout == "joystick" else len(CONTROLLER_AXES)
        self.n_buttons = buttons if layout == "joystick" else _STANDARD_BUTTONS
        self.n_hats = hats if layout == "joystick" else 0
        self.name = name
        self._sdl = sdl.acquire()
        self._released = False
        self._index = -1
        self._joystick = None

    @property
    def attached(self) -> bool:
        return self._joystick is not None

    def attach(self) -> None:
        """Plug it in (again)."""
        if self.attached:
            return
        sdl2 = self._sdl
        kind = (sdl2.SDL_JOYSTICK_TYPE_GAMECONTROLLER if self.layout == "controller"
                else sdl2.SDL_JOYSTICK_TYPE_FLIGHT_STICK)
        if self.name:
            desc = sdl2.SDL_VirtualJoystickDesc()
            desc.version = sdl2.SDL_VIRTUAL_JOYSTICK_DESC_VERSION
            desc.type = kind
            desc.naxes = self.n_axes
            desc.nbuttons = self.n_buttons
            desc.nhats = self.n_hats
            self._name_buf = self.name.encode()
            desc.name = self._name_buf
            index = sdl2.SDL_JoystickAttachVirtualEx(desc)
        else:
            index = sdl2.SDL_JoystickAttachVirtual(kind, self.n_axes, self.n_buttons, self.n_hats)
        if index < 0:
            raise DeviceError(f"SDL could not attach a virtual gamepad: {sdl.text(sdl2.SDL_GetError())}")
        js = sdl2.SDL_JoystickOpen(index)
        if not js:
            sdl2.SDL_JoystickDetachVirtual(index)
            raise DeviceError(f"SDL could not open the virtual gamepad: {sdl.text(sdl2.SDL_GetError())}")
        self._index = index
        self._joystick = js
        if self.layout == "controller":
            for trigger in _TRIGGERS:
                self.set_axis(trigger, 0.0)

    def detach(self) -> None:
        """Unplug it."""
        if not self.attached:
            return
        sdl2 = self._sdl
        instance = sdl2.SDL_JoystickInstanceID(self._joystick)
        sdl2.SDL_JoystickClose(self._joystick)
        self._joystick = None
        # The device index may have moved since attaching; find it by its instance id.
        for index in range(sdl2.SDL_NumJoysticks()):
            if sdl2.SDL_JoystickGetDeviceInstanceID(index) == instance:
                sdl2.SDL_JoystickDetachVirtual(index)
                break

    def _axis_index(self, axis: int | str) -> int:
        if isinstance(axis, str):
            if self.layout == "controller" and axis in CONTROLLER_AXES:
                return CONTROLLER_AXES.index(axis)
            if axis.startswith("axis") and axis[4:].isdigit():
                return int(axis[4:])
            raise ValueError(f"unknown axis {axis!r}")
        return axis

    def set_axis(self, axis: int | str, value: float) -> None:
        """Move an axis: −1..1 for sticks, 0..1 for a controller's triggers."""
        if not self.attached:
            return
        i = self._axis_index(axis)
        if self.layout == "controller" and CONTROLLER_AXES[i] in _TRIGGERS:
            raw = round(max(0.0, min(1.0, value)) * 65535.0) - 32768
        else:
            raw = round(max(-1.0, min(1.0, value)) * 32767.0)
        self._sdl.SDL_JoystickSetVirtualAxis(self._joystick, i, raw)

    def set_button(self, button: int | str, pressed: bool) -> None:
        if not self.attached:
            return
        if isinstance(button, str):
            if self.layout == "controller" and button in CONTROLLER_BUTTONS[:_STANDARD_BUTTONS]:
                b = CONTROLLER_BUTTONS.index(button)
            elif button.startswith("button") and button[6:].isdigit():
                b = int(button[6:])
            else:
                raise ValueError(f"unknown button {button!r}")
        else:
            b = button
        self._sdl.SDL_JoystickSetVirtualButton(self._joystick, b, 1 if pressed else 0)

    def set_hat(self, hat: int, bits: int) -> None:
        """Set a hat (bits: up 1, right 2, down 4, left 8)."""
        if self.attached:
            self._sdl.SDL_JoystickSetVirtualHat(self._joystick, hat, bits)

    def close(self) -> None:
        if self._released:
            return
        self.detach()
        self._released = True
        sdl.release()

    def __enter__(self) -> VirtualGamepad:
        self.attach()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["VirtualGamepad"]
