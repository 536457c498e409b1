"""The live monitors attached to ``phast run``: ``--groot [PORT]`` and ``--foxglove [PORT]``,
driven end to end through the command line, with clients of the tools' protocols."""

from __future__ import annotations

import asyncio
import os
import re
import select
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from phast.cli import run_command
from phast.interop.attach import live_observers
from phast.interop.groot2 import Groot2Error

ROOT = Path(__file__).resolve().parents[1]
POUR = ROOT / "activities" / "pour.xml"
SUCCESS = 2  # BT.CPP NodeStatus


def _start(*args: str) -> subprocess.Popen[bytes]:
    cmd = [sys.executable, "-c", "from phast.cli import main; main()", "run", str(POUR),
           "--realtime", "--duration", "30", *args]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)


def _announced(proc: subprocess.Popen[bytes], pattern: str, timeout_s: float = 30.0) -> str:
    """The first line on the run's standard error that matches ``pattern`` (its group 1)."""
    assert proc.stderr is not None
    deadline = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < deadline:
        ready, _, _ = select.select([proc.stderr], [], [], 0.2)
        if not ready:
            if proc.poll() is not None:
                break
            continue
        line = proc.stderr.readline().decode()
        seen.append(line)
        m = re.search(pattern, line)
        if m:
            return m.group(1)
    raise AssertionError(f"no line matching {pattern!r}; stderr: {''.join(seen)}")


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.mark.slow
def test_groot2_client_follows_phast_run() -> None:
    from btview.client import ConnectionError_, Groot2Client
    from btview.protocol.groot2 import ProtocolError

    proc = _start("--groot", "0")
    try:
        port = int(_announced(proc, r"groot2: tcp://127\.0\.0\.1:(\d+)"))
        client = Groot2Client(port=port, timeout_ms=3000)
        try:
            xml = ""
            deadline = time.monotonic() + 20.0
            while not xml and time.monotonic() < deadline:
                try:
                    xml = client.fetch_tree_xml()
                except ProtocolError:  # no tree yet: the trial is being set up
                    time.sleep(0.05)
            root = ET.fromstring(xml)
            phases = {int(el.get("_uid", "0")): el.get("name")
                      for el in root.iter("Sequence")}
            assert set(phases.values()) == {"free_motion", "pour", "approach", "tip"}
            # A port value, as BT.CPP writes it: every node's ports in the tree's XML.
            far = next(el for el in root.iter("Distance") if el.get("name") == "far_from_cup")
            assert far.get("value") == "0.3" and far.get("op") == "gt"

            active_seen: list[str] = []
            snapshots = 0
            while len(set(active_seen)) < 2 and time.monotonic() < deadline + 20.0:
                try:
                    poll = client.poll()
                except ConnectionError_:
                    continue
                assert poll is not None
                snapshots += 1
                active = [name for uid, name in phases.items()
                          if poll.statuses[uid].raw == SUCCESS]
                if active:
                    assert len(active) == 1  # exactly one phase is active per tick
                    active_seen.append(active[0])
                time.sleep(0.05)
            assert active_seen[0] == "free_motion"
            assert len(set(active_seen)) >= 2, active_seen
            # The live value of a condition's feature, on the tree's blackboard.
            board = client.fetch_blackboard(["Pour"])
            assert board is not None
            distance = board["Pour"]["far_from_cup.distance_m"]
            assert 0.0 < distance < 0.8
        finally:
            client.close()
    finally:
        _stop(proc)


@pytest.mark.slow
def test_foxglove_client_receives_the_3d_channels_of_phast_run() -> None:
    from test_foxglove import receive_from_server

    proc = _start("--foxglove", "0")
    try:
        port = int(_announced(proc, r"foxglove: ws://127\.0\.0\.1:(\d+)"))
        got = asyncio.run(receive_from_server(port, {"/tf", "/scene", "/command"}, 20.0))
    finally:
        _stop(proc)
    assert got.get("/tf", 0) >= 1 and got.get("/scene", 0) >= 1 and got.get("/command", 0) >= 1


def test_a_taken_port_is_a_usage_error_before_the_trial(capsys: pytest.CaptureFixture[str]) -> None:
    [first] = live_observers(groot=0)
    try:
        port = first.port  # type: ignore[attr-defined]
        with pytest.raises(Groot2Error):
            live_observers(groot=port, foxglove=0)
        code = run_command(["run", str(POUR), "--duration", "0.1", "--groot", str(port)])
        assert code == 2
        err = capsys.readouterr().err
        assert "phast run: error:" in err and "--groot PORT" in err and "Traceback" not in err
    finally:
        first.close()


def test_groot_and_foxglove_alone_take_their_default_ports() -> None:
    from phast.cli.common import _fill_defaults

    flags = {"--groot": "1667", "--foxglove": "8765"}
    assert _fill_defaults(["t.xml", "--groot"], flags) == ["t.xml", "--groot", "1667"]
    assert _fill_defaults(["--groot", "t.xml"], flags) == ["--groot", "1667", "t.xml"]
    assert _fill_defaults(["--groot", "1700", "--foxglove", "--json"], flags) == [
        "--groot", "1700", "--foxglove", "8765", "--json"]
    assert _fill_defaults(["--", "--groot"], flags) == ["--", "--groot"]
