"""A ROS 2 node over Zenoh, in rmw_zenoh's wire format, without ROS.

``Ros2Node(name, domain=0, endpoint="tcp/localhost:7447")`` opens one Zenoh session (a peer
that connects to the router, as rmw_zenoh's nodes do) and declares the node's liveliness
token. :meth:`Ros2Node.publisher` and :meth:`Ros2Node.subscription` declare a Zenoh publisher
or subscriber on the topic's key expression plus the entity's liveliness token, so that
``ros2 node list`` and ``ros2 topic info -v`` on a ROS 2 machine sharing the router see them.
Every published sample carries rmw_zenoh's attachment (sequence number from 1, source time,
the publisher's GID).

Receiving never raises: every sample is counted, decoded and checked, and a bad one is
rejected with its reason (``malformed CDR``, ``invalid value``, ``wrong type``,
``bad attachment``, ``wrong frame``; :class:`SubscriptionStats`). A subscription also listens
to the topic's name with *any* type, so a publisher of another type or another definition of
the type (whose samples rmw_zenoh would silently never deliver) shows up as ``wrong type``.
Callbacks run on Zenoh's threads; :meth:`Subscription.latest` gives the newest accepted value
to a loop that polls. Rejections and lost or regained routers are logged (logger
``phast.ros2``; a rejection reason at most once a second per subscription).

Nodes still open when the interpreter exits are closed then, before it waits for its threads
(Zenoh's callback threads would keep an open session's process from exiting).
"""

from __future__ import annotations

import atexit
import itertools
import logging
import threading
import time
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType, TracebackType
from typing import Any, Generic, TypeVar

import zenoh
import zenoh.ext

from phast.interop.ros2.attachment import Attachment, decode_attachment, encode_attachment
from phast.interop.ros2.codecs import MessageCodec, codec_for
from phast.interop.ros2.errors import (
    REJECT_REASONS,
    WRONG_FRAME,
    WRONG_TYPE,
    Ros2ConnectionError,
    Ros2DecodeError,
    Ros2Error,
)
from phast.interop.ros2.liveliness import Entity, EntityKind, TopicInfo, graph_key_expr
from phast.interop.ros2.names import (
    fully_qualified_topic,
    ros_type_name,
    topic_wildcard_key_expr,
    validate_domain_id,
    validate_namespace,
    validate_node_name,
)
from phast.interop.ros2.qos import DEFAULT, Durability, History, QosProfile, Reliability
from phast.interop.ros2.session import DEFAULT_LISTEN, DEFAULT_ROUTER, open_session, session_config

T = TypeVar("T")
_log = logging.getLogger("phast.ros2")
LOG_PERIOD_S = 1.0
"""At most one log line per rejection reason and subscription in this time."""
_OPEN_NODES: weakref.WeakSet[Ros2Node] = weakref.WeakSet()


def _close_open_nodes() -> None:
    for node in list(_OPEN_NODES):
        node.close()


# Before the interpreter joins its threads at exit (where ``atexit`` would be too late), as
# ``concurrent.futures`` does; ``atexit`` where that hook is missing.
getattr(threading, "_register_atexit", atexit.register)(_close_open_nodes)


@dataclass(frozen=True)
class Received(Generic[T]):
    """An accepted sample: its value, when it arrived (``time.monotonic()`` s), its attachment."""

    value: T
    received_monotonic_s: float
    attachment: Attachment


@dataclass(frozen=True)
class SubscriptionStats:
    """Counts of one subscription: samples seen, accepted, rejected by reason."""

    topic: str
    ros_type: str
    received: int
    accepted: int
    rejected: Mapping[str, int]
    last_rejection: str
    """The newest rejection, ``"<reason>: <detail>"`` (empty if none)."""
    callback_errors: int = 0

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())


@dataclass(frozen=True)
class ConnectionStats:
    """The session's links to Zenoh routers: lost and (re)established, and whether one is up."""

    router_connected: bool
    router_connects: int
    router_losses: int


