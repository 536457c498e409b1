"""The stand-in for rmw_zenohd: a Zenoh router on loopback, in process or as its own process."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from phast.interop.ros2 import Ros2Error, Ros2Node, ZenohRouter, free_loopback_endpoint

pytestmark = pytest.mark.ros2


def test_in_process_router_serves_nodes() -> None:
    router = ZenohRouter([free_loopback_endpoint()])
    with pytest.raises(Ros2Error, match="not running"):
        router.zid()
    with router, Ros2Node("n", endpoint=router.endpoint) as node:
        node.require_router(5.0)
        assert router.zid() in {str(z) for z in node.session.info.routers_zid()}
    router.close()  # idempotent


@pytest.mark.slow
def test_router_process_announces_itself_and_stops_on_sigterm() -> None:
    endpoint = free_loopback_endpoint()
    proc = subprocess.Popen([sys.executable, "-m", "phast", "zenoh-router", "--listen", endpoint],
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()
        assert line.startswith(f"phast: zenoh router listening on {endpoint} (id ")
        assert line.rstrip().endswith("; ready")
        with Ros2Node("n", endpoint=endpoint) as node:
            node.require_router(5.0)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(10) == 0
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.slow
def test_router_process_refuses_a_bad_endpoint() -> None:
    done = subprocess.run([sys.executable, "-m", "phast", "zenoh-router", "--listen", "nonsense"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.startswith("phast zenoh-router: error: 'nonsense' is not a Zenoh endpoint")
    assert "Traceback" not in done.stderr
