"""Reading trial recordings (MCAP files written by :class:`phast.observers.recorder.Recorder`).

:func:`read_recording` decodes every message per topic, also of a file cut short (a killed
run: everything up to the last complete chunk, with ``truncated`` set); :func:`summarize_recording`
says what a recording shows (``phast replay``). The topics are listed in
:mod:`phast.observers.recorder`; the trial's metadata names the task and the channel its state
is on.

Messages are decoded against their channel's schema: JSON channels are parsed (strictly: a
``NaN`` or ``Infinity`` is an error, recordings never hold one), protobuf channels (Foxglove's
typed schemas) are decoded with the ``FileDescriptorSet`` the writer stored as the schema
(``mcap-protobuf-support``) into plain dicts with the schema's field names. Log times are
wall-clock nanoseconds since the epoch (the trial's start plus its time); messages come back
with the trial time in seconds, counted from the ``/tree/structure`` message written at the
start (:attr:`Recording.start_ns`).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from google.protobuf.json_format import MessageToDict
from mcap.exceptions import InvalidMagic
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

TREE_STATUS = "/tree/status"
TREE_STRUCTURE = "/tree/structure"
EVENTS = "/events"
RAW_INPUT = "/input"
FILTERED_INPUT = "/input/filtered"
COMMAND = "/command"
COMMAND_TREE = "/command/tree"
POSE_PREFIX = "/pose/"


class RecordingError(ValueError):
    """A file that is not an MCAP recording (or cannot be read at all)."""


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


@dataclass
class Recording:
    """A recording read back: decoded messages per topic, ``(t_s, message)`` each, ``t_s``
    the trial time of the message (its log time less :attr:`start_ns`); ``schemas`` names
    each topic's schema."""

    path: str
    topics: dict[str, list[tuple[float, Any]]] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    truncated: bool = False
    start_ns: int = 0
    schemas: dict[str, str] = field(default_factory=dict)

    def messages(self, topic: str) -> list[tuple[float, Any]]:
        return self.topics.get(topic, [])

    @property
    def end_s(self) -> float:
        return max((m[-1][0] for m in self.topics.values() if m), default=0.0)


def read_recording(path: str | Path) -> Recording:
    """Read a recording, also one cut short (a killed run): everything up to the last
    complete chunk is returned and ``truncated`` is set."""
    name = str(path)
    try:
        f = open(path, "rb")  # noqa: SIM115
    except FileNotFoundError:
        raise RecordingError(f"{name}: no such file") from None
    except OSError as exc:
        raise RecordingError(f"{name}: cannot read: {exc}") from None
    rec = Recording(name)
    channels: dict[int, Channel] = {}
    schemas: dict[int, Schema] = {}
    decoders: dict[int, Any] = {}
    protobuf = DecoderFactory()
    raw: dict[str, list[tuple[int, Any]]] = {}
    footer_seen = False
    with f:
        reader = StreamReader(f, record_size_limit=1 << 30)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    schema = schemas.get(record.schema_id)
                    raw.setdefault(record.topic, [])
                    rec.schemas[record.topic] = schema.name if schema is not None else ""
                    if record.message_encoding == "protobuf":
                        decoders[record.id] = protobuf.decoder_for("protobuf", schema)
                elif isinstance(record, Message):
                    ch = channels.get(record.channel_id)
                    if ch is None:
                        continue
                    data: Any = record.data
                    if ch.message_encoding == "json":
                        data = json.loads(record.data, parse_constant=_no_constant)
                    elif decoders.get(ch.id) is not None:
                        data = MessageToDict(decoders[ch.id](record.data),
                                             preserving_proto_field_name=True)
                    raw[ch.topic].append((record.log_time, data))
                elif isinstance(record, Metadata):
                    rec.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    footer_seen = True
        except InvalidMagic:
            raise RecordingError(f"{name}: not an MCAP file") from None
        except Exception:  # a file cut short ends in a partial record: keep what came before
            pass
    start = raw.get(TREE_STRUCTURE)
    everything = [t for msgs in raw.values() for t, _ in msgs]
    rec.start_ns = start[0][0] if start else min(everything, default=0)
    for topic, msgs in raw.items():
        rec.topics[topic] = [((t - rec.start_ns) / 1e9, m) for t, m in msgs]
    rec.truncated = not footer_seen
    return rec


