"""A Zenoh router, for machines without ROS: what ``ros2 run rmw_zenoh_cpp rmw_zenohd`` is.

The ``eclipse-zenoh`` wheel has no ``zenohd`` binary, but a Zenoh session opened in router
mode routes like one; :class:`ZenohRouter` is such a session. It listens on loopback only
unless given other endpoints. ``phast zenoh-router --listen tcp/127.0.0.1:7447`` runs one until
interrupted.
"""

from __future__ import annotations

import socket
from collections.abc import Sequence
from types import TracebackType

import zenoh

from phast.interop.ros2.errors import Ros2Error
from phast.interop.ros2.session import open_session, session_config

DEFAULT_ROUTER_LISTEN: tuple[str, ...] = ("tcp/127.0.0.1:7447",)


def free_loopback_endpoint() -> str:
    """``tcp/127.0.0.1:PORT`` with a port that was free a moment ago (for tests, benchmarks)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"tcp/127.0.0.1:{port}"


class ZenohRouter:
    """A Zenoh router in this process; a context manager (``with ZenohRouter(...) as r``)."""

    def __init__(self, listen: Sequence[str] = DEFAULT_ROUTER_LISTEN) -> None:
        self.listen = tuple(listen)
        self._session: zenoh.Session | None = None

    @property
    def endpoint(self) -> str:
        """The first endpoint it listens on (what nodes connect to)."""
        return self.listen[0]

    def start(self) -> ZenohRouter:
        if self._session is None:
            self._session = open_session(session_config("router", listen=self.listen))
        return self

    def zid(self) -> str:
        if self._session is None:
            raise Ros2Error("the router is not running")
        return str(self._session.info.zid())

    def close(self) -> None:
        if self._session is not None:
            session, self._session = self._session, None
            session.close()

    def __enter__(self) -> ZenohRouter:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
