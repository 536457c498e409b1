"""``[robot.ros2]``: how PHAST reaches a ROS 2 arm, validated with located errors.

Every key is optional; the defaults (below, and in :class:`Ros2Settings`) reach an arm on the
same machine through rmw_zenoh's router::

    [robot.ros2]
    domain = 0                      # ROS_DOMAIN_ID
    zenoh = "tcp/localhost:7447"    # the Zenoh router (rmw_zenohd) to connect to
    mode = "peer"                   # or "client": everything through the router
    listen = ["tcp/localhost:0"]    # this node's own endpoints (loopback by default)
    node = "phast"                  # node name and namespace in the ROS graph
    namespace = "/"
    state = "pose"                  # "pose": PoseStamped topics; "tf": one TFMessage topic
    state_timeout_s = 0.1           # no state for this long ends the trial with a hold

    [robot.ros2.topics]
    ee_target = "/phast/ee_target"  # PoseStamped out: the end-effector target
    ee_twist = ""                   # TwistStamped out (e.g. MoveIt Servo's delta_twist_cmds); "" = off
    ee_pose = "/phast/ee_pose"      # PoseStamped in: the measured end effector (state = "pose")
    tf = "/tf"                      # TFMessage in (state = "tf"): moving frames
    tf_static = "/tf_static"        # TFMessage in (state = "tf"): fixed frames, latched
    joint_states = "/joint_states"
    task_state = "/phast/task_state"
    joy = "/joy"                    # sensor_msgs/Joy for --device ros2-joy
    objects = { cup = "/phast/cup_pose" }  # PoseStamped in per tracked object (state = "pose")

    [robot.ros2.frames]
    world = "world"                 # frame of every target and measured pose
    ee = "phast_ee"                 # TF child frame of the end effector (state = "tf")
    twist = ""                      # frame of the TwistStamped: "" (the world frame) or ee
    objects = { cup = "cup" }       # TF child frame per tracked object (state = "tf")

Problems are collected, not stopped at: :class:`Ros2ConfigError` lists each with its file and
key (``scene.toml: [robot.ros2.topics] ee_pose ...``).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

from phast.files import MIB, UserFileError, read_toml
from phast.interop.ros2.errors import ConfigProblem, Ros2ConfigError, Ros2NameError
from phast.interop.ros2.names import (
    MAX_DOMAIN_ID,
    fully_qualified_topic,
    validate_namespace,
    validate_node_name,
)
from phast.interop.ros2.session import DEFAULT_LISTEN, DEFAULT_ROUTER, endpoint_problem

STATE_INPUTS = ("pose", "tf")
_FRAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-/]*$")
_OBJECT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Ros2Topics:
    """Topic names (fully qualified once validated); ``ee_twist`` empty means no twist output."""

    ee_target: str = "/phast/ee_target"
    ee_twist: str = ""
    ee_pose: str = "/phast/ee_pose"
    tf: str = "/tf"
    tf_static: str = "/tf_static"
    joint_states: str = "/joint_states"
    task_state: str = "/phast/task_state"
    joy: str = "/joy"
    objects: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True)
class Ros2Frames:
    """TF frame ids: the world frame of targets and poses, the end effector's, the objects'."""

    world: str = "world"
    ee: str = "phast_ee"
    twist: str = ""
    objects: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def twist_frame(self) -> str:
        return self.twist or self.world


@dataclass(frozen=True)
class Ros2Settings:
    """A validated ``[robot.ros2]`` table (see the module docstring for the keys)."""

    domain: int = 0
    zenoh: str = DEFAULT_ROUTER
    mode: str = "peer"
    listen: tuple[str, ...] = DEFAULT_LISTEN
    node: str = "phast"
    namespace: str = "/"
    state: str = "pose"
    state_timeout_s: float = 0.1
    topics: Ros2Topics = Ros2Topics()
    frames: Ros2Frames = Ros2Frames()
    source: str = ""

    def with_endpoint(self, zenoh: str) -> Ros2Settings:
        """The same settings with another router endpoint (``--zenoh``); raises
        :class:`Ros2ConfigError` if it is not an endpoint."""
        problem = endpoint_problem(zenoh)
        if problem:
            raise Ros2ConfigError([ConfigProblem("--zenoh", "zenoh", problem)])
        return replace(self, zenoh=zenoh)


# --- validation -------------------------------------------------------------------------------

Check = Callable[[Any], str | None]


def _is_str(value: Any) -> str | None:
    return None if isinstance(value, str) else "must be a string"


def _domain(value: Any) -> str | None:
    if isinstance(value, bool) or not isinstance(value, int):
        return "must be an integer (ROS_DOMAIN_ID)"
    return None if 0 <= value <= MAX_DOMAIN_ID else f"is {value}, outside [0, {MAX_DOMAIN_ID}]"


def _endpoint(value: Any) -> str | None:
    return _is_str(value) or endpoint_problem(value)


def _listen(value: Any) -> str | None:
    if not isinstance(value, list) or not value:
        return "must be a non-empty list of Zenoh endpoints"
    for item in value:
        problem = _endpoint(item)
        if problem:
            return problem
    return None


def _mode(value: Any) -> str | None:
    return None if value in ("peer", "client") else "must be 'peer' or 'client'"


def _name_check(validate: Callable[[str], str]) -> Check:
    def check(value: Any) -> str | None:
        if not isinstance(value, str):
            return "must be a string"
        try:
            validate(value)
        except Ros2NameError as exc:
            return str(exc)
        return None
    return check


def _state(value: Any) -> str | None:
    return None if value in STATE_INPUTS else f"must be one of {', '.join(map(repr, STATE_INPUTS))}"


def _timeout(value: Any) -> str | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return "must be a finite number of seconds"
    return None if 0.001 <= value <= 10.0 else f"is {value}, outside [0.001, 10] s"


def _frame(value: Any, optional: bool = False) -> str | None:
    if not isinstance(value, str):
        return "must be a string (a TF frame id)"
    if optional and value == "":
        return None
    if not _FRAME.match(value):
        return (f"{value!r} is not a TF frame id (letters, digits, '_', '.', '-', '/'; "
                "not starting with '/')")
    return None


_TOP: dict[str, Check] = {
    "domain": _domain, "zenoh": _endpoint, "mode": _mode, "listen": _listen,
    "node": _name_check(validate_node_name), "namespace": _name_check(validate_namespace),
    "state": _state, "state_timeout_s": _timeout,
}
_TOPIC_KEYS = ("ee_target", "ee_twist", "ee_pose", "tf", "tf_static", "joint_states", "task_state",
               "joy")
_OPTIONAL_TOPICS = {"ee_twist"}
_FRAME_KEYS = ("world", "ee", "twist")
_DEFAULT_TOPICS = Ros2Topics()


def _unknown(problems: list[ConfigProblem], source: str, prefix: str, table: Mapping[str, Any],
             known: tuple[str, ...]) -> None:
    for key in table:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(known)})"
            problems.append(ConfigProblem(source, f"{prefix}.{key}", f"is not a known key{hint}"))


def _subtable(problems: list[ConfigProblem], source: str, key: str, value: Any) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        problems.append(ConfigProblem(source, key, "must be a table"))
        return {}
    return value


def ros2_settings_from_dict(table: Mapping[str, Any] | None, source: str = "<scene>",
                            prefix: str = "robot.ros2") -> Ros2Settings:
    """Validate a ``[robot.ros2]`` table (``None``: all defaults).

    Raises :class:`Ros2ConfigError` listing every problem with ``source`` and the dotted key.
    """
    problems: list[ConfigProblem] = []
    data = _subtable(problems, source, prefix, table)
    _unknown(problems, source, prefix, data, (*_TOP, "topics", "frames"))
    for key, check in _TOP.items():
        if key in data:
            msg = check(data[key])
            if msg:
                problems.append(ConfigProblem(source, f"{prefix}.{key}", msg))
    namespace = data.get("namespace", "/")
    if _TOP["namespace"](namespace) is not None:
        namespace = "/"

    topics_in = _subtable(problems, source, f"{prefix}.topics", data.get("topics"))
    _unknown(problems, source, f"{prefix}.topics", topics_in, (*_TOPIC_KEYS, "objects"))
    topics: dict[str, str] = {}

    def topic(key: str, value: Any, optional: bool) -> str | None:
        where = f"{prefix}.topics.{key}"
        if not isinstance(value, str):
            problems.append(ConfigProblem(source, where, "must be a string (a topic name)"))
            return None
        if optional and value == "":
            return ""
        try:
            return fully_qualified_topic(value, namespace)
        except Ros2NameError as exc:
            problems.append(ConfigProblem(source, where, str(exc)))
            return None

    for key in _TOPIC_KEYS:
        if key in topics_in:
            resolved = topic(key, topics_in[key], key in _OPTIONAL_TOPICS)
            if resolved is not None:
                topics[key] = resolved
        else:
            topics[key] = getattr(_DEFAULT_TOPICS, key)
    object_topics: dict[str, str] = {}
    objects_in = _subtable(problems, source, f"{prefix}.topics.objects", topics_in.get("objects"))
    for name, value in objects_in.items():
        if not _OBJECT.match(str(name)):
            problems.append(ConfigProblem(source, f"{prefix}.topics.objects.{name}", "is not an object name"))
            continue
        resolved = topic(f"objects.{name}", value, False)
        if resolved is not None:
            object_topics[name] = resolved

    outputs = {k: topics.get(k, "") for k in ("ee_target", "ee_twist", "task_state")}
    inputs = {k: topics.get(k, "") for k in ("ee_pose", "tf", "tf_static", "joy")}
    inputs.update({f"objects.{n}": t for n, t in object_topics.items()})
    for out_key, out_topic in outputs.items():
        for in_key, in_topic in inputs.items():
            if out_topic and out_topic == in_topic:
                problems.append(ConfigProblem(
                    source, f"{prefix}.topics.{out_key}",
                    f"is {out_topic!r}, the same topic as {in_key}: PHAST would read its own output"))

    frames_in = _subtable(problems, source, f"{prefix}.frames", data.get("frames"))
    _unknown(problems, source, f"{prefix}.frames", frames_in, (*_FRAME_KEYS, "objects"))
    frames: dict[str, str] = {}
    for key in _FRAME_KEYS:
        if key in frames_in:
            msg = _frame(frames_in[key], optional=key == "twist")
            if msg:
                problems.append(ConfigProblem(source, f"{prefix}.frames.{key}", msg))
            else:
                frames[key] = frames_in[key]
    object_frames: dict[str, str] = {}
    frame_objects_in = _subtable(problems, source, f"{prefix}.frames.objects", frames_in.get("objects"))
    for name, value in frame_objects_in.items():
        msg = _frame(value) if _OBJECT.match(str(name)) else "is not an object name"
        if msg:
            problems.append(ConfigProblem(source, f"{prefix}.frames.objects.{name}", msg))
        else:
            object_frames[name] = value
    world = frames.get("world", Ros2Frames.world)
    twist = frames.get("twist", "")
    if twist not in ("", world, frames.get("ee", Ros2Frames.ee)):
        problems.append(ConfigProblem(source, f"{prefix}.frames.twist",
                                      f"is {twist!r}: twists are sent in the world frame or the "
                                      "end effector's (leave it empty for the world frame)"))
    named = [("ee", frames.get("ee", Ros2Frames.ee))]
    named += [(f"objects.{n}", f) for n, f in object_frames.items()]
    for key, value in named:
        if value == world:
            problems.append(ConfigProblem(source, f"{prefix}.frames.{key}",
                                          f"is {value!r}, the world frame itself"))

    if problems:
        raise Ros2ConfigError(problems)
    return Ros2Settings(
        domain=int(data.get("domain", 0)),
        zenoh=str(data.get("zenoh", DEFAULT_ROUTER)),
        mode=str(data.get("mode", "peer")),
        listen=tuple(data.get("listen", DEFAULT_LISTEN)),
        node=str(data.get("node", "phast")),
        namespace=str(namespace),
        state=str(data.get("state", "pose")),
        state_timeout_s=float(data.get("state_timeout_s", 0.1)),
        topics=Ros2Topics(**topics, objects=MappingProxyType(object_topics)),
        frames=Ros2Frames(**frames, objects=MappingProxyType(object_frames)),
        source=source,
    )


MAX_SETTINGS_BYTES = 1 * MIB
"""The largest settings (scene) file read."""


def load_ros2_settings(path: str | Path) -> Ros2Settings:
    """Read ``[robot.ros2]`` from a TOML file (the scene); raises :class:`Ros2ConfigError`."""
    source = str(path)
    try:
        data = read_toml(path, MAX_SETTINGS_BYTES)
    except UserFileError as exc:
        raise Ros2ConfigError([ConfigProblem(source, "", exc.reason)]) from None
    robot = data.get("robot", {})
    if not isinstance(robot, dict):
        raise Ros2ConfigError([ConfigProblem(source, "robot", "must be a table")])
    return ros2_settings_from_dict(robot.get("ros2"), source)
