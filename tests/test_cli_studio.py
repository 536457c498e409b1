"""``phast studio`` (docs/design.md §13): one line with the address and the token, loopback by
default, a warning beyond it, usage errors with exit 2, Ctrl-C with 130."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from studio_live import LINE, live_studio


def _get(url: str, token: str | None = None) -> int:
    req = urllib.request.Request(url, headers={"Authorization": f"Bearer {token}"} if token else {})
    try:
        with urllib.request.urlopen(req, timeout=10) as res:
            return res.status
    except urllib.error.HTTPError as exc:
        return exc.code


@pytest.mark.slow
def test_prints_one_line_serves_on_a_free_loopback_port_and_ends_on_ctrl_c(tmp_path: Path):
    with live_studio(tmp_path) as studio:
        assert LINE.match(f"studio: {studio.url}")
        assert studio.host == "127.0.0.1" and studio.port > 0 and len(studio.token) >= 40
        assert _get(f"{studio.base}/api/palette") == 401
        assert _get(f"{studio.base}/api/palette", studio.token) == 200
        studio.process.send_signal(signal.SIGINT)
        out, err = studio.process.communicate(timeout=15)
    assert studio.process.returncode == 130
    assert out == "" and "warning" not in err


@pytest.mark.slow
def test_a_second_studio_has_another_token(tmp_path: Path):
    with live_studio(tmp_path) as a, live_studio(tmp_path) as b:
        assert a.token != b.token and a.port != b.port
        assert _get(f"{b.base}/api/palette", a.token) == 401


@pytest.mark.slow
def test_binding_beyond_loopback_warns(tmp_path: Path):
    with live_studio(tmp_path, "--host", "0.0.0.0") as studio:
        assert studio.host == "0.0.0.0"
        assert _get(f"http://127.0.0.1:{studio.port}/api/palette", studio.token) == 200
        studio.process.send_signal(signal.SIGINT)
        _, err = studio.process.communicate(timeout=15)
    assert "phast studio: warning: listening on 0.0.0.0" in err


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "phast", "studio", "--no-browser", *args],
                          capture_output=True, text=True, timeout=60)


@pytest.mark.slow
def test_usage_errors_exit_2_with_one_line(tmp_path: Path):
    res = run("--workspace", str(tmp_path / "missing"))
    assert res.returncode == 2 and "phast studio: error: --workspace" in res.stderr
    res = run("--port", "70000", "--workspace", str(tmp_path))
    assert res.returncode == 2 and "a port is in [0, 65535]" in res.stderr
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        res = run("--port", str(port), "--workspace", str(tmp_path))
    assert res.returncode == 2 and f"cannot listen on 127.0.0.1:{port}" in res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""
