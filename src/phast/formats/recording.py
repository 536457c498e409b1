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
import os
from collections import Counter
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from google.protobuf.json_format import MessageToDict
from mcap.exceptions import EndOfFile, InvalidMagic, RecordLengthLimitExceeded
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


@dataclass(frozen=True)
class Damage:
    """Where a recording stops being readable: ``offset`` (bytes from the start of the file,
    the position of the reader when it broke), ``reason``, and whether the file merely ends
    early (``cut_short``: a killed run) or is corrupt."""

    offset: int
    reason: str
    cut_short: bool


@dataclass
class RecordingScan:
    """What reading a recording through found: the metadata, the schema of each topic, the
    messages read (per topic), whether the file ends as a closed recording does (its
    summary and footer: ``complete``), and the damage, if any."""

    path: str
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    schemas: dict[str, str] = field(default_factory=dict)
    counts: Counter[str] = field(default_factory=Counter)
    complete: bool = False
    damage: Damage | None = None
    size: int = 0

    @property
    def messages(self) -> int:
        return sum(self.counts.values())


MessageSink = Callable[[str, int, Any], None]
"""What :func:`scan_recording` hands each message: topic, log time (ns), decoded message."""


def _cut_short(exc: BaseException) -> bool:
    """Whether a reader's error says the file ends inside a record (a killed run's open
    chunk, a write cut off) rather than that a record is corrupt."""
    return isinstance(exc, (EndOfFile, RecordLengthLimitExceeded))


def scan_recording(path: str | Path, on_message: MessageSink,
                   topics: Collection[str] | None = None, *, into: RecordingScan | None = None,
                   decode_protobuf: bool = True) -> RecordingScan:
    """Read a recording once, start to end, handing every message (of ``topics``, default
    all) to ``on_message`` as it is decoded (protobuf messages stay bytes without
    ``decode_protobuf``); nothing else is kept. A file cut short or
    damaged is read up to where it breaks (:attr:`RecordingScan.damage`). Raises
    :class:`RecordingError` for a file that is not an MCAP recording at all."""
    name = str(path)
    try:
        f = open(path, "rb")  # noqa: SIM115
    except FileNotFoundError:
        raise RecordingError(f"{name}: no such file") from None
    except OSError as exc:
        raise RecordingError(f"{name}: cannot read: {exc.strerror or exc}") from None
    scan = into if into is not None else RecordingScan(name)
    channels: dict[int, Channel] = {}
    schemas: dict[int, Schema] = {}
    decoders: dict[int, Any] = {}
    protobuf = DecoderFactory()
    with f:
        try:
            scan.size = os.fstat(f.fileno()).st_size
        except OSError:
            scan.size = 0
        if scan.size == 0:
            raise RecordingError(f"{name}: an empty file, not an MCAP recording")
        # A record can be no longer than the file: a length beyond it is a file cut short.
        reader = StreamReader(f, validate_crcs=True,
                              record_size_limit=max(1, min(1 << 32, scan.size)))
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    schema = schemas.get(record.schema_id)
                    scan.schemas[record.topic] = schema.name if schema is not None else ""
                    if record.message_encoding == "protobuf" and schema is not None \
                            and decode_protobuf:
                        decoders[record.id] = protobuf.decoder_for("protobuf", schema)
                elif isinstance(record, Message):
                    ch = channels.get(record.channel_id)
                    if ch is None or (topics is not None and ch.topic not in topics):
                        continue
                    data: Any = record.data
                    if ch.message_encoding == "json":
                        data = json.loads(record.data, parse_constant=_no_constant)
                    elif decoders.get(ch.id) is not None:
                        data = MessageToDict(decoders[ch.id](record.data),
                                             preserving_proto_field_name=True)
                    scan.counts[ch.topic] += 1
                    on_message(ch.topic, record.log_time, data)
                elif isinstance(record, Metadata):
                    scan.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    # A closed recording has its summary; a provisional footer (a run that
                    # was killed) has none.
                    scan.complete = record.summary_start != 0
        except InvalidMagic:
            raise RecordingError(f"{name}: not an MCAP file (no MCAP magic at byte 0)") from None
        except Exception as exc:  # everything read so far stays; say where and why it broke
            try:
                offset = f.tell()
            except (OSError, ValueError):
                offset = -1
            # A reader that broke at the very end of the file met a record cut short.
            scan.damage = Damage(offset, f"{type(exc).__name__}: {exc}"
                                 if str(exc) else type(exc).__name__,
                                 _cut_short(exc) or offset >= scan.size)
    return scan


def read_recording(path: str | Path, topics: Collection[str] | None = None) -> Recording:
    """Read a recording (the messages of ``topics``, default all), also one cut short (a
    killed run: everything up to the last complete chunk is returned and ``truncated`` is
    set). Raises :class:`RecordingError` for a file that is not an MCAP recording, one with
    no messages, and one that is corrupt (not merely cut short)."""
    raw: dict[str, list[tuple[int, Any]]] = {}

    def keep(topic: str, log_time: int, data: Any) -> None:
        raw.setdefault(topic, []).append((log_time, data))

    scan = scan_recording(path, keep, topics)
    check_scan(scan)
    rec = Recording(scan.path, metadata=scan.metadata, schemas=dict(scan.schemas))
    start = raw.get(TREE_STRUCTURE)
    rec.start_ns = _start_ns(scan.metadata, start[0][0] if start else None,
                             min((m[0][0] for m in raw.values() if m), default=0))
    for topic in scan.schemas:
        if topics is None or topic in topics:
            rec.topics[topic] = [((t - rec.start_ns) / 1e9, m)
                                 for t, m in raw.get(topic, [])]
    rec.truncated = not scan.complete
    return rec


