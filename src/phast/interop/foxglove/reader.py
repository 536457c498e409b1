"""Reading a Foxglove recording back: every message decoded against its channel's schema.

:func:`read_foxglove` uses MCAP's standard reader (``mcap.reader.make_reader``) with the
protobuf decoder of ``mcap-protobuf-support``, which builds each message type from the
``FileDescriptorSet`` foxglove-sdk wrote as the channel's schema: a message that does not
match its schema does not decode. JSON messages are parsed (``NaN`` or ``Infinity`` in them
is an error: PHAST never writes them). Messages come back as plain dicts (protobuf fields by
their schema names).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from google.protobuf.json_format import MessageToDict
from google.protobuf.message import DecodeError
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory


class FoxgloveReadError(ValueError):
    """A file that is not a readable MCAP recording, or a message that does not decode."""


def _no_constants(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _json(data: bytes) -> Any:
    return json.loads(data, parse_constant=_no_constants)


class JsonDecoderFactory(McapDecoderFactory):
    """Decodes ``json`` messages (strictly: no NaN or Infinity)."""

    def decoder_for(self, message_encoding: str,
                    schema: Schema | None) -> Callable[[bytes], Any] | None:
        return _json if message_encoding == "json" else None


@dataclass(frozen=True)
class ChannelInfo:
    topic: str
    message_encoding: str
    schema_name: str
    schema_encoding: str
    schema_data: bytes


@dataclass
class FoxgloveRecording:
    """Decoded messages per topic as ``(log_time_ns, message)``, and the channels' schemas."""

    path: str
    channels: dict[str, ChannelInfo] = field(default_factory=dict)
    topics: dict[str, list[tuple[int, dict[str, Any]]]] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)

    def messages(self, topic: str) -> list[tuple[int, dict[str, Any]]]:
        return self.topics.get(topic, [])

    def all_messages(self) -> Iterator[tuple[str, int, dict[str, Any]]]:
        for topic, msgs in self.topics.items():
            for t, m in msgs:
                yield topic, t, m


def read_foxglove(path: str | Path) -> FoxgloveRecording:
    """Read every message of an MCAP recording (see the module doc)."""
    name = str(path)
    rec = FoxgloveRecording(name)
    try:
        f = open(path, "rb")  # noqa: SIM115 (closed below)
    except OSError as exc:
        raise FoxgloveReadError(f"{name}: cannot read: {exc.strerror or exc}") from None
    with f:
        try:
            reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory(), JsonDecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    log_time_order=True):
                topic = channel.topic
                if topic not in rec.channels:
                    rec.channels[topic] = ChannelInfo(
                        topic, channel.message_encoding, schema.name if schema else "",
                        schema.encoding if schema else "", schema.data if schema else b"")
                if channel.message_encoding == "json":
                    msg = decoded
                else:
                    msg = MessageToDict(decoded, preserving_proto_field_name=True)
                rec.topics.setdefault(topic, []).append((message.log_time, msg))
            for meta in reader.iter_metadata():
                rec.metadata[meta.name] = dict(meta.metadata)
        except (McapError, DecodeError, ValueError) as exc:
            raise FoxgloveReadError(f"{name}: {exc}") from None
    return rec
