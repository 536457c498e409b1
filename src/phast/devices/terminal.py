"""Key events from the terminal, for the keyboard device.

The terminal is put into cbreak mode (no line buffering, no echo; Ctrl-C still sends SIGINT)
and read without blocking whenever the keyboard device is read: no thread. On close (and at
exit) its settings are restored.

At start it asks whether the terminal speaks the kitty keyboard protocol (``CSI ? u``, followed
by a primary-device-attributes request ``CSI c`` that every terminal answers, so the answer
comes within ``query_timeout_s`` either way). If it does, PHAST pushes the flags *disambiguate*,
*report event types* and *report all keys as escape codes* (``CSI > 11 u``; popped with
``CSI < u`` on close): every key then arrives as ``CSI code ; modifiers : event u`` with event 1
press, 2 repeat, 3 release, and keys are held exactly as long as they are held. Ctrl-C then
arrives as a key too and is turned back into SIGINT.

Otherwise only characters arrive — a key's character at the press, then auto-repeats, nothing at
the release — and they are passed on as pulses (see :mod:`phast.devices.keyboard` for how
long a pulse holds a key). A capital letter also pulses ``shift``.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import select
import signal
import termios
import time
import tty
from collections.abc import Callable

from phast.devices.errors import DeviceError
from phast.devices.keys import KeyAction

KITTY_FLAGS = 1 | 2 | 8
"""Disambiguate escape codes, report event types, report all keys as escape codes."""

_KITTY_KEYS = {32: "space", 9: "tab", 13: "enter", 27: "escape", 127: "backspace",
               57441: "shift", 57447: "shift"}
_LEGACY = {" ": "space", "\t": "tab", "\r": "enter", "\n": "enter", "\x7f": "backspace", "\x08": "backspace"}
_EVENTS = {1: KeyAction.DOWN, 2: KeyAction.DOWN, 3: KeyAction.UP}

KeyCallback = Callable[[str, KeyAction], None]


class TerminalKeys:
    """Reads keys from a terminal and reports them to ``on_key(name, action)``."""

    def __init__(self, on_key: KeyCallback, fd: int | None = None, *, kitty: bool = True,
                 query_timeout_s: float = 0.1) -> None:
        self._on_key = on_key
        self._own_fd = fd is None
        if fd is None:
            if not os.isatty(0):
                raise DeviceError("the keyboard reads keys from the terminal, but stdin is not one")
            fd = os.open(os.ttyname(0), os.O_RDWR | os.O_NOCTTY)
        self.fd = fd
        try:
            self._saved: list | None = termios.tcgetattr(fd)
            tty.setcbreak(fd, termios.TCSANOW)
        except termios.error as exc:
            if self._own_fd:
                os.close(fd)
            raise DeviceError(f"cannot put the terminal into key mode: {exc}") from None
        self._buf = b""
        self.kitty = False
        self._pushed = False
        self._answered = False
        atexit.register(self.close)
        if kitty:
            self._query(query_timeout_s)

    def _query(self, timeout_s: float) -> None:
        self._write(b"\x1b[?u\x1b[c")
        deadline = time.monotonic() + timeout_s
        while not self._answered:
            rest = deadline - time.monotonic()
            if rest <= 0.0:
                break
            self._read(rest)
        if self.kitty:
            self._write(b"\x1b[>%du" % KITTY_FLAGS)
            self._pushed = True

    def _write(self, data: bytes) -> None:
        with contextlib.suppress(OSError):
            os.write(self.fd, data)

    def poll(self) -> None:
        """Read what the terminal sent since the last poll (never blocks)."""
        if self._saved is not None:
            self._read(0.0)

    def _read(self, timeout_s: float) -> None:
        try:
            ready, _, _ = select.select([self.fd], [], [], timeout_s)
            if not ready:
                return
            data = os.read(self.fd, 4096)
        except OSError:
            return
        self._buf += data
        self._parse()

    def _parse(self) -> None:
        buf = self._buf
        i = 0
        n = len(buf)
        while i < n:
            c = buf[i]
            if c == 0x1B:
                if i + 1 >= n:
                    self._emit_char("\x1b")  # a lone Escape: sequences arrive in one piece
                    i += 1
                    continue
                nxt = buf[i + 1]
                if nxt == 0x5B:  # CSI
                    j = i + 2
                    while j < n and not 0x40 <= buf[j] <= 0x7E:
                        j += 1
                    if j >= n:
                        break  # incomplete: wait for the rest
                    self._csi(buf[i + 2:j], buf[j])
                    i = j + 1
                    continue
                if nxt == 0x4F:  # SS3: F1-F4, arrows in application mode
                    if i + 2 >= n:
                        break
                    i += 3
                    continue
                i += 1  # Alt+key: the key alone
                continue
            # One UTF-8 character.
            length = 1 if c < 0x80 else (2 if c >> 5 == 6 else (3 if c >> 4 == 14 else 4))
            if i + length > n:
                break
            self._emit_char(buf[i:i + length].decode("utf-8", errors="replace"))
            i += length
        self._buf = buf[i:]

    def _emit_char(self, ch: str) -> None:
        if ch == "\x1b":
            self._on_key("escape", KeyAction.PULSE)
            return
        name = _LEGACY.get(ch)
        if name is not None:
            self._on_key(name, KeyAction.PULSE)
            return
        if len(ch) == 1 and ch.isascii() and ch.isalnum():
            if ch.isupper():
                self._on_key("shift", KeyAction.PULSE)
            self._on_key(ch.lower(), KeyAction.PULSE)

    def _csi(self, params: bytes, final: int) -> None:
        if params.startswith(b"?"):
            if final == 0x75:  # CSI ? flags u: the kitty protocol is spoken
                self.kitty = True
            elif final == 0x63:  # CSI ? ... c: device attributes, the end of the query
                self._answered = True
            return
        if final != 0x75:
            return  # arrows, function keys: not used
        fields = params.split(b";")
        try:
            code = int(fields[0].split(b":")[0] or b"0")
            mods, event = 1, 1
            if len(fields) > 1 and fields[1]:
                parts = fields[1].split(b":")
                mods = int(parts[0] or b"1")
                if len(parts) > 1 and parts[1]:
                    event = int(parts[1])
        except ValueError:
            return
        action = _EVENTS.get(event)
        if action is None:
            return
        bits = mods - 1
        if code == 99 and bits & 4 and action is KeyAction.DOWN:  # Ctrl-C
            os.kill(os.getpid(), signal.SIGINT)
            return
        name = _KITTY_KEYS.get(code)
        if name is None:
            if 65 <= code <= 90 or 97 <= code <= 122 or 48 <= code <= 57:
                name = chr(code).lower()
            else:
                return
        if name != "shift":
            # The modifier bits are the truth about Shift (its own press may predate the protocol).
            self._on_key("shift", KeyAction.DOWN if bits & 1 else KeyAction.UP)
        self._on_key(name, action)

    def close(self) -> None:
        """Restore the terminal (idempotent)."""
        if self._saved is None:
            return
        if self._pushed:
            self._write(b"\x1b[<u")
            self._pushed = False
        with contextlib.suppress(termios.error, OSError):
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
        self._saved = None
        if self._own_fd:
            with contextlib.suppress(OSError):
                os.close(self.fd)
        atexit.unregister(self.close)


__all__ = ["KITTY_FLAGS", "TerminalKeys"]
