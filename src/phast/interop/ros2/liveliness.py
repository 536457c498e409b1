"""Liveliness tokens: how a node and its publishers and subscriptions appear in the ROS 2 graph.

rmw_zenoh declares one Zenoh liveliness token per entity; ``ros2 node list``,
``ros2 topic list`` and ``ros2 topic info -v`` are built from them. The key expressions
(``liveliness_utils.cpp``):

    @ros2_lv/<domain>/<session id>/<node id>/<node id>/NN/<enclave>/<namespace>/<node name>
    @ros2_lv/<domain>/<session id>/<node id>/<entity id>/MP|MS/<enclave>/<namespace>/<node name>
        /<topic>/<DDS type name>/<type hash>/<QoS>

with the enclave, namespace and topic mangled (``/`` → ``%``; the root namespace is ``%``),
the session id the Zenoh session's id in hex, the node and entity ids counters of the session
(one counter for nodes and their entities), and the QoS in the compact form of
:mod:`phast.interop.ros2.qos`. An entity's GID (what ``ros2 topic info -v`` shows, and what
each sample's attachment carries) is the 128-bit XXH3 hash of its token's key expression,
low 64 bits first, each little endian.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import xxhash

from phast.interop.ros2.errors import Ros2Error
from phast.interop.ros2.names import dds_type_name, demangle, mangle, ros_type_name, topic_key_expr
from phast.interop.ros2.qos import QosProfile

ADMIN_SPACE = "@ros2_lv"


class EntityKind(Enum):
    NODE = "NN"
    PUBLISHER = "MP"
    SUBSCRIPTION = "MS"
    SERVICE = "SS"
    CLIENT = "SC"


@dataclass(frozen=True)
class TopicInfo:
    """A publisher's or subscription's topic: fully qualified name, ROS type, RIHS01 hash, QoS
    (kept as rmw_zenoh adapts it, see :meth:`QosProfile.adapted`)."""

    name: str
    ros_type: str
    type_hash: str
    qos: QosProfile

    def __post_init__(self) -> None:
        object.__setattr__(self, "qos", self.qos.adapted())

    def key_expr(self, domain_id: int) -> str:
        return topic_key_expr(domain_id, self.name, self.ros_type, self.type_hash)


@dataclass(frozen=True)
class Entity:
    """A node, publisher or subscription as the ROS 2 graph knows it."""

    domain_id: int
    session_id: str
    node_id: int
    entity_id: int
    kind: EntityKind
    namespace: str
    node_name: str
    enclave: str = "/"
    topic: TopicInfo | None = None

    def token_key_expr(self) -> str:
        """The liveliness token's key expression (see the module docstring)."""
        head = (f"{ADMIN_SPACE}/{self.domain_id}/{self.session_id}/{self.node_id}/{self.entity_id}/"
                f"{self.kind.value}/{mangle(self.enclave)}/{mangle(self.namespace)}/{mangle(self.node_name)}")
        if self.topic is None:
            return head
        t = self.topic
        return (f"{head}/{mangle(t.name)}/{dds_type_name(t.ros_type)}/{t.type_hash}/"
                f"{t.qos.to_keyexpr()}")

    def gid(self) -> bytes:
        """The 16-byte GID: XXH3-128 of the token's key expression (low half, then high half)."""
        return xxhash.xxh3_128_intdigest(self.token_key_expr().encode()).to_bytes(16, "little")

    @classmethod
    def from_token(cls, key_expr: str) -> Entity:
        """Parse a liveliness token's key expression; raises :class:`Ros2Error` if it is none."""
        parts = key_expr.split("/")
        if len(parts) < 9 or parts[0] != ADMIN_SPACE or any(not p for p in parts):
            raise Ros2Error(f"{key_expr!r} is not an rmw_zenoh liveliness token")
        try:
            kind = EntityKind(parts[5])
            domain_id, node_id, entity_id = int(parts[1]), int(parts[3]), int(parts[4])
        except ValueError:
            raise Ros2Error(f"{key_expr!r}: bad domain, id or entity kind") from None
        topic = None
        if kind != EntityKind.NODE:
            if len(parts) != 13:
                raise Ros2Error(f"{key_expr!r}: a {kind.name.lower()} token has 13 parts")
            ros_type = ros_type_name(parts[10])
            if ros_type is None:
                raise Ros2Error(f"{key_expr!r}: {parts[10]!r} is not a DDS type name")
            topic = TopicInfo(demangle(parts[9]), ros_type, parts[11], QosProfile.from_keyexpr(parts[12]))
        elif len(parts) != 9:
            raise Ros2Error(f"{key_expr!r}: a node token has 9 parts")
        return cls(domain_id, parts[2], node_id, entity_id, kind, demangle(parts[7]),
                   demangle(parts[8]), demangle(parts[6]), topic)


def graph_key_expr(domain_id: int) -> str:
    """Every liveliness token of a domain (what rmw_zenoh's graph cache subscribes to)."""
    return f"{ADMIN_SPACE}/{domain_id}/**"
