"""The per-sample attachment, checked against Zenoh's own serializer."""

from __future__ import annotations

import pytest
import zenoh
from hypothesis import given
from hypothesis import strategies as st
from zenoh.ext import Int64, z_deserialize, z_serialize

from phast.interop.ros2 import BAD_ATTACHMENT, Attachment, Ros2DecodeError, decode_attachment

int64 = st.integers(-(2**63), 2**63 - 1)


@given(int64, int64, st.binary(min_size=16, max_size=16))
def test_layout_is_zenoh_ext_serializer_of_int64_int64_bytes(seq: int, stamp: int, gid: bytes) -> None:
    # rmw_zenoh: zenoh::ext::Serializer on (int64_t, int64_t, std::array<uint8_t, 16>).
    ours = Attachment(seq, stamp, gid).encode()
    assert ours == z_serialize((Int64(seq), Int64(stamp), gid)).to_bytes()
    assert len(ours) == 33 and ours[16] == 16
    assert decode_attachment(ours) == Attachment(seq, stamp, gid)
    assert z_deserialize(tuple[Int64, Int64, bytes], zenoh.ZBytes(ours)) == (seq, stamp, gid)


@pytest.mark.parametrize("raw", [None, b"", b"\x00" * 32, b"\x00" * 34,
                                 b"\x00" * 16 + b"\x0f" + b"\x00" * 16])
def test_malformed_attachments_are_rejected(raw: bytes | None) -> None:
    with pytest.raises(Ros2DecodeError) as info:
        decode_attachment(raw)
    assert info.value.reason == BAD_ATTACHMENT
