"""The wire format of BehaviorTree.CPP 4.8's Groot2 monitoring protocol.

Groot2 and its clients talk to a running tree (BT.CPP's ``Groot2Publisher``) over ZeroMQ:

* a **REP** socket on the server port (1667 by default) answers multipart requests;
* a **PUB** socket on the server port + 1 announces breakpoints (``BREAKPOINT_REACHED``).

Every request starts with a 6-byte header frame, little-endian::

    uint8  protocol    (2)
    uint8  type        (an ASCII letter, :class:`RequestType`)
    uint32 unique_id   (chosen by the client)

A reply echoes that header with ``protocol`` set to 2 and appends the 16 bytes of the tree's
UUID (22 bytes in all), followed by the payload frames of the request type:

=====================  ===============================================================
``FULLTREE``  ``T``    the tree as BT.CPP XML, every node with its ``_uid``
``STATUS``    ``S``    the status buffer: ``(uint16 uid, uint8 status)`` per node, in the
                       tree's node order
``BLACKBOARD`` ``B``   (request frame 2: blackboard names joined by ``;``) a MessagePack map
                       ``{name: {key: value}}``
``HOOKS_DUMP`` ``D``   a JSON array of the installed hooks (breakpoints)
``TOGGLE_RECORDING``   (request frame 2: ``start`` or ``stop``) on ``start``, the wall-clock
 ``r``                 time in microseconds since the epoch, as decimal text
``GET_TRANSITIONS``    the transitions since the last request: 9 bytes each, a 48-bit
 ``t``                 timestamp in µs since the recording started, uint16 uid, uint8 status
=====================  ===============================================================

A request the server refuses is answered with the frames ``error`` and a message.

Status bytes (BT.CPP ``NodeStatus``): IDLE 0, RUNNING 1, SUCCESS 2, FAILURE 3, SKIPPED 4;
``10 + s`` is "idle, after having been ``s``".
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

PROTOCOL_ID = 2
"""``BT::Monitor::kProtocolID``."""

DEFAULT_PORT = 1667
"""``Groot2Publisher``'s default server port; the publisher socket is on the next one."""

REQUEST_HEADER_SIZE = 6
REPLY_HEADER_SIZE = REQUEST_HEADER_SIZE + 16
TRANSITION_SIZE = 9

_HEADER = struct.Struct("<BBI")


class ProtocolError(ValueError):
    """Bytes that are not a valid message of the protocol."""


class RequestType(IntEnum):
    """``BT::Monitor::RequestType``: the ASCII letter in a request header."""

    FULLTREE = ord("T")
    STATUS = ord("S")
    BLACKBOARD = ord("B")
    HOOK_INSERT = ord("I")
    HOOK_REMOVE = ord("R")
    BREAKPOINT_REACHED = ord("N")
    BREAKPOINT_UNLOCK = ord("U")
    HOOKS_DUMP = ord("D")
    REMOVE_ALL_HOOKS = ord("A")
    DISABLE_ALL_HOOKS = ord("X")
    TOGGLE_RECORDING = ord("r")
    GET_TRANSITIONS = ord("t")
    UNDEFINED = 0


class NodeStatus(IntEnum):
    """``BT::NodeStatus`` as it travels in the status buffer."""

    IDLE = 0
    RUNNING = 1
    SUCCESS = 2
    FAILURE = 3
    SKIPPED = 4
    IDLE_FROM_SUCCESS = 12
    IDLE_FROM_FAILURE = 13
    IDLE_FROM_RUNNING = 11


@dataclass(frozen=True, slots=True)
class RequestHeader:
    """The first frame of a request (and of its reply)."""

    type: int
    unique_id: int
    protocol: int = PROTOCOL_ID

    def encode(self) -> bytes:
        return _HEADER.pack(self.protocol & 0xFF, self.type & 0xFF, self.unique_id & 0xFFFFFFFF)

    @classmethod
    def decode(cls, frame: bytes) -> RequestHeader:
        """Read a request header; BT.CPP refuses any first frame that is not 6 bytes long."""
        if len(frame) != REQUEST_HEADER_SIZE:
            raise ProtocolError(
                f"a request header is {REQUEST_HEADER_SIZE} bytes, got {len(frame)}")
        protocol, type_, unique_id = _HEADER.unpack(frame)
        return cls(type_, unique_id, protocol)


@dataclass(frozen=True, slots=True)
class ReplyHeader:
    """The first frame of a reply: the request's header and the tree's 16-byte UUID."""

    request: RequestHeader
    tree_uuid: bytes

    def encode(self) -> bytes:
        if len(self.tree_uuid) != 16:
            raise ProtocolError(f"a tree UUID is 16 bytes, got {len(self.tree_uuid)}")
        head = RequestHeader(self.request.type, self.request.unique_id, PROTOCOL_ID)
        return head.encode() + self.tree_uuid

    @classmethod
    def decode(cls, frame: bytes) -> ReplyHeader:
        if len(frame) != REPLY_HEADER_SIZE:
            raise ProtocolError(f"a reply header is {REPLY_HEADER_SIZE} bytes, got {len(frame)}")
        return cls(RequestHeader.decode(frame[:REQUEST_HEADER_SIZE]), bytes(frame[6:]))


def status_buffer(uids: Sequence[int]) -> bytearray:
    """A status buffer with every node IDLE: 3 bytes per uid (uint16 little-endian, status)."""
    buf = bytearray(3 * len(uids))
    for i, uid in enumerate(uids):
        if not 0 <= uid <= 0xFFFF:
            raise ProtocolError(f"node uid {uid} does not fit in 16 bits")
        buf[3 * i] = uid & 0xFF
        buf[3 * i + 1] = uid >> 8
    return buf


def parse_status_buffer(buf: bytes) -> list[tuple[int, int]]:
    """``(uid, status)`` pairs of a status buffer."""
    if len(buf) % 3:
        raise ProtocolError(f"a status buffer is 3 bytes per node, got {len(buf)} bytes")
    return [(buf[i] | buf[i + 1] << 8, buf[i + 2]) for i in range(0, len(buf), 3)]


def encode_transition(timestamp_us: int, uid: int, status: int) -> bytes:
    """One ``GET_TRANSITIONS`` record: 48-bit µs timestamp, uint16 uid, uint8 status."""
    return (timestamp_us & 0xFFFF_FFFF_FFFF).to_bytes(6, "little") + struct.pack(
        "<HB", uid, status)


def parse_transitions(buf: bytes) -> list[tuple[int, int, int]]:
    """``(timestamp_us, uid, status)`` records of a ``GET_TRANSITIONS`` reply."""
    if len(buf) % TRANSITION_SIZE:
        raise ProtocolError(f"transitions are {TRANSITION_SIZE} bytes each, got {len(buf)} bytes")
    out = []
    for i in range(0, len(buf), TRANSITION_SIZE):
        ts = int.from_bytes(buf[i:i + 6], "little")
        uid, status = struct.unpack_from("<HB", buf, i + 6)
        out.append((ts, uid, status))
    return out
