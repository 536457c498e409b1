"""A Groot2 monitoring server fed by PHAST's own engine (the protocol: :mod:`.protocol`).

:class:`Groot2Server` binds BT.CPP's two sockets — REP on ``port``, PUB on ``port + 1`` — on
loopback by default and answers requests on a background thread. The loop's only work per
tick is :meth:`Groot2Server.update`, which stores a reference to the tick's status list
(and, while a client records, appends it with a timestamp to a bounded queue). Everything
else — the status buffer, transitions, the blackboard — is computed on the server thread when
a client asks, so a client that polls fast, slowly or not at all never delays a tick.

What PHAST serves, next to BT.CPP's publisher:

* ``FULLTREE``, ``STATUS``, ``BLACKBOARD``, ``TOGGLE_RECORDING``, ``GET_TRANSITIONS`` as BT.CPP
  answers them. PHAST's ``NOT_TICKED`` is BT.CPP's ``IDLE``.
* Hooks (breakpoints, replaced nodes) would stop or alter a tick, which a teleoperation loop
  must never do: ``HOOK_INSERT`` is refused with an error reply, ``HOOKS_DUMP`` answers ``[]``,
  and removing hooks succeeds (there are none), as BT.CPP answers with no hook installed.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import msgpack
import zmq

from phast.interop.groot2.protocol import (
    DEFAULT_PORT,
    ProtocolError,
    ReplyHeader,
    RequestHeader,
    RequestType,
    encode_transition,
    status_buffer,
)
from phast.interop.groot2.tree_xml import MonitoredTree

BlackboardSource = Callable[[], Mapping[str, Any]]
"""Returns the tree's blackboard entries (key → JSON-able value); called on the server
thread when a client asks for the blackboard."""

# PHAST Status (NOT_TICKED, SUCCESS, FAILURE, RUNNING) → BT.CPP NodeStatus byte.
_TO_BTCPP = (0, 2, 3, 1)
MAX_TRANSITIONS = 1000
"""Transitions kept for ``GET_TRANSITIONS`` between two requests, as in BT.CPP."""
MAX_SNAPSHOTS = 4096
"""Ticks kept, while recording, between two ``GET_TRANSITIONS`` requests."""


class Groot2Error(RuntimeError):
    """The server cannot start (the port is taken, the address is not valid)."""


def _plain(value: Any) -> Any:
    """A blackboard value as MessagePack can carry it (non-finite floats become None)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return str(value)


