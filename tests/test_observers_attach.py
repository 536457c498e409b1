"""The live monitors attached to ``phast run``: ``--groot [PORT]`` and ``--foxglove [PORT]``,
driven end to end through the command line, with clients of the tools' protocols."""

from __future__ import annotations

import asyncio
import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from phast.cli import run_command
from phast.interop.groot2 import Groot2Error
from phast.observers.attach import live_observers

ROOT = Path(__file__).resolve().parents[1]
POUR = ROOT / "activities" / "pour.xml"
SUCCESS = 2  # BT.CPP NodeStatus


def _start(stderr: Path, *args: str) -> subprocess.Popen[bytes]:
    """``phast run`` in real time, its standard error to the file ``stderr``."""
    cmd = [sys.executable, "-c", "from phast.cli import main; main()", "run", str(POUR),
           "--realtime", "--duration", "30", *args]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    with open(stderr, "wb") as err:
        return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=env)


def _announced(proc: subprocess.Popen[bytes], stderr: Path, pattern: str,
               timeout_s: float = 30.0) -> str:
    """The first match of ``pattern`` (its group 1) on the run's standard error."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        m = re.search(pattern, stderr.read_text(errors="replace"))
        if m:
            return m.group(1)
        time.sleep(0.05)
    raise AssertionError(f"no line matching {pattern!r}; stderr: {stderr.read_text()}")


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.mark.slow
def test_groot2_client_follows_phast_run(tmp_path: Path) -> None:
    from btview.client import ConnectionError_, Groot2Client
    from btview.protocol.groot2 import ProtocolError

    err = tmp_path / "stderr.txt"
    proc = _start(err, "--groot", "0")
    try:
        port = int(_announced(proc, err, r"groot2: tcp://127\.0\.0\.1:(\d+)"))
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
def test_foxglove_client_receives_the_3d_channels_of_phast_run(tmp_path: Path) -> None:
    from test_foxglove import receive_from_server

    err = tmp_path / "stderr.txt"
    proc = _start(err, "--foxglove", "0")
    try:
        port = int(_announced(proc, err, r"foxglove: ws://127\.0\.0\.1:(\d+)"))
        got = asyncio.run(receive_from_server(port, {"/tf", "/scene", "/command"}, 20.0))
    finally:
        _stop(proc)
    assert got.get("/tf", 0) >= 1 and got.get("/scene", 0) >= 1 and got.get("/command", 0) >= 1, \
        (got, err.read_text(errors="replace")[-3000:])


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
