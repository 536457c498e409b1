"""Keys from a terminal: a pseudo-terminal stands in for it (legacy and kitty protocol)."""

from __future__ import annotations

import os
import pty
import signal
import termios

import pytest

from phast.devices import open_device


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def terminal():
    master, slave = pty.openpty()
    yield master, slave
    os.close(master)
    os.close(slave)


def drain(fd: int) -> bytes:
    import select

    out = b""
    while select.select([fd], [], [], 0.05)[0]:
        out += os.read(fd, 4096)
    return out


def test_a_plain_terminal_sends_characters_held_by_auto_repeat(terminal):
    master, slave = terminal
    clock = Clock()
    before = termios.tcgetattr(slave)
    kb = open_device("keyboard", terminal_fd=slave, clock=clock, ramp_s=0.0)
    try:
        assert drain(master) == b"\x1b[?u\x1b[c"  # it asked; nobody answered: no kitty protocol
        assert not kb.releases
        attrs = termios.tcgetattr(slave)
        assert not attrs[3] & termios.ICANON and not attrs[3] & termios.ECHO
        assert attrs[3] & termios.ISIG  # Ctrl-C still interrupts
        os.write(master, b"w")
        assert kb.read().axes[0] == 1.0
        clock.t = 0.69
        assert kb.read().axes[0] == 1.0
        clock.t = 0.71  # no auto-repeat arrived: released
        assert kb.read().axes[0] == 0.0
        os.write(master, b"A")  # Shift+A: rotation about y
        assert kb.read().axes == (0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
        clock.t = 2.0
        os.write(master, b"\x1b")
        assert kb.read().buttons == frozenset({"stop"})
        os.write(master, b"\x1b[A")  # an arrow key: ignored, and parsing goes on
        os.write(master, b"m")
        assert kb.read().buttons == frozenset({"stop", "mode"})
    finally:
        kb.close()
    assert termios.tcgetattr(slave) == before


def test_a_kitty_terminal_reports_presses_and_releases(terminal):
    master, slave = terminal
    os.write(master, b"\x1b[?0u\x1b[?62;22c")  # the answers to the query, ready before it is asked
    clock = Clock()
    kb = open_device("keyboard", terminal_fd=slave, clock=clock, ramp_s=0.0)
    try:
        assert kb.releases
        sent = drain(master)
        assert sent.endswith(b"\x1b[>11u")  # the flags were pushed
        os.write(master, b"\x1b[119u")  # w pressed
        clock.t = 5.0  # held however long it is held
        assert kb.read().axes[0] == 1.0
        os.write(master, b"\x1b[119;1:2u")  # repeat
        assert kb.read().axes[0] == 1.0
        os.write(master, b"\x1b[119;1:3u")  # released
        assert kb.read().axes[0] == 0.0
        os.write(master, b"\x1b[57441;2u\x1b[114;2u")  # Shift, then r with Shift
        assert kb.read().axes == (0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        os.write(master, b"\x1b[57441;1:3u")  # Shift released, r still held
        assert kb.read().axes == (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        os.write(master, b"\x1b[114;1:3u\x1b[32u")  # r up, Space down: the clutch works here
        assert kb.read().buttons == frozenset({"clutch"})
        os.write(master, b"\x1b[32;1:3u\x1b[27u")
        assert kb.read().buttons == frozenset({"stop"})
    finally:
        kb.close()
    assert drain(master).endswith(b"\x1b[<u")  # popped on close


def test_ctrl_c_from_a_kitty_terminal_is_still_an_interrupt(terminal):
    master, slave = terminal
    os.write(master, b"\x1b[?0u\x1b[?62c")
    got = []
    old = signal.signal(signal.SIGINT, lambda *a: got.append("SIGINT"))
    try:
        with open_device("keyboard", terminal_fd=slave, ramp_s=0.0) as kb:
            os.write(master, b"\x1b[99;5u")
            kb.read()
    finally:
        signal.signal(signal.SIGINT, old)
    assert got == ["SIGINT"]


def test_a_sequence_split_across_reads_is_joined(terminal):
    master, slave = terminal
    os.write(master, b"\x1b[?0u\x1b[?62c")
    with open_device("keyboard", terminal_fd=slave, ramp_s=0.0) as kb:
        os.write(master, b"\x1b[10")
        assert kb.read().axes[1] == 0.0
        os.write(master, b"0u")  # d pressed
        assert kb.read().axes[1] == -1.0