def check_scan(scan: RecordingScan) -> None:
    """Raise :class:`RecordingError` if the scan found no recording worth the name: nothing
    readable, or a corrupt file (what was recovered is said)."""
    damage = scan.damage
    where = f"at byte {damage.offset} of {scan.size}" if damage else ""
    if damage is not None and not damage.cut_short:
        raise RecordingError(f"{scan.path}: damaged {where} ({damage.reason}); "
                             f"{scan.messages} messages could be read before it")
    if not scan.schemas and not scan.metadata:
        why = f"it ends {where}" if damage else "it holds no channels"
        raise RecordingError(f"{scan.path}: not a readable recording: {why}")


def _start_ns(metadata: dict[str, dict[str, str]], structure_ns: int | None,
              first_ns: int) -> int:
    """The trial's start: the first ``/tree/structure`` message, else the start the trial's
    metadata gives, else the first message."""
    if structure_ns is not None:
        return structure_ns
    try:
        return int(metadata.get("trial", {})["start_ns"])
    except (KeyError, ValueError):
        return first_ns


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


class _Summary:
    """What :func:`summarize_recording` says, built message by message (trial times in s)."""

    def __init__(self) -> None:
        self.phases: list[str] = []
        self.per_phase: dict[str, float] = {"none": 0.0}
        self.prev = 0.0
        self.ticks = 0
        self.last_t = 0.0
        self.task_channel = ""
        self.last_state: dict[str, Any] = {}
        self.kinds: Counter[str] = Counter()
        self.end: Any = None
        self.rejected = 0
        self.holds = 0
        self.structure_seen = False

    def add(self, topic: str, t: float, msg: Any) -> None:
        if topic == TREE_STATUS:
            name = msg.get("phase") or "none"
            self.per_phase[name] = self.per_phase.get(name, 0.0) + (t - self.prev)
            self.prev = self.last_t = t
            self.ticks += 1
        elif topic == TREE_STRUCTURE:
            if not self.structure_seen:
                self.structure_seen = True
                self.phases = list(msg.get("phases", []))
                for p in self.phases:
                    self.per_phase.setdefault(p, 0.0)
        elif topic == EVENTS:
            kind = msg.get("kind", "?")
            self.kinds[kind] += 1
            if kind == "end":
                self.end = msg.get("data", {})
            elif kind == "input_rejected":
                self.rejected += int(msg.get("data", {}).get("count", 0))
        elif topic == FILTERED_INPUT:
            if not msg.get("ok", True):
                self.holds += 1
        elif topic == self.task_channel and self.task_channel:
            self.last_state = msg

    def result(self, path: str, truncated: bool, trial: dict[str, str],
               counts: dict[str, int]) -> dict[str, Any]:
        phase_time = {p: self.per_phase.get(p, 0.0) for p in self.phases}
        phase_time["none"] = self.per_phase.get("none", 0.0)
        for name, value in self.per_phase.items():
            phase_time.setdefault(name, value)
        out: dict[str, Any] = {
            "file": path,
            "truncated": truncated,
            "trial": trial,
            "task": trial.get("task", ""),
            "duration_s": round(self.last_t, 6) if self.ticks else 0.0,
            "ticks": self.ticks,
            "phase_time_s": {k: round(v, 6) for k, v in phase_time.items()},
        }
        for key, value in self.last_state.items():
            if key != "t" and isinstance(value, (int, float)) and not isinstance(value, bool) \
                    and key not in out:
                out[key] = round(float(value), 3)
        out.update({
            "rejected_inputs": self.rejected,
            "held_ticks": self.holds,
            "events": dict(self.kinds),
            "end": self.end,
            "messages": counts,
        })
        return out


def summarize_recording(rec: Recording) -> dict[str, Any]:
    """What a recording shows: duration, ticks, time per phase, the task's last state (its
    numbers at the top level: ``poured_ml``, ...), events, how it ended."""
    trial = rec.metadata.get("trial", {})
    acc = _Summary()
    acc.task_channel = trial.get("task_channel", "")
    for topic in (TREE_STRUCTURE, TREE_STATUS, EVENTS, FILTERED_INPUT, acc.task_channel):
        if topic:
            for t, msg in rec.messages(topic):
                acc.add(topic, t, msg)
    return acc.result(rec.path, rec.truncated, trial,
                      {topic: len(msgs) for topic, msgs in rec.topics.items()})


def summarize_file(path: str | Path) -> tuple[dict[str, Any], RecordingScan]:
    """:func:`summarize_recording` of the file ``path``, read once as a stream: memory does
    not grow with the recording's length. Also returns the scan (its damage, if any); raises
    :class:`RecordingError` as :func:`read_recording` does, except that a corrupt file's
    summary of what could be read is returned with the scan (:attr:`RecordingScan.damage`)."""
    acc = _Summary()
    start: list[int] = []
    scan_ref: list[RecordingScan] = []

    def add(topic: str, log_time: int, msg: Any) -> None:
        if not start:
            trial = scan_ref[0].metadata.get("trial", {}) if scan_ref else {}
            acc.task_channel = trial.get("task_channel", "")
            start.append(_start_ns({"trial": trial}, log_time if topic == TREE_STRUCTURE
                                   else None, log_time))
        acc.add(topic, (log_time - start[0]) / 1e9, msg)

    scan = RecordingScan(str(path))
    scan_ref.append(scan)
    found = scan_recording(path, add, into=scan, decode_protobuf=False)
    if found.damage is None or found.damage.cut_short or not found.messages:
        check_scan(found)
    trial = found.metadata.get("trial", {})
    return acc.result(found.path, not found.complete, trial, dict(found.counts)), found