class Publisher(Generic[T]):
    """Publishes values of one codec on one topic (made by :meth:`Ros2Node.publisher`)."""

    def __init__(self, node: Ros2Node, topic: TopicInfo, codec: MessageCodec[T], entity: Entity) -> None:
        self.topic = topic
        self.codec = codec
        self.entity = entity
        self.key_expr = topic.key_expr(node.domain_id)
        self.gid = entity.gid()
        self._sequence = itertools.count(1)
        self.published = 0
        qos = topic.qos.adapted()
        reliable = qos.reliability == Reliability.RELIABLE
        congestion = (zenoh.CongestionControl.BLOCK if reliable and qos.history == History.KEEP_ALL
                      else zenoh.CongestionControl.DROP)
        reliability = zenoh.Reliability.RELIABLE if reliable else zenoh.Reliability.BEST_EFFORT
        session = node.session
        self._publisher: Any
        if qos.durability == Durability.TRANSIENT_LOCAL:
            miss = zenoh.ext.MissDetectionConfig(heartbeat=None, sporadic_heartbeat=0.5) if reliable else None
            self._publisher = zenoh.ext.declare_advanced_publisher(
                session, self.key_expr, congestion_control=congestion, reliability=reliability,
                cache=zenoh.ext.CacheConfig(max_samples=qos.depth), sample_miss_detection=miss,
                publisher_detection=True)
        else:
            self._publisher = session.declare_publisher(
                self.key_expr, congestion_control=congestion, reliability=reliability)
        self._token: zenoh.LivelinessToken | None = session.liveliness().declare_token(
            entity.token_key_expr())

    def publish(self, value: T) -> None:
        """Encode and send ``value``; raises :class:`Ros2EncodeError` (nothing is sent) if invalid."""
        payload = self.codec.encode(value)
        attachment = encode_attachment(next(self._sequence), time.time_ns(), self.gid)
        self._publisher.put(payload, attachment=attachment)
        self.published += 1

    def close(self) -> None:
        if self._token is not None:
            self._token.undeclare()
            self._publisher.undeclare()
            self._token = None


