"""SDL2 for gamepads and joysticks: loading the library and sharing its joystick subsystem.

PHAST uses SDL through ``pysdl2`` with the library from the ``pysdl2-dll`` wheel (no system SDL
needed). Only SDL's joystick and game-controller subsystems are started — no video, no window,
no ``SDL_VIDEODRIVER`` needed — and SDL's event queue is switched off for them: devices are
*polled*. Each :func:`update` (called by a gamepad's ``read()``) makes SDL read the drivers,
notice devices that appeared or went away, and refresh every open device's state; no thread
runs in the background. SDL's own SIGINT handler is disabled, so Ctrl-C still reaches Python.

SDL's joystick calls belong to one thread: open, read and close gamepads from the same thread
(the control loop's).
"""

from __future__ import annotations

import threading
import warnings
from types import ModuleType

from phast.devices.errors import DeviceError

_lock = threading.Lock()
_users = 0
_sdl: ModuleType | None = None


def load() -> ModuleType:
    """The ``sdl2`` module, its library loaded; :class:`DeviceError` if it is missing."""
    global _sdl
    if _sdl is not None:
        return _sdl
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "Using SDL2 binaries from pysdl2-dll" on every import
            import sdl2
    except ImportError as exc:
        raise DeviceError(
            f"gamepads need SDL2 ({exc}); install it with: pip install pysdl2 pysdl2-dll") from None
    _sdl = sdl2
    return sdl2


def acquire() -> ModuleType:
    """Start SDL's joystick and game-controller subsystems (counted; see :func:`release`)."""
    global _users
    sdl2 = load()
    with _lock:
        if _users == 0:
            sdl2.SDL_SetHint(sdl2.SDL_HINT_NO_SIGNAL_HANDLERS, b"1")
            sdl2.SDL_SetHint(sdl2.SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, b"1")
            if sdl2.SDL_InitSubSystem(sdl2.SDL_INIT_JOYSTICK | sdl2.SDL_INIT_GAMECONTROLLER) != 0:
                reason = sdl2.SDL_GetError().decode(errors="replace")
                raise DeviceError(f"SDL could not start its joystick support: {reason}")
            # Polled, not queued: nothing piles up in SDL's event queue between reads.
            sdl2.SDL_JoystickEventState(sdl2.SDL_IGNORE)
            sdl2.SDL_GameControllerEventState(sdl2.SDL_IGNORE)
        _users += 1
    return sdl2


def release() -> None:
    """Stop SDL's joystick subsystems when the last user releases them."""
    global _users
    sdl2 = load()
    with _lock:
        if _users == 0:
            return
        _users -= 1
        if _users == 0:
            sdl2.SDL_QuitSubSystem(sdl2.SDL_INIT_JOYSTICK | sdl2.SDL_INIT_GAMECONTROLLER)


def update() -> None:
    """Let SDL read the drivers: new and removed devices, fresh state of the open ones."""
    assert _sdl is not None
    _sdl.SDL_JoystickUpdate()


def text(value: bytes | None) -> str:
    """A C string from SDL as text ("" for NULL)."""
    return value.decode("utf-8", errors="replace") if value else ""


__all__ = ["acquire", "load", "release", "text", "update"]
