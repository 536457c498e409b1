"""The keyboard as a device (``keyboard``): hold keys to move.

The keys, in one place (:data:`KEYS`; ``phast teleop --help`` and the on-screen overlay print
:func:`keyboard_help`):

=================  ===============================================================
W / S              +x / −x  (forward / back)
A / D              +y / −y  (left / right)
R / F              +z / −z  (up / down)
Shift + the above  rotation about x, y, z instead (wx, wy, wz, right-handed)
Space              clutch: hold it while moving (when the keys report releases)
M                  mode: translation ↔ rotation (direct teleoperation)
Q or Esc           stop: end the session (Ctrl-C in the terminal does too)
=================  ===============================================================

A held key ramps up (:func:`key_speed`): it starts at a quarter of full speed
(:data:`RAMP_START`) and reaches full speed after :data:`RAMP_S` seconds held, so a tap nudges
and a hold goes on faster (option ``ramp_s``; 0: full speed at once). Each axis then reads
between −1 and +1 (both keys of a pair cancel). The studio's page uses the same keys and the
same ramp (docs/design.md §13). The keyboard's own axes are named
``x y z rx ry rz`` and its buttons are the keys (``a``–``z``, ``0``–``9``, ``space``, ``tab``,
``enter``, ``escape``, ``backspace``, ``shift``), so a ``[device.keyboard]`` mapping can
reassign them (``stop = "x"``). Default deadzone 0 (keys have no rest noise) and no stuck check
(a held key is constant by nature).

Where key events come from
--------------------------
* **A window** (MuJoCo's viewer, the browser studio) calls :meth:`KeyboardDevice.key_down` and
  :meth:`KeyboardDevice.key_up` when it knows presses and releases, or
  :meth:`KeyboardDevice.key_pulse` when it only sees presses and auto-repeats.
* **The terminal** (:mod:`phast.devices.terminal`, when stdin is a terminal): a terminal that
  speaks the kitty keyboard protocol (kitty, foot, WezTerm, Ghostty, ...) reports releases and
  keys behave exactly. Any other terminal only sends a key's character, then its auto-repeats,
  and nothing on release; there a key counts as held for ``repeat_delay_s`` (0.7 s: longer than
  usual auto-repeat delays of 0.25–0.66 s) after its first press and then for ``repeat_gap_s``
  (0.15 s: auto-repeat comes at 10–40 Hz) after each repeat. So the robot stops at most
  0.15 s after a held key is let go, and a single tap moves it for 0.7 s. Terminals repeat only
  the last key pressed: hold one key at a time there. Shift is seen through capital letters.

A clutch needs releases: a terminal without them cannot tell that Space is still held while
another key repeats. Without a source that reports releases, the default Space clutch is
therefore left out (a note says so) and a held key alone moves the robot (it is hold-to-move
anyway); a clutch set in a ``--device-config`` file is kept as given.
"""

from __future__ import annotations

import math
import os
import threading
import time
from typing import Any

from phast.devices.base import Clock, Device, DeviceInfo, RawReading
from phast.devices.errors import DeviceError
from phast.devices.keys import KEY_NAMES, KeyAction, normalize_key
from phast.devices.kind import DeviceKind, KindOption
from phast.devices.mapping import Mapping

KEYS: tuple[tuple[str, str], ...] = (
    ("W / S", "+x / -x (forward / back)"),
    ("A / D", "+y / -y (left / right)"),
    ("R / F", "+z / -z (up / down)"),
    ("Shift + W S A D R F", "rotate about x, y, z instead"),
    ("(hold longer)", "faster: a quarter speed at first, full speed after 1 s held"),
    ("Space", "clutch: hold while moving (where keys report releases)"),
    ("M", "mode: translation <-> rotation (direct teleoperation)"),
    ("Q or Esc", "stop: end the session (also Ctrl-C)"),
)
"""The keyboard's keys and what they do (the single place they are written down)."""

KEY_AXES: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
_AXIS_KEYS = (("w", "s"), ("a", "d"), ("r", "f"))