class Subscription(Generic[T]):
    """Receives one topic (made by :meth:`Ros2Node.subscription`; see the module docstring)."""

    def __init__(self, node: Ros2Node, topic: TopicInfo, codec: MessageCodec[T], entity: Entity,
                 callback: Callable[[Received[T]], None] | None, frame_id: str | None) -> None:
        self.topic = topic
        self.codec = codec
        self.entity = entity
        self.key_expr = topic.key_expr(node.domain_id)
        self._callback = callback
        self._frame_id = frame_id
        self._lock = threading.Lock()
        self._latest: Received[T] | None = None
        self._received = 0
        self._accepted = 0
        self._rejected = dict.fromkeys(REJECT_REASONS, 0)
        self._last_rejection = ""
        self._logged_at = dict.fromkeys(REJECT_REASONS, -LOG_PERIOD_S)
        self._callback_errors = 0
        qos = topic.qos.adapted()
        session = node.session
        self._subscriber: Any
        if qos.durability == Durability.TRANSIENT_LOCAL:
            recovery = (zenoh.ext.RecoveryConfig(periodic_queries=None, heartbeat=True)
                        if qos.reliability == Reliability.RELIABLE else None)
            self._subscriber = zenoh.ext.declare_advanced_subscriber(
                session, self.key_expr, self._on_sample,
                history=zenoh.ext.HistoryConfig(detect_late_publishers=True, max_samples=qos.depth),
                recovery=recovery, subscriber_detection=True)
        else:
            self._subscriber = session.declare_subscriber(self.key_expr, self._on_sample)
        self._watcher = session.declare_subscriber(
            topic_wildcard_key_expr(node.domain_id, topic.name), self._on_any_type)
        self._token: zenoh.LivelinessToken | None = session.liveliness().declare_token(
            entity.token_key_expr())

    # Zenoh's threads call these two.
    def _on_sample(self, sample: zenoh.Sample) -> None:
        now = time.monotonic()
        attachment_bytes = sample.attachment
        try:
            attachment = decode_attachment(None if attachment_bytes is None else attachment_bytes.to_bytes())
            value = self.codec.decode(sample.payload.to_bytes())
            if self._frame_id is not None:
                frame = getattr(value, "frame_id", None)
                if frame != self._frame_id:
                    raise Ros2DecodeError(WRONG_FRAME, f"frame {frame!r}, expected {self._frame_id!r}")
        except Ros2DecodeError as exc:
            self._reject(exc.reason, exc.detail)
            return
        received = Received(value, now, attachment)
        with self._lock:
            self._received += 1
            self._accepted += 1
            self._latest = received
        if self._callback is not None:
            try:
                self._callback(received)
            except Exception:  # a callback's bug must not kill Zenoh's thread; it is counted
                with self._lock:
                    self._callback_errors += 1
                    first = self._callback_errors == 1
                if first:
                    _log.exception("%s: the callback failed", self.topic.name)

    def _on_any_type(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        if key == self.key_expr:
            return
        parts = key.rsplit("/", 2)
        dds_type, type_hash = parts[-2], parts[-1]
        ros_type = ros_type_name(dds_type) or dds_type
        if ros_type == self.topic.ros_type:
            detail = (f"{self.topic.name} carries {ros_type} with type hash {type_hash}, expected "
                      f"{self.topic.type_hash} (another definition of the type: another ROS distribution?)")
        else:
            detail = f"{self.topic.name} carries {ros_type}, expected {self.topic.ros_type}"
        self._reject(WRONG_TYPE, detail)

    def _reject(self, reason: str, detail: str) -> None:
        now = time.monotonic()
        with self._lock:
            self._received += 1
            self._rejected[reason] += 1
            self._last_rejection = f"{reason}: {detail}"
            log = now - self._logged_at[reason] >= LOG_PERIOD_S
            if log:
                self._logged_at[reason] = now
            count = self._rejected[reason]
        if log:
            _log.warning("%s: refused a sample (%s: %s); %d so far", self.topic.name, reason, detail, count)

    def latest(self) -> Received[T] | None:
        """The newest accepted sample, or ``None`` if none has arrived."""
        return self._latest

    def stats(self) -> SubscriptionStats:
        with self._lock:
            return SubscriptionStats(self.topic.name, self.topic.ros_type, self._received, self._accepted,
                                     MappingProxyType(dict(self._rejected)), self._last_rejection,
                                     self._callback_errors)

    def close(self) -> None:
        if self._token is not None:
            self._token.undeclare()
            self._subscriber.undeclare()
            self._watcher.undeclare()
            self._token = None


class Ros2Node:
    """A ROS 2 node on one Zenoh session (see the module docstring).

    ``endpoint`` is the router to connect to (``tcp/localhost:7447``, rmw_zenoh's default);
    ``listen`` are the session's own endpoints for direct links (loopback, an ephemeral port).
    ``mode="client"`` routes everything through the router instead.
    Raises :class:`Ros2NameError` for an invalid name, domain or endpoint and
    :class:`Ros2ConnectionError` when Zenoh cannot open the session.
    """

    def __init__(self, name: str = "phast", *, domain: int = 0, namespace: str = "/",
                 endpoint: str = DEFAULT_ROUTER, listen: Sequence[str] = DEFAULT_LISTEN,
                 mode: str = "peer", enclave: str = "/") -> None:
        self.name = validate_node_name(name)
        self.domain_id = validate_domain_id(domain)
        self.namespace = validate_namespace(namespace)
        self.enclave = validate_namespace(enclave)
        self.endpoint = endpoint
        self.session = open_session(session_config(mode, connect=[endpoint], listen=list(listen)))
        self.session_id = str(self.session.info.zid())
        self._ids = itertools.count(0)
        self._lock = threading.Lock()
        self._router_connects = 0
        self._router_losses = 0
        self._entities: list[Publisher[Any] | Subscription[Any]] = []
        self._events = self.session.info.declare_transport_events_listener(self._on_transport, history=True)
        node_id = next(self._ids)
        self.entity = Entity(self.domain_id, self.session_id, node_id, node_id, EntityKind.NODE,
                             self.namespace, self.name, self.enclave)
        self._token: Any = self.session.liveliness().declare_token(self.entity.token_key_expr())
        self._closed = False
        _OPEN_NODES.add(self)

    def _on_transport(self, event: zenoh.TransportEvent) -> None:
        if event.transport.whatami != zenoh.WhatAmI.ROUTER:
            return
        with self._lock:
            if event.kind == zenoh.SampleKind.PUT:
                self._router_connects += 1
                again = self._router_connects > 1
            else:
                self._router_losses += 1
        if event.kind == zenoh.SampleKind.PUT:
            if again:
                _log.warning("node %s: the Zenoh router at %s is back", self.name, self.endpoint)
        else:
            _log.warning("node %s: lost the Zenoh router at %s (links to other peers stay up; "
                         "reconnecting)", self.name, self.endpoint)

    def _topic(self, topic: str, codec: MessageCodec[Any], qos: QosProfile) -> TopicInfo:
        return TopicInfo(fully_qualified_topic(topic, self.namespace), codec.ros_type, codec.type_hash, qos)

    def _entity(self, kind: EntityKind, topic: TopicInfo) -> Entity:
        return Entity(self.domain_id, self.session_id, self.entity.node_id, next(self._ids), kind,
                      self.namespace, self.name, self.enclave, topic)

    def publisher(self, topic: str, message_type: str | MessageCodec[T],
                  qos: QosProfile = DEFAULT) -> Publisher[T]:
        """A publisher of ``message_type`` (a ROS type name or a codec) on ``topic``."""
        self._check_open()
        codec = codec_for(message_type)
        info = self._topic(topic, codec, qos)
        pub: Publisher[T] = Publisher(self, info, codec, self._entity(EntityKind.PUBLISHER, info))
        self._entities.append(pub)
        return pub

    def subscription(self, topic: str, message_type: str | MessageCodec[T],
                     callback: Callable[[Received[T]], None] | None = None, *,
                     qos: QosProfile = DEFAULT, frame_id: str | None = None) -> Subscription[T]:
        """A subscription to ``topic``; ``callback`` (optional) gets each accepted sample.

        With ``frame_id``, a sample whose header names another frame is rejected (``wrong frame``).
        """
        self._check_open()
        codec = codec_for(message_type)
        info = self._topic(topic, codec, qos)
        sub: Subscription[T] = Subscription(self, info, codec, self._entity(EntityKind.SUBSCRIPTION, info),
                                            callback, frame_id)
        self._entities.append(sub)
        return sub

    def router_connected(self) -> bool:
        """Whether the session has a link to a Zenoh router now."""
        return bool(self.session.info.routers_zid())

    def wait_for_router(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for a router link; ``True`` once there is one."""
        deadline = time.monotonic() + timeout_s
        while not self.router_connected():
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True

    def require_router(self, timeout_s: float = 2.0) -> None:
        """Raise :class:`Ros2ConnectionError` unless a router answers within ``timeout_s``."""
        if not self.wait_for_router(timeout_s):
            raise Ros2ConnectionError(
                f"no Zenoh router at {self.endpoint} after {timeout_s:g} s (start one with "
                "'ros2 run rmw_zenoh_cpp rmw_zenohd' or 'python -m phast.interop.ros2.router')")

    def connection_stats(self) -> ConnectionStats:
        with self._lock:
            return ConnectionStats(self.router_connected(), self._router_connects, self._router_losses)

    def graph(self, timeout_s: float = 1.0) -> list[Entity]:
        """The entities of this domain that the graph knows (nodes, publishers, subscriptions),
        from their liveliness tokens; tokens that are not rmw_zenoh's are skipped.

        The answer comes from the router and the other peers, so a token declared a moment ago
        may not be in it yet."""
        self._check_open()
        out = []
        for reply in self.session.liveliness().get(graph_key_expr(self.domain_id), timeout=timeout_s):
            if reply.ok is None:
                continue
            try:
                out.append(Entity.from_token(str(reply.ok.key_expr)))
            except Ros2Error:
                continue
        return out

    def _check_open(self) -> None:
        if self._closed:
            raise Ros2Error(f"node {self.name!r} is closed")

    def close(self) -> None:
        """Undeclare every entity and close the session (idempotent)."""
        if self._closed:
            return
        self._closed = True
        _OPEN_NODES.discard(self)
        for entity in self._entities:
            entity.close()
        self._token.undeclare()
        self._events.undeclare()
        self.session.close()

    def __enter__(self) -> Ros2Node:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
