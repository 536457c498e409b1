"""Zenoh sessions configured as rmw_zenoh configures its own (loopback unless told otherwise).

rmw_zenoh's default session (``DEFAULT_RMW_ZENOH_SESSION_CONFIG.json5``) is a *peer* that
connects to a router at ``tcp/localhost:7447``, listens on ``tcp/localhost:0`` (an ephemeral
loopback port, for direct peer-to-peer links), has multicast scouting off and gossip scouting
on: the router tells each peer where the others listen. Its router listens on port 7447.
PHAST's sessions do the same; Zenoh's own defaults (listen on every interface, multicast
scouting) are never used, so nothing listens beyond loopback unless configured.

A peer whose router goes away keeps trying to reconnect (every :data:`RECONNECT_PERIOD_MS`
at most) and keeps its direct links to other peers.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence

import zenoh

from phast.interop.ros2.errors import Ros2ConnectionError, Ros2NameError

DEFAULT_ROUTER = "tcp/localhost:7447"
"""Where rmw_zenoh's nodes look for their router."""
DEFAULT_LISTEN: tuple[str, ...] = ("tcp/localhost:0",)
RECONNECT_PERIOD_MS = 500

_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic|ws|unixsock-stream)/(.+)$")
_HOST_PORT = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")
_LOG_READY = False


def endpoint_problem(endpoint: str) -> str | None:
    """What is wrong with a Zenoh endpoint such as ``tcp/localhost:7447``, or ``None``."""
    if not isinstance(endpoint, str) or not endpoint:
        return "must be a Zenoh endpoint such as 'tcp/localhost:7447'"
    match = _ENDPOINT.match(endpoint)
    if not match:
        return f"{endpoint!r} is not a Zenoh endpoint (expected e.g. 'tcp/localhost:7447')"
    proto, address = match.groups()
    address = address.split("#", 1)[0]
    if proto == "unixsock-stream":
        return None
    hp = _HOST_PORT.match(address)
    if not hp:
        return f"{endpoint!r}: the address must be HOST:PORT"
    if not 0 <= int(hp.group(2)) <= 65535:
        return f"{endpoint!r}: port {hp.group(2)} is outside [0, 65535]"
    return None


def check_endpoint(endpoint: str) -> str:
    problem = endpoint_problem(endpoint)
    if problem:
        raise Ros2NameError(problem)
    return endpoint


def _quiet_logs() -> None:
    global _LOG_READY
    if not _LOG_READY:
        zenoh.init_log_from_env_or("error")
        _LOG_READY = True


def session_config(mode: str, connect: Sequence[str] = (), listen: Sequence[str] = ()) -> zenoh.Config:
    """A Zenoh configuration: ``mode`` ("peer", "client" or "router"), endpoints, no multicast."""
    if mode not in ("peer", "client", "router"):
        raise Ros2NameError(f"Zenoh mode {mode!r} must be 'peer', 'client' or 'router'")
    for endpoint in (*connect, *listen):
        check_endpoint(endpoint)
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "true")
    if connect:
        config.insert_json5("connect/timeout_ms", "0")
        config.insert_json5("connect/exit_on_failure", "false")
        config.insert_json5("connect/retry", json.dumps(
            {"period_init_ms": 100, "period_max_ms": RECONNECT_PERIOD_MS, "period_increase_factor": 2}))
    return config


def open_session(config: zenoh.Config) -> zenoh.Session:
    """Open a session; raises :class:`Ros2ConnectionError` with Zenoh's reason."""
    _quiet_logs()
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        raise Ros2ConnectionError(f"cannot open a Zenoh session: {exc}") from None