REPEAT_DELAY_S = 0.7
REPEAT_GAP_S = 0.15
RAMP_START = 0.25
"""The speed of a key just pressed, as a share of full speed."""
RAMP_S = 1.0
"""How long a key is held before it gives full speed (s)."""


def key_speed(held_s: float, ramp_s: float = RAMP_S) -> float:
    """The share of full speed a key held for ``held_s`` seconds gives: :data:`RAMP_START` at
    first, rising linearly to 1 at ``ramp_s`` (1 at once when ``ramp_s`` is 0)."""
    if ramp_s <= 0.0 or held_s >= ramp_s:
        return 1.0
    return RAMP_START + (1.0 - RAMP_START) * max(0.0, held_s) / ramp_s
DEFAULTS_WHERE = "the defaults of keyboard"
DEFAULTS = Mapping(
    axes=KEY_AXES, deadzone=0.0, stuck_s=0.0,
    buttons=(("mode", "m"), ("clutch", "space"), ("stop", "q"), ("stop", "escape")),
    where=DEFAULTS_WHERE,
)


def keyboard_help() -> str:
    """The key table as text (for ``--help`` and the on-screen overlay)."""
    width = max(len(k) for k, _ in KEYS)
    return "\n".join(f"{k:<{width}}  {what}" for k, what in KEYS)