def _component(value: Any) -> float:
    """One recorded input component: a number, or ``null`` for one that was not finite."""
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"not a number: {value!r}")
    return float(value)


def recorded_input(rec: Recording) -> list[tuple[float, tuple[float, ...]]]:
    """The input samples a recording holds, as they arrived: ``(t_s, values)`` in time order.

    A component that was not a finite number (recorded as ``null``) comes back as ``nan`` and
    a sample without values (a source's *hold now*) as an empty tuple, so a replay meets the
    same bad input and holds (the input stage rejects any non-finite sample alike). Raises
    :class:`RecordingError` if the file has no input channel or a sample is malformed.
    """
    if RAW_INPUT not in rec.topics:
        raise RecordingError(f"{rec.path}: no {RAW_INPUT} channel (not a phast recording?)")
    rows: list[tuple[float, tuple[float, ...]]] = []
    for log_t, msg in rec.messages(RAW_INPUT):
        try:
            for sample in msg.get("samples", []):
                rows.append((float(sample["t"]), tuple(_component(v) for v in sample["u"])))
        except (AttributeError, KeyError, TypeError, ValueError):
            raise RecordingError(f"{rec.path}: a malformed {RAW_INPUT} message at "
                                 f"{log_t:.3f} s") from None
    rows.sort(key=lambda row: row[0])
    return rows


def summarize_recording(rec: Recording) -> dict[str, Any]:
    """What a recording shows: duration, ticks, time per phase, the task's last state (its
    numbers at the top level: ``poured_ml``, ...), events, how it ended."""
    status = rec.messages(TREE_STATUS)
    structure = rec.messages(TREE_STRUCTURE)
    phases: list[str] = structure[0][1].get("phases", []) if structure else []
    per_phase: dict[str, float] = {p: 0.0 for p in phases}
    per_phase["none"] = 0.0
    prev = 0.0
    for t, msg in status:
        name = msg.get("phase") or "none"
        per_phase[name] = per_phase.get(name, 0.0) + (t - prev)
        prev = t
    trial = rec.metadata.get("trial", {})
    channel = trial.get("task_channel", "")
    states = rec.messages(channel) if channel else []
    last_state = states[-1][1] if states else {}
    events = rec.messages(EVENTS)
    kinds = Counter(e[1].get("kind", "?") for e in events)
    end = next((e[1].get("data", {}) for e in reversed(events) if e[1].get("kind") == "end"), None)
    rejected = sum(int(e[1].get("data", {}).get("count", 0)) for e in events
                   if e[1].get("kind") == "input_rejected")
    filtered = rec.messages(FILTERED_INPUT)
    holds = sum(1 for _, m in filtered if not m.get("ok", True))
    out: dict[str, Any] = {
        "file": rec.path,
        "truncated": rec.truncated,
        "trial": trial,
        "task": trial.get("task", ""),
        "duration_s": round(status[-1][0], 6) if status else 0.0,
        "ticks": len(status),
        "phase_time_s": {k: round(v, 6) for k, v in per_phase.items()},
    }
    for key, value in last_state.items():
        if key != "t" and isinstance(value, (int, float)) and not isinstance(value, bool) \
                and key not in out:
            out[key] = round(float(value), 3)
    out.update({
        "rejected_inputs": rejected,
        "held_ticks": holds,
        "events": dict(kinds),
        "end": end,
        "messages": {topic: len(msgs) for topic, msgs in rec.topics.items()},
    })
    return out
