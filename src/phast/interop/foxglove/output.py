"""Where Foxglove messages go: an MCAP recording, a live websocket server, or both at once.

:class:`FoxgloveOutput` owns one ``foxglove.Context``: a channel is made once, and every
message logged on it reaches each sink of the context — the MCAP file written by
foxglove-sdk's writer and the websocket server Foxglove connects to (``ws://HOST:PORT``,
loopback unless told otherwise). Times are nanoseconds since the epoch.

Typed channels carry Foxglove's schemas (protobuf-encoded by foxglove-sdk): ``/tf``
(``foxglove.FrameTransforms``), ``/scene`` (``foxglove.SceneUpdate``, sent again to every
live client that subscribes later), ``/log`` (``foxglove.Log``), ``/joint_states``
(``foxglove.JointStates``) and any number of ``foxglove.PoseInFrame`` topics
(:meth:`FoxgloveOutput.log_pose`). Other data goes on JSON channels with a JSON schema
(:meth:`FoxgloveOutput.json_channel`). No message ever holds a non-finite number
(:mod:`.finite`): typed builders return ``None`` for one, and :attr:`FoxgloveOutput.dropped`
counts the messages not sent per topic; JSON messages carry ``null`` in its place.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections import Counter
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import foxglove
from foxglove.channels import (
    FrameTransformsChannel,
    JointStatesChannel,
    LogChannel,
    PoseInFrameChannel,
    SceneUpdateChannel,
)
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from foxglove.messages import FrameTransforms, JointStates, SceneUpdate
from foxglove.websocket import ChannelView, Client, ServerListener, WebSocketServer

from phast.geometry import Pose
from phast.interop.foxglove.finite import json_safe
from phast.interop.foxglove.messages import WORLD_FRAME, log_message, pose_in_frame
from phast.interop.foxglove.sink import RecordingFile

DEFAULT_PORT = 8765
"""foxglove-sdk's (and Foxglove's) default websocket port."""

TF = "/tf"
SCENE = "/scene"
LOG = "/log"
JOINT_STATES = "/joint_states"


CHUNK_BYTES = 64 * 1024
"""The MCAP chunks' uncompressed size."""


class FoxgloveError(RuntimeError):
    """The recording cannot be written, or the live server cannot listen."""


class RecordingWriteError(FoxgloveError):
    """Writing the recording failed while the trial ran (a full disk, an I/O error)."""


class _SceneOnSubscribe(ServerListener):
    """Server listener: a client that subscribes to the scene gets it sent again."""

    def __init__(self) -> None:
        self.pending = False

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        if channel.topic == SCENE:
            self.pending = True


