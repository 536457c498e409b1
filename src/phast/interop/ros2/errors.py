"""What can go wrong on the ROS 2 bridge, as exceptions that say what and where."""

from __future__ import annotations

from dataclasses import dataclass


class Ros2Error(RuntimeError):
    """Base class of every error the ROS 2 bridge raises."""


class Ros2NameError(Ros2Error, ValueError):
    """A topic, node or namespace name that ROS 2 would not accept (the rule is in the message)."""


class UnknownMessageType(Ros2Error, KeyError):
    """A message type the bridge has no codec (or no definition) for."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else "unknown message type"


class Ros2EncodeError(Ros2Error, ValueError):
    """A value that must not go on the wire (NaN pose, inconsistent lengths, ...)."""


class Ros2ConnectionError(Ros2Error):
    """The Zenoh session could not be opened, or no router answered in time."""


class Ros2DecodeError(Ros2Error):
    """A received sample that was rejected; ``reason`` is one of :data:`REJECT_REASONS`.

    The reason is a fixed string (it is what the bridge counts); ``detail`` says what exactly
    was wrong with this sample.
    """

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


MALFORMED_CDR = "malformed CDR"
"""The payload is not a CDR encoding of the topic's type (truncated, wrong encapsulation, ...)."""
INVALID_VALUE = "invalid value"
"""It decodes, but a value is unusable: NaN or infinite numbers, a zero quaternion, lengths that
do not match."""
WRONG_TYPE = "wrong type"
"""A sample on the topic's name with another message type or another definition (type hash)."""
BAD_ATTACHMENT = "bad attachment"
"""The sample has no rmw_zenoh attachment (sequence number, timestamp, GID) or a malformed one;
rmw_zenoh drops such samples too."""
WRONG_FRAME = "wrong frame"
"""The header names another frame than the one configured."""

REJECT_REASONS: tuple[str, ...] = (MALFORMED_CDR, INVALID_VALUE, WRONG_TYPE, BAD_ATTACHMENT, WRONG_FRAME)


@dataclass(frozen=True)
class ConfigProblem:
    """One problem in a configuration: the file, the dotted key (``robot.ros2.domain``), what."""

    source: str
    key: str
    message: str

    def __str__(self) -> str:
        if not self.key:
            return f"{self.source}: {self.message}"
        table, _, leaf = self.key.rpartition(".")
        where = f"[{table}] {leaf}" if table else leaf
        return f"{self.source}: {where} {self.message}"


class Ros2ConfigError(Ros2Error, ValueError):
    """A ``[robot.ros2]`` table that cannot be used; lists every problem with its file and key."""

    def __init__(self, problems: list[ConfigProblem]) -> None:
        super().__init__("; ".join(str(p) for p in problems))
        self.problems = tuple(problems)
