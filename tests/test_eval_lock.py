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
