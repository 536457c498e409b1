"""Serving the studio: ``phast studio`` (docs/design.md §13).

:func:`serve` checks the three.js files it will serve against their pinned digests
(:func:`phast.studio.vendor.verify`: it refuses to start on a mismatch), binds the address
(port 0: any free port), makes the token, prints exactly one
line, ``studio: http://HOST:PORT/?token=TOKEN``, opens the page in a browser unless told not
to, and serves with uvicorn until interrupted; then it stops every run and removes the
runs' reports. Binding anywhere but loopback is allowed when asked for and warned about on
standard error: anyone who can reach the address and has the token can drive the robot.
"""

from __future__ import annotations

import ipaddress
import socket
import sys
import tempfile
import webbrowser
from pathlib import Path

from phast.studio.auth import allowed_hosts, new_token
from phast.studio.limits import MAX_BODY_BYTES
from phast.studio.vendor import VendorError
from phast.studio.vendor import verify as verify_vendor
from phast.studio.workspace import Workspace

WS_MAX_MESSAGE_BYTES = 64 * 1024
"""The largest websocket message the studio takes (input messages are tiny)."""


class StudioError(RuntimeError):
    """The studio cannot start: the address is taken or cannot be bound."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` is a loopback address or ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def bind(host: str, port: int) -> socket.socket:
    """A listening socket on ``host:port`` (``port`` 0: any free port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
        sock.listen(128)
    except OSError as exc:
        sock.close()
        raise StudioError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    sock.set_inheritable(True)
    return sock


def address(host: str, port: int, token: str) -> str:
    shown = f"[{host}]" if ":" in host and not host.startswith("[") else host
    return f"http://{shown}:{port}/?token={token}"


def serve(workspace: str | Path, host: str = "127.0.0.1", port: int = 8710,
          open_browser: bool = True) -> None:
    """Serve the studio (see the module docstring); returns when interrupted."""
    import uvicorn

    from phast.studio.app import StudioSettings, create_app

    try:
        verify_vendor()  # never serve three.js whose bytes are not the pinned ones
    except VendorError as exc:
        raise StudioError(str(exc)) from None
    space = Workspace(workspace)
    sock = bind(host, port)
    bound_port = int(sock.getsockname()[1])
    token = new_token()
    if not is_loopback(host):
        print(f"phast studio: warning: listening on {host}, not only on this computer: anyone "
              "who reaches this address and has the token can edit the workspace and drive "
              "the robot", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="phast-studio-") as reports:
        settings = StudioSettings(space, token, bound_port, allowed_hosts(host), Path(reports))
        app = create_app(settings)
        url = address(host, bound_port, token)
        print(f"studio: {url}", flush=True)
        if open_browser:
            webbrowser.open(url)
        config = uvicorn.Config(app, log_level="warning", access_log=False,
                                ws_max_size=WS_MAX_MESSAGE_BYTES, lifespan="on",
                                h11_max_incomplete_event_size=MAX_BODY_BYTES)
        server = uvicorn.Server(config)
        try:
            server.run(sockets=[sock])
        finally:
            sock.close()
