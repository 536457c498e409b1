"""The attachment rmw_zenoh sends with every sample: sequence number, source time, publisher GID.

rmw_zenoh (``attachment_helpers.cpp``) writes it with Zenoh's serializer
(``zenoh::ext::Serializer``): the sequence number (int64, little endian; the first sample of a
publisher is 1), the source timestamp (int64 nanoseconds since the UNIX epoch, little endian)
and the 16-byte GID as a sequence (its length, 16, as a one-byte LEB128 varint, then the
bytes): 33 bytes in all. Its subscriptions drop a sample that comes without one.
``tests/test_ros2_attachment.py`` checks this layout against ``zenoh.ext.z_serialize``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from phast.interop.ros2.errors import BAD_ATTACHMENT, Ros2DecodeError

GID_SIZE = 16
_LAYOUT = struct.Struct(f"<qqB{GID_SIZE}s")
SIZE = _LAYOUT.size


@dataclass(frozen=True)
class Attachment:
    """Sequence number (from 1), source time (ns since the UNIX epoch), publisher GID (16 bytes)."""

    sequence_number: int
    source_timestamp_ns: int
    source_gid: bytes

    def encode(self) -> bytes:
        return _LAYOUT.pack(self.sequence_number, self.source_timestamp_ns, GID_SIZE, self.source_gid)


def encode_attachment(sequence_number: int, source_timestamp_ns: int, source_gid: bytes) -> bytes:
    """The attachment's bytes without building an :class:`Attachment` (the publisher's path)."""
    return _LAYOUT.pack(sequence_number, source_timestamp_ns, GID_SIZE, source_gid)


def decode_attachment(raw: bytes | None) -> Attachment:
    """Parse an attachment; raises :class:`Ros2DecodeError` (``bad attachment``) if it is not one."""
    if raw is None:
        raise Ros2DecodeError(BAD_ATTACHMENT, "the sample has no attachment")
    if len(raw) != SIZE:
        raise Ros2DecodeError(BAD_ATTACHMENT, f"attachment has {len(raw)} bytes, expected {SIZE}")
    seq, stamp, gid_len, gid = _LAYOUT.unpack(raw)
    if gid_len != GID_SIZE:
        raise Ros2DecodeError(BAD_ATTACHMENT, f"GID length is {gid_len}, expected {GID_SIZE}")
    return Attachment(seq, stamp, gid)