class Groot2Server:
    """Serves one tree's structure, statuses and blackboard to Groot2 clients.

    ``port`` 0 picks a free pair of consecutive ports (see :attr:`port`). ``blackboard``
    supplies the blackboard; it is called on the server thread and must only read state
    (values that are replaced, not mutated, per tick, like the world's poses). The tree may
    be given later (:meth:`set_tree`): until then a client is told that no tree runs yet.
    """

    def __init__(self, tree: MonitoredTree | None = None, port: int = DEFAULT_PORT,
                 host: str = "127.0.0.1", *, blackboard: BlackboardSource | None = None,
                 poll_ms: int = 50) -> None:
        if not 0 <= port <= 65534:
            raise Groot2Error(f"port {port} is not a valid TCP port (0 for any free one)")
        self.host = host
        self._requested_port = port
        self.port = port
        self._poll_ms = poll_ms
        self._recording = False
        self._record_t0_ns = 0
        self._snapshots: deque[tuple[int, Sequence[int]]] = deque(maxlen=MAX_SNAPSHOTS)
        self._transitions: deque[bytes] = deque(maxlen=MAX_TRANSITIONS)
        self.tree: MonitoredTree | None = None
        self._latest: Sequence[int] | None = None
        self._buffer = bytearray()
        self._n = 0
        self._last_recorded: list[int] = []
        self._uuid = bytes(16)
        self._blackboard: BlackboardSource | None = None
        if tree is not None:
            self.set_tree(tree, blackboard)
        self._ctx: zmq.Context[zmq.Socket[bytes]] | None = None
        self._rep: zmq.Socket[bytes] | None = None
        self._pub: zmq.Socket[bytes] | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.requests = 0
        self.errors = 0

    def set_tree(self, tree: MonitoredTree, blackboard: BlackboardSource | None = None) -> None:
        """Serve ``tree`` from now on (a new tree UUID, every node IDLE until an update)."""
        self._latest = None
        self._recording = False
        self._snapshots.clear()
        self._transitions.clear()
        self._buffer = status_buffer(tree.uids)
        self._n = len(tree.uids)
        self._last_recorded = [0] * self._n
        self._blackboard = blackboard
        self._uuid = uuid.uuid4().bytes  # identifies this tree instance, as BT.CPP's
        self.tree = tree

    # --- lifecycle -----------------------------------------------------------------------
    def start(self) -> Groot2Server:
        """Bind both sockets and start answering; raises :class:`Groot2Error` if it cannot."""
        if self._thread is not None:
            return self
        ctx: zmq.Context[zmq.Socket[bytes]] = zmq.Context()
        rep = ctx.socket(zmq.REP)
        pub = ctx.socket(zmq.PUB)
        for s in (rep, pub):
            s.setsockopt(zmq.LINGER, 0)
            s.setsockopt(zmq.SNDTIMEO, 1000)
        try:
            self.port = self._bind(rep, pub)
        except Groot2Error:
            rep.close(0)
            pub.close(0)
            ctx.term()
            raise
        self._ctx, self._rep, self._pub = ctx, rep, pub
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name=f"groot2:{self.port}",
                                        daemon=True)
        self._thread.start()
        return self

    def _bind(self, rep: zmq.Socket[bytes], pub: zmq.Socket[bytes]) -> int:
        host = self.host
        if self._requested_port:
            ports = [self._requested_port]
        else:
            import random

            ports = random.sample(range(20000, 60000, 2), 40)
        last = ""
        for port in ports:
            try:
                rep.bind(f"tcp://{host}:{port}")
            except zmq.ZMQError as exc:
                last = f"port {port}: {exc}"
                continue
            try:
                pub.bind(f"tcp://{host}:{port + 1}")
            except zmq.ZMQError as exc:
                last = f"port {port + 1}: {exc}"
                rep.unbind(f"tcp://{host}:{port}")
                continue
            return port
        raise Groot2Error(f"the Groot2 server cannot listen on {host} ({last}); it needs two "
                          "consecutive free ports: pick another")

    def close(self) -> None:
        """Stop answering and release the ports (idempotent)."""
        thread = self._thread
        if thread is None:
            return
        self._stop.set()
        thread.join(timeout=5.0)
        self._thread = None
        ctx = self._ctx
        if ctx is not None:
            ctx.term()
        self._ctx = self._rep = self._pub = None

    def __enter__(self) -> Groot2Server:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def address(self) -> str:
        return f"tcp://{self.host}:{self.port}"

    # --- the tick path -------------------------------------------------------------------
    def update(self, statuses: Sequence[int]) -> None:
        """Publish one tick's statuses (PHAST :class:`~phast.bt.status.Status` ints, in the
        tree's slot order). Keeps a reference: pass a sequence that is not changed later
        (:meth:`phast.tree.CompiledTree.tick` makes a new list every tick)."""
        self._latest = statuses
        if self._recording:
            self._snapshots.append((time.monotonic_ns(), statuses))

    # --- the server thread ---------------------------------------------------------------
    def _serve(self) -> None:
        rep, pub = self._rep, self._pub
        assert rep is not None and pub is not None
        poller = zmq.Poller()
        poller.register(rep, zmq.POLLIN)
        try:
            while not self._stop.is_set():
                if not poller.poll(self._poll_ms):
                    continue
                try:
                    frames = rep.recv_multipart(zmq.NOBLOCK)
                except zmq.Again:
                    continue
                reply = self._answer(frames)
                with contextlib.suppress(zmq.ZMQError):
                    rep.send_multipart(reply)
        finally:
            rep.close(0)
            pub.close(0)

    def _answer(self, frames: list[bytes]) -> list[bytes]:
        self.requests += 1
        try:
            head = RequestHeader.decode(frames[0]) if frames else None
        except ProtocolError:
            head = None
        if head is None:
            return self._error("wrong request header")
        tree = self.tree
        reply = [ReplyHeader(head, self._uuid).encode()]
        kind = head.type
        if kind == RequestType.FULLTREE:
            if tree is None:
                return self._error("no tree is running yet")
            reply.append(tree.xml.encode())
        elif kind == RequestType.STATUS:
            reply.append(self._status_bytes())
        elif kind == RequestType.BLACKBOARD:
            if len(frames) != 2:
                return self._error("must be 2 parts message")
            reply.append(self._blackboard_bytes(frames[1].decode("utf-8", "replace")))
        elif kind == RequestType.HOOK_INSERT:
            if len(frames) != 2:
                return self._error("must be 2 parts message")
            return self._error("breakpoints are not supported: the PHAST loop never stops a tick")
        elif kind in (RequestType.HOOK_REMOVE, RequestType.BREAKPOINT_UNLOCK):
            if len(frames) != 2:
                return self._error("must be 2 parts message")
            return self._error("Node ID not found")
        elif kind in (RequestType.REMOVE_ALL_HOOKS, RequestType.DISABLE_ALL_HOOKS):
            pass
        elif kind == RequestType.HOOKS_DUMP:
            reply.append(b"[]")
        elif kind == RequestType.TOGGLE_RECORDING:
            if len(frames) != 2:
                return self._error("must be 2 parts message")
            command = frames[1].decode("utf-8", "replace")
            if command == "start":
                reply.append(str(self._start_recording()).encode())
            elif command == "stop":
                self._recording = False
        elif kind == RequestType.GET_TRANSITIONS:
            reply.append(self._transition_bytes())
        else:
            return self._error("Request not recognized")
        return reply

    def _error(self, message: str) -> list[bytes]:
        self.errors += 1
        return [b"error", message.encode()]

    def _status_bytes(self) -> bytes:
        statuses = self._latest
        buf = self._buffer  # replaced, never resized, by set_tree: its own length counts
        if statuses is not None:
            to = _TO_BTCPP
            for i in range(min(len(buf) // 3, len(statuses))):
                s = statuses[i]
                buf[3 * i + 2] = to[s] if 0 <= s < 4 else 0
        return bytes(buf)

    def _blackboard_bytes(self, names: str) -> bytes:
        out: dict[str, Any] = {}
        tree = self.tree
        for name in names.split(";"):
            if tree is not None and name == tree.tree_id:
                values = self._blackboard() if self._blackboard is not None else {}
                out[name] = _plain(values)
        return msgpack.packb(out, use_bin_type=True)

    def _start_recording(self) -> int:
        self._snapshots.clear()
        self._transitions.clear()
        latest = self._latest
        self._last_recorded = list(latest) if latest is not None else [0] * self._n
        self._record_t0_ns = time.monotonic_ns()
        self._recording = True
        return time.time_ns() // 1000

    def _transition_bytes(self) -> bytes:
        snaps = self._snapshots
        prev = self._last_recorded
        uids = self.tree.uids if self.tree is not None else ()
        to = _TO_BTCPP
        t0 = self._record_t0_ns
        n = min(len(uids), len(prev))
        while snaps:
            t_ns, statuses = snaps.popleft()
            ts_us = max(0, (t_ns - t0) // 1000)
            for i in range(min(n, len(statuses))):
                s = statuses[i]
                if s != prev[i]:
                    prev[i] = s
                    self._transitions.append(
                        encode_transition(ts_us, uids[i], to[s] if 0 <= s < 4 else 0))
        out = b"".join(self._transitions)
        self._transitions.clear()
        return out

    def describe(self) -> dict[str, Any]:
        """Address and counters, for a CLI line or a test."""
        return {"address": self.address, "publisher": f"tcp://{self.host}:{self.port + 1}",
                "tree": self.tree.tree_id if self.tree is not None else None, "nodes": self._n,
                "requests": self.requests,
                "errors": self.errors}
