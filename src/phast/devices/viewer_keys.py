"""Keys from MuJoCo's viewer window, with presses and releases, for the keyboard device.

``mujoco.viewer.launch_passive(..., key_callback=cb)`` calls ``cb(keycode)`` on presses only,
and the viewer also acts on its own shortcuts — several of which are the keyboard device's keys
(W wireframe, S shadows, R reflections, F contact forces, Space pause, ...). :class:`ViewerKeys`
fixes both: at the first key press it puts its own GLFW key callback in front of the viewer's
(the viewer and PHAST share one GLFW library; the callback runs on the viewer's thread, which
owns the window). From then on the keys the keyboard device uses reach
:meth:`~phast.devices.keyboard.KeyboardDevice.key_down` / ``key_up`` exactly as pressed and
released — GLFW also releases every key when the window loses the focus — and never reach the
viewer; every other key (Tab, arrows, F1, ...) still goes to the viewer. The viewer's reaction
to that first press is undone by handing it the same press once more (its shortcuts toggle).

Where that is not possible (no GLFW handle), presses are passed on as pulses and the keyboard
treats the window as a source without releases (see :mod:`phast.devices.keyboard`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from phast.devices.keys import KEY_NAMES, KeyAction

KeySink = Callable[[str, KeyAction], None]

_SPECIAL = {32: "space", 256: "escape", 257: "enter", 258: "tab", 259: "backspace",
            340: "shift", 344: "shift"}


def glfw_key_name(keycode: int) -> str | None:
    """The keyboard device's name for a GLFW key code (None for keys it does not know)."""
    if 65 <= keycode <= 90:
        return chr(keycode + 32)
    if 48 <= keycode <= 57:
        return chr(keycode)
    return _SPECIAL.get(keycode)


class ViewerKeys:
    """Routes a MuJoCo viewer's keys to ``sink(name, action)`` (see the module docstring).

    ``keys`` are the key names to take from the viewer (default: every key the keyboard device
    knows); pass :meth:`key_callback` as ``launch_passive``'s ``key_callback``.
    """

    def __init__(self, sink: KeySink, keys: frozenset[str] | None = None) -> None:
        self._sink = sink
        self._keys = frozenset(KEY_NAMES) if keys is None else frozenset(keys)
        self._previous: Any = None
        self._c_callback: Any = None
        self._installed = False
        self._replaying = False
        self.exact = False
        """Whether presses and releases arrive exactly (the GLFW callback is in place)."""
        self.window: Any = None
        """The viewer's GLFW window, once a key was pressed in it."""

    def _ours(self, keycode: int) -> str | None:
        name = glfw_key_name(keycode)
        return name if name is not None and name in self._keys else None

    def _on_key(self, window: Any, key: int, scancode: int, action: int, mods: int) -> None:
        name = self._ours(key)
        if name is None:
            if self._previous:
                self._previous(window, key, scancode, action, mods)
            return
        if action == 0:  # GLFW_RELEASE
            self._sink(name, KeyAction.UP)
        else:  # GLFW_PRESS, GLFW_REPEAT
            self._sink(name, KeyAction.DOWN)

    def key_callback(self, keycode: int) -> None:
        """The viewer's key callback: takes over the window's keys at the first press."""
        if self._replaying:
            return
        if not self._installed:
            self._installed = True
            self._install(keycode)
            return
        if not self.exact:
            name = self._ours(keycode)
            if name is not None:
                self._sink(name, KeyAction.PULSE)

    def _install(self, keycode: int) -> None:
        name = self._ours(keycode)
        try:
            import glfw

            window = glfw.get_current_context()
            if not window:
                raise RuntimeError("no current GLFW window")
            # pyGLFW's set_key_callback would drop the viewer's callback; the raw call returns it.
            lib: Any = glfw
            self._c_callback = lib._GLFWkeyfun(self._on_key)
            self._previous = lib._glfw.glfwSetKeyCallback(window, self._c_callback)
        except Exception:
            if name is not None:
                self._sink(name, KeyAction.PULSE)
            return
        self.exact = True
        self.window = window
        if name is None:
            return
        # Undo the viewer's own reaction to this press: its shortcuts toggle, so press again.
        if self._previous:
            self._replaying = True
            try:
                with contextlib.suppress(Exception):
                    self._previous(window, keycode, glfw.get_key_scancode(keycode), 1, 0)
            finally:
                self._replaying = False
        # The key is held now if GLFW says so (it may have been let go already).
        if glfw.get_key(window, keycode):
            self._sink(name, KeyAction.DOWN)


__all__ = ["ViewerKeys", "glfw_key_name"]