class FoxgloveOutput:
    """Foxglove channels with an MCAP recording (``record``) and/or a live server (``serve``:
    a port, 0 for any free one). ``flush_s``: the recording is flushed to disk at least this
    often (wall time), so a killed run leaves a readable file."""

    def __init__(self, *, record: str | Path | None = None, serve: int | None = None,
                 host: str = "127.0.0.1", name: str = "phast", flush_s: float = 0.5) -> None:
        if record is None and serve is None:
            raise ValueError("a Foxglove output needs a recording path, a server port or both")
        self.context = foxglove.Context()
        self.path = None if record is None else Path(record)
        self._writer: Any = None
        self.server: WebSocketServer | None = None
        self._listener = _SceneOnSubscribe()
        self._scene: SceneUpdate | None = None
        self._file: RecordingFile | None = None
        self._reported = False
        if self.path is not None:
            try:
                self._file = RecordingFile(self.path)
            except OSError as exc:
                raise FoxgloveError(f"{self.path}: cannot write the recording: "
                                    f"{exc.strerror or exc}") from None
            try:
                # Chunks compressed on the writing thread: no compression threads competing
                # with the loop for the cores. Small chunks: a chunk is what a killed run
                # loses at most beyond the last flush.
                options = MCAPWriteOptions(compression=MCAPCompression.Zstd, chunk_size=CHUNK_BYTES,
                                           compression_threads=0)
                self._writer = foxglove.open_mcap(self._file, context=self.context,
                                                  writer_options=options)
            except Exception as exc:  # foxglove-sdk raises its own error types
                self._file.close()
                raise FoxgloveError(f"{self.path}: cannot write the recording: {exc}") from None
        ctx = self.context
        self.tf = FrameTransformsChannel(TF, context=ctx)
        self.scene = SceneUpdateChannel(SCENE, context=ctx)
        self.log = LogChannel(LOG, context=ctx)
        self.joints = JointStatesChannel(JOINT_STATES, context=ctx)
        self.poses: dict[str, PoseInFrameChannel] = {}
        self.json: dict[str, foxglove.Channel] = {}
        if serve is not None:
            try:
                self.server = foxglove.start_server(name=name, host=host, port=serve,
                                                    context=ctx,
                                                    server_listener=self._listener)
            except Exception as exc:
                self.close()
                raise FoxgloveError(f"the Foxglove server cannot listen on {host}:{serve}: "
                                    f"{exc}") from None
        self.flush_s = flush_s
        self._last_flush = time.monotonic()
        self.dropped: Counter[str] = Counter()
        self.messages = 0
        self._closed = False

    @property
    def port(self) -> int | None:
        """The live server's port (``None`` without a server)."""
        return None if self.server is None else self.server.port

    # --- channels ------------------------------------------------------------------------
    def json_channel(self, topic: str, schema: Mapping[str, Any]) -> foxglove.Channel:
        """A JSON channel with this JSON schema (its ``title`` names the schema)."""
        title = str(schema.get("title", topic.strip("/").replace("/", ".")))
        channel = foxglove.Channel(topic, schema=foxglove.Schema(
            name=title, encoding="jsonschema", data=json.dumps(schema).encode()),
            message_encoding="json", context=self.context)
        self.json[topic] = channel
        return channel

    # --- logging -------------------------------------------------------------------------
    def log_scene(self, update: SceneUpdate, t_ns: int) -> None:
        """The scene's entities; sent again to every client that subscribes later."""
        self._scene = update
        self.scene.log(update, log_time=t_ns)
        self.messages += 1

    def log_transforms(self, transforms: FrameTransforms | None, t_ns: int) -> None:
        if transforms is None:
            self.dropped[TF] += 1
            return
        self.tf.log(transforms, log_time=t_ns)
        self.messages += 1
        if self._listener.pending and self._scene is not None:
            self._listener.pending = False
            self.scene.log(self._scene, log_time=t_ns)

    def pose_channel(self, topic: str) -> PoseInFrameChannel:
        """The ``foxglove.PoseInFrame`` channel of ``topic`` (made on first use)."""
        channel = self.poses.get(topic)
        if channel is None:
            channel = self.poses[topic] = PoseInFrameChannel(topic, context=self.context)
        return channel

    def log_pose(self, topic: str, pose: Pose, t_ns: int, frame_id: str = WORLD_FRAME) -> None:
        """``pose`` on the PoseInFrame channel ``topic`` (not sent if not finite)."""
        msg = pose_in_frame(pose, t_ns, frame_id)
        if msg is None:
            self.dropped[topic] += 1
            return
        channel = self.poses.get(topic) or self.pose_channel(topic)
        channel.log(msg, log_time=t_ns)
        self.messages += 1

    def log_joint_states(self, states: JointStates | None, t_ns: int) -> None:
        if states is None:
            self.dropped[JOINT_STATES] += 1
            return
        self.joints.log(states, log_time=t_ns)
        self.messages += 1

    def log_event(self, message: str, t_ns: int, *, level: str = "info",
                  name: str = "phast") -> None:
        self.log.log(log_message(message, t_ns, level=level, name=name), log_time=t_ns)
        self.messages += 1

    def log_json(self, topic: str, message: Mapping[str, Any], t_ns: int) -> None:
        """A JSON message; non-finite numbers are written as ``null``."""
        try:
            data = json.dumps(message, separators=(",", ":"), allow_nan=False)
        except (ValueError, TypeError):  # a non-finite number, or a value JSON does not know
            data = json.dumps(json_safe(message), separators=(",", ":"), allow_nan=False)
        self.json[topic].log(data.encode(), log_time=t_ns)
        self.messages += 1

    def flush(self) -> None:
        """Write what is buffered to the recording now (complete records and a provisional
        footer: a readable file, :mod:`.sink`). Raises :class:`RecordingWriteError` if the
        file cannot be written."""
        if self._writer is not None:
            with contextlib.suppress(Exception):  # the file's own error is checked below
                self._writer.flush()
            self._last_flush = time.monotonic()
            self._check()

    def maybe_flush(self) -> None:
        """Flush the recording if ``flush_s`` has passed since the last flush."""
        if self._writer is None:
            return
        now = time.monotonic()
        if now - self._last_flush >= self.flush_s:
            self.flush()

    def _check(self) -> None:
        """Raise the recording's write error, once."""
        f = self._file
        if f is not None and f.error is not None and not self._reported:
            self._reported = True
            err = f.error
            raise RecordingWriteError(
                f"{self.path}: cannot write the recording: {err.strerror or err} "
                f"(written up to byte {f.committed_bytes})")

    @property
    def write_error(self) -> OSError | None:
        """The error that stopped the recording, if one did."""
        return None if self._file is None else self._file.error

    def write_metadata(self, name: str, values: Mapping[str, str]) -> None:
        if self._writer is not None:
            try:
                self._writer.write_metadata(name, {str(k): str(v) for k, v in values.items()})
            except Exception:
                if self.write_error is None:
                    raise
            self._check()

    def close(self) -> None:
        """Finish the recording and stop the server (idempotent)."""
        if getattr(self, "_closed", False):
            return
        self._closed = True
        try:
            if self._writer is not None:
                try:
                    self._writer.close()
                except Exception:  # the file's error, reported below
                    if self.write_error is None:
                        raise
                finally:
                    if self._file is not None:
                        self._file.close()
                self._check()
        finally:
            if self.server is not None:
                self.server.stop()

    def __enter__(self) -> FoxgloveOutput:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