class KeyboardDevice(Device):
    """Key-hold input (see the module docstring). Key events may come from any thread."""

    kind = "keyboard"

    def __init__(self, mapping: Mapping, *, clock: Clock = time.monotonic, terminal: bool | None = None,
                 window: bool = False, window_releases: bool = True, terminal_fd: int | None = None,
                 repeat_delay_s: float = REPEAT_DELAY_S, repeat_gap_s: float = REPEAT_GAP_S,
                 ramp_s: float = RAMP_S) -> None:
        if not (0.0 < repeat_gap_s <= repeat_delay_s and math.isfinite(repeat_delay_s)):
            raise DeviceError("keyboard: need 0 < repeat_gap_s <= repeat_delay_s")
        if not (math.isfinite(ramp_s) and 0.0 <= ramp_s <= 10.0):
            raise DeviceError("keyboard: ramp_s is in [0, 10] s (0: full speed at once)")
        self.ramp_s = float(ramp_s)
        self._since: dict[str, float] = {}
        self.repeat_delay_s = float(repeat_delay_s)
        self.repeat_gap_s = float(repeat_gap_s)
        self._lock = threading.Lock()
        self._until: dict[str, float] = {}
        self._window_releases = bool(window and window_releases)
        self._default_clutch = (mapping.button("clutch") if mapping.where == DEFAULTS_WHERE else "")
        info = DeviceInfo("keyboard", "keyboard", "keyboard", KEY_AXES, KEY_NAMES)
        super().__init__(info, mapping, clock=clock)
        self._full_mapping = mapping
        self._terminal: Any = None
        use_terminal = terminal
        if use_terminal is None:
            use_terminal = terminal_fd is not None or os.isatty(0)
        if use_terminal:
            from phast.devices.terminal import TerminalKeys

            self._terminal = TerminalKeys(self.key_event, fd=terminal_fd)
        elif not window:
            raise DeviceError("the keyboard needs a terminal to read keys from (run phast in one) "
                              "or a window that sends key events (phast teleop --view window)")
        self._update_clutch()

    # -- event API for windows and the terminal ----------------------------------------------

    @property
    def releases(self) -> bool:
        """Whether some key source reports releases (a clutch can be held)."""
        return self._window_releases or bool(self._terminal is not None and self._terminal.kitty)

    def attach_window(self, *, releases: bool) -> None:
        """A window now sends key events (``releases``: it reports key-ups too)."""
        self._window_releases = self._window_releases or releases
        self._update_clutch()

    def key_down(self, key: str, t: float | None = None) -> None:
        """``key`` is held until :meth:`key_up`."""
        self.key_event(key, KeyAction.DOWN, t)

    def key_up(self, key: str, t: float | None = None) -> None:
        self.key_event(key, KeyAction.UP, t)

    def key_pulse(self, key: str, t: float | None = None) -> None:
        """A press or auto-repeat from a source without releases (see the module docstring)."""
        self.key_event(key, KeyAction.PULSE, t)

    def release_all(self) -> None:
        """Every key up (a window lost the focus and will not see the releases)."""
        with self._lock:
            self._until.clear()

    def key_event(self, key: str, action: KeyAction, t: float | None = None) -> None:
        name = normalize_key(key)
        if name is None:
            return
        now = self.clock() if t is None else t
        with self._lock:
            held = self._until.get(name, -math.inf) > now
            if not held and action is not KeyAction.UP:
                self._since[name] = now
            if action is KeyAction.DOWN:
                self._until[name] = math.inf
            elif action is KeyAction.UP:
                self._until.pop(name, None)
            else:
                self._until[name] = now + (self.repeat_gap_s if held else self.repeat_delay_s)

    def held(self, now: float | None = None) -> frozenset[str]:
        """The keys held now."""
        now = self.clock() if now is None else now
        with self._lock:
            return frozenset(k for k, until in self._until.items() if until > now)

    # -- the device ---------------------------------------------------------------------------

    def _poll(self) -> RawReading:
        if self._terminal is not None:
            self._terminal.poll()
        now = self.clock()
        until = self._until
        inf = -math.inf
        since = self._since
        ramp = self.ramp_s

        def speed(key: str) -> float:
            if until.get(key, inf) <= now:
                return 0.0
            return key_speed(now - since.get(key, now), ramp)

        v = [0.0, 0.0, 0.0]
        for k, (plus, minus) in enumerate(_AXIS_KEYS):
            v[k] = speed(plus) - speed(minus)
        if until.get("shift", inf) > now:
            axes: tuple[float, ...] = (0.0, 0.0, 0.0, v[0], v[1], v[2])
        else:
            axes = (v[0], v[1], v[2], 0.0, 0.0, 0.0)
        mask = 0
        for bit in self.used_buttons:
            if until.get(KEY_NAMES[bit], inf) > now:
                mask |= 1 << bit
        return RawReading(axes, mask, True, now)

    def _update_clutch(self) -> None:
        if not self._default_clutch:
            return
        note = (f"the keys here report no releases, so the {self._default_clutch!r} clutch is off: "
                "a held key alone moves the robot")
        if self.releases:
            if self.mapping is not self._full_mapping:
                self._rebind(self.info, self._full_mapping)
            if note in self.notes:
                self.notes.remove(note)
        elif self.mapping.button("clutch"):
            self._rebind(self.info, self._full_mapping.with_button("clutch", ""))
            self.notes.append(note)

    def _close(self) -> None:
        if self._terminal is not None:
            self._terminal.close()
            self._terminal = None


def open_keyboard(arg: str | None, mapping: Mapping, **options: Any) -> KeyboardDevice:
    return KeyboardDevice(mapping, **options)


KIND = DeviceKind(
    name="keyboard",
    open=open_keyboard,
    defaults=DEFAULTS,
    description="key-hold input from the terminal or the 3D window",
    options=(
        KindOption("terminal", None, bool, "read keys from the terminal (default: when stdin is one)"),
        KindOption("window", False, bool, "a window will send key events", in_file=False),
        KindOption("window_releases", True, bool, "the window reports key releases", in_file=False),
        KindOption("terminal_fd", None, int, "the terminal's file descriptor (default: stdin's)",
                   in_file=False),
        KindOption("repeat_delay_s", REPEAT_DELAY_S, float,
                   "without releases: how long a first press counts as held (s)"),
        KindOption("repeat_gap_s", REPEAT_GAP_S, float,
                   "without releases: how long each auto-repeat keeps a key held (s)"),
        KindOption("ramp_s", RAMP_S, float,
                   "how long a key is held before it gives full speed (s; 0: at once)"),
    ),
)
