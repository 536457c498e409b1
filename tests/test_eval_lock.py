"""One sweep at a time per output directory (phast.eval.lock)."""

from __future__ import annotations

import os
import socket

import pytest

from phast.eval.lock import LockedError, OutputLock


def test_the_second_holder_is_told_who_holds_the_lock(tmp_path):
    with OutputLock(tmp_path):
        with pytest.raises(LockedError) as err:
            OutputLock(tmp_path).acquire()
        assert f"pid {os.getpid()} on {socket.gethostname()}" in str(err.value)
    with OutputLock(tmp_path):  # released: taken again
        pass


def test_a_stale_lock_file_holds_nothing(tmp_path):
    (tmp_path / ".phast-eval.lock").write_text('{"pid": 1, "host": "gone"}\n')
    lock = OutputLock(tmp_path).acquire()
    assert str(os.getpid()) in (tmp_path / ".phast-eval.lock").read_text()
    lock.release()


def test_the_lock_file_goes_when_the_sweep_ends(tmp_path):
    with OutputLock(tmp_path):
        assert (tmp_path / ".phast-eval.lock").exists()
    assert not (tmp_path / ".phast-eval.lock").exists()


def test_a_lock_file_removed_while_opened_is_not_a_lock(tmp_path, monkeypatch):
    """A sweep that opened the file just before its holder removed it locks the new file."""
    import phast.eval.lock as lock_module

    first = OutputLock(tmp_path).acquire()
    real_open = os.open
    calls = []

    def open_then_release(path, flags, mode=0o777):
        fd = real_open(path, flags, mode)
        if not calls:
            calls.append(path)
            first.release()  # removes the file this descriptor names, and drops its lock
        return fd

    monkeypatch.setattr(lock_module.os, "open", open_then_release)
    second = OutputLock(tmp_path).acquire()
    monkeypatch.undo()
    try:
        with pytest.raises(LockedError):  # the file the path names now is locked
            OutputLock(tmp_path).acquire()
    finally:
        second.release()
    assert not (tmp_path / ".phast-eval.lock").exists()
