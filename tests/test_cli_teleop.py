"""``phast teleop`` and ``phast devices`` (docs/design.md §12): a session from the command line,
the device list, and user errors without a traceback."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from phast.cli import app
from phast.devices.virtual import VirtualGamepad

ROOT = Path(__file__).resolve().parents[1]
POUR = str(ROOT / "activities" / "pour.xml")
runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, list(args))


@pytest.fixture(autouse=True)
def no_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


def test_devices_lists_nothing_when_nothing_is_connected_and_a_pad_when_one_is():
    res = run("devices", "--json")
    assert res.exit_code == 0, res.output
    before = json.loads(res.stdout)
    assert isinstance(before, list)
    with VirtualGamepad():
        res = run("devices", "--json")
        listed = json.loads(res.stdout)
        assert len(listed) == len(before) + 1
        pad = listed[-1]
        assert set(pad) == {"spec", "kind", "name", "axes", "buttons"}
        assert pad["spec"].startswith("gamepad:") and pad["name"] == "Virtual Controller"
        assert "lefty" in pad["axes"] and "start" in pad["buttons"]
        res = run("devices")
        assert "Virtual Controller" in res.stdout and "keyboard" in res.stdout


def test_devices_prints_a_kinds_defaults_as_a_file_to_start_from(tmp_path):
    res = run("devices", "--config", "gamepad")
    assert res.exit_code == 0
    assert "[device.gamepad]" in res.stdout and 'stop = "start"' in res.stdout
    res = run("devices", "--config", "joypad")
    assert res.exit_code == 2 and "unknown device 'joypad'" in res.stderr


@pytest.mark.slow
def test_a_session_from_the_command_line_with_the_json_summary(tmp_path):
    record = tmp_path / "s.mcap"
    done = threading.Event()
    with VirtualGamepad() as pad:
        def hand():
            """Forward for a while, then tap the stop button until the session ends."""
            time.sleep(0.5)
            while not done.is_set():
                pad.set_button("start", True)
                time.sleep(0.1)
                pad.set_button("start", False)
                time.sleep(0.1)

        pad.set_axis("lefty", -1.0)
        thread = threading.Thread(target=hand)
        thread.start()
        try:
            res = run("teleop", POUR, "--device", "gamepad", "--json", "--duration", "20",
                      "--record", str(record))
        finally:
            done.set()
            thread.join()
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["reason"] == "stopped with the gamepad stop button"
    assert data["realtime"] is True
    assert {"success", "time_s", "poured_ml", "ticks", "phase_time_s", "rejected_inputs",
            "tick_us"} <= set(data)
    device = data["device"]
    assert device["spec"] == "gamepad" and device["dropouts"] == data["device_dropouts"] == 0
    assert set(device["holds"]) == {"disconnected", "fault", "clutch"}
    assert data["path_m"] > 0.0  # it moved forward before the stop
    assert record.is_file()
    res = run("run", "direct", "--input", f"replay:{record}", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["operator"] == f"replay:{record}"


@pytest.mark.slow
def test_the_text_summary_has_the_device_counts():
    with VirtualGamepad() as pad:
        pad.set_axis("leftx", 0.5)
        res = run("teleop", POUR, "--device", "gamepad", "--duration", "0.3")
    assert res.exit_code == 0, res.output
    assert "pour with gamepad" in res.stdout and "duration over" in res.stdout
    assert "device gamepad (Virtual Controller):" in res.stdout
    assert "0 dropouts" in res.stdout


@pytest.mark.parametrize(("args", "code", "message"), [
    (("teleop", "missing.xml", "--device", "gamepad"), 2, "no such tree file"),
    (("teleop", POUR, "--device", "joypad"), 2, "unknown device 'joypad'"),
    (("teleop", POUR, "--device", "gamepad"), 2, "no gamepad connected: plug one in"),
    (("teleop", POUR, "--device", "gamepad:x"), 2, "N must be a number"),
    (("teleop", POUR, "--device", "keyboard"), 2, "the keyboard needs a terminal"),
    (("teleop", POUR, "--device", "spacemouse"), 2, "SpaceMouse"),
    (("teleop", POUR, "--device-config", "missing.toml"), 2, "no such file"),
    (("teleop", POUR, "--view", "window"), 2, "no display here"),
    (("teleop", POUR, "--view", "vr"), 2, "choose window or none"),
    (("teleop", POUR, "--rate", "0"), 2, "--rate"),
    (("teleop", POUR, "--sim", "gazebo"), 2, "unknown simulation"),
    (("teleop", POUR, "--record", "/no/such/dir/x.mcap"), 2, "does not exist"),
])
def test_usage_errors_exit_2_without_a_traceback(args, code, message):
    res = run(*args)
    assert res.exit_code == code, res.output
    assert message in res.stderr
    assert "Traceback" not in res.output


def test_a_bad_mapping_file_is_invalid_input_with_its_location(tmp_path):
    cfg = tmp_path / "pad.toml"
    cfg.write_text("[device]\ndeadzone = 2\n")
    with VirtualGamepad():
        res = run("teleop", POUR, "--device", "gamepad", "--device-config", str(cfg))
    assert res.exit_code == 1, res.output
    assert f"{cfg}: [device] deadzone: 2 is not in [0, 1)" in res.stderr
    assert "Traceback" not in res.output


def test_teleop_help_shows_the_keys():
    res = run("teleop", "--help")
    assert res.exit_code == 0
    for text in ("W / S", "Shift", "Space", "clutch", "Q or Esc", "gamepad:N"):
        assert text in res.stdout


@pytest.mark.slow
def test_a_device_is_an_input_of_phast_run_too_and_runs_in_real_time():
    with VirtualGamepad() as pad:
        pad.set_axis("lefty", -1.0)
        res = run("run", POUR, "--input", "gamepad", "--duration", "0.3", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["operator"] == "gamepad" and data["realtime"] is True
    assert data["path_m"] > 0.0 and data["held_ticks"] == 0


@pytest.mark.slow
def test_a_session_with_a_report(tmp_path):
    with VirtualGamepad() as pad:
        pad.set_axis("lefty", -1.0)
        res = run("teleop", POUR, "--device", "gamepad", "--duration", "0.5", "--report",
                  str(tmp_path / "report"))
    assert res.exit_code == 0, res.output
    assert (tmp_path / "report" / "report.html").is_file()
    assert "report: " in res.stdout


# --- monitors for other tools: --groot, --foxglove, --main ------------------------------------

def _free_ports(n: int) -> int:
    """A port ``p`` such that ``p .. p + n - 1`` were free just now."""
    import socket

    for _ in range(50):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            base = s.getsockname()[1]
        if base + n > 65535:
            continue
        try:
            socks = []
            for k in range(n):
                s = socket.socket()
                socks.append(s)
                s.bind(("127.0.0.1", base + k))
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
        return base
    raise AssertionError("no free ports")


@pytest.mark.slow
def test_a_session_is_watched_in_groot2_and_foxglove_and_recorded_once(tmp_path):
    """``phast teleop --groot --foxglove --record``: a Groot2 client sees the tree and the
    active phase, a Foxglove client the 3D channels, while the person drives; the recording
    written by the same recorder replays through another controller."""
    import asyncio
    import xml.etree.ElementTree as ET

    from btview.client import ConnectionError_, Groot2Client
    from btview.protocol.groot2 import ProtocolError

    from phast.formats.recording import read_recording, recorded_input
    from test_foxglove import receive_from_server

    record = tmp_path / "watched.mcap"
    groot, fox = _free_ports(2), _free_ports(1)
    out: dict[str, object] = {}
    with VirtualGamepad() as pad:
        pad.set_axis("lefty", -1.0)
        session = threading.Thread(target=lambda: out.update(res=run(
            "teleop", POUR, "--device", "gamepad", "--duration", "8", "--json",
            "--groot", str(groot), "--foxglove", str(fox), "--record", str(record))))
        session.start()
        try:
            client = Groot2Client(port=groot, timeout_ms=2000)
            try:
                xml, deadline = "", time.monotonic() + 6.0
                while not xml and time.monotonic() < deadline:
                    try:
                        xml = client.fetch_tree_xml()
                    except (ProtocolError, ConnectionError_):
                        time.sleep(0.05)
                phases = {int(el.get("_uid", "0")): el.get("name")
                          for el in ET.fromstring(xml).iter("Sequence")}
                assert set(phases.values()) == {"free_motion", "pour", "approach", "tip"}
                active: list[str] = []
                while not active and time.monotonic() < deadline:
                    try:
                        poll = client.poll()
                    except ConnectionError_:
                        continue
                    assert poll is not None
                    active = [name for uid, name in phases.items()
                              if poll.statuses[uid].raw == 2]  # BT.CPP's SUCCESS
                    time.sleep(0.05)
                assert len(active) == 1
            finally:
                client.close()
            got = asyncio.run(receive_from_server(fox, {"/tf", "/scene", "/input"}, 5.0))
        finally:
            session.join()
    res = out["res"]
    assert res.exit_code == 0, res.output  # type: ignore[attr-defined]
    assert got.get("/tf", 0) >= 1 and got.get("/scene", 0) >= 1 and got.get("/input", 0) >= 1
    data = json.loads(res.stdout)  # type: ignore[attr-defined]
    rec = read_recording(record)
    assert not rec.truncated and {"/tf", "/scene", "/input", "/tree/status"} <= set(rec.topics)
    assert len(rec.messages("/tree/status")) == data["ticks"]
    rows = recorded_input(rec)
    assert len(rows) == data["ticks"] and {u for _, u in rows} == {(1.0, 0.0, 0.0)}  # forward
    again = run("run", "direct", "--input", f"replay:{record}", "--duration", "8", "--json")
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout)["ticks"] == data["ticks"]


def test_a_taken_monitor_port_is_a_usage_error_before_the_device_opens():
    from phast.observers.attach import live_observers

    [taken] = live_observers(groot=0)
    try:
        port = taken.port  # type: ignore[attr-defined]
        # No gamepad is connected: the port is what is reported, before the device is looked for.
        res = run("teleop", POUR, "--device", "gamepad", "--groot", str(port))
        assert res.exit_code == 2, res.output
        assert "--groot PORT" in res.stderr and "Traceback" not in res.output
        res = run("teleop", POUR, "--device", "gamepad", "--foxglove", "70000")
        assert res.exit_code == 2 and "not a TCP port" in res.stderr
    finally:
        taken.close()


def test_main_picks_the_tree_of_a_file_with_several(tmp_path):
    two = str(ROOT / "tests" / "fixtures" / "btcpp" / "two_trees.xml")
    with VirtualGamepad() as pad:
        pad.set_axis("lefty", -1.0)
        res = run("teleop", two, "--device", "gamepad", "--duration", "0.2")
        assert res.exit_code == 1 and "--main" in res.stderr
        res = run("teleop", two, "--device", "gamepad", "--duration", "0.3", "--json",
                  "--main", "Careful")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert set(data["phase_time_s"]) == {"slow", "none"}  # the tree Careful, not Free
