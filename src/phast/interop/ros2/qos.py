"""Quality of service, and the compact form rmw_zenoh writes into liveliness tokens.

The policies and their numbers are ROS 2's (``rmw/types.h``). rmw_zenoh first adapts a profile
(``QoS::best_available_qos``): a ``SYSTEM_DEFAULT`` policy and a zero depth take its defaults
(reliable, volatile, keep last 42, infinite durations, automatic liveliness). In a token the
adapted profile is written as

    <reliability>:<durability>:<history>,<depth>:<deadline s>,<deadline ns>:
    <lifespan s>,<lifespan ns>:<liveliness>,<lease s>,<lease ns>

(one line, no break)
where every value equal to rmw_zenoh's default is left empty; the ``rclcpp`` default
(reliable, volatile, keep last 10) is ``::,10:,:,:,,``.

What each policy does on Zenoh: ``BEST_EFFORT`` and ``RELIABLE`` choose the Zenoh reliability
of the publisher; ``TRANSIENT_LOCAL`` gives the publisher a cache of ``depth`` samples that
late subscribers query; ``KEEP_ALL`` with ``RELIABLE`` makes the publisher block rather than
drop under congestion. Deadline, lifespan and liveliness are carried in the token only.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import IntEnum

from phast.interop.ros2.errors import Ros2Error


class Reliability(IntEnum):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class Durability(IntEnum):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class History(IntEnum):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class Liveliness(IntEnum):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_NODE = 2
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


Duration = tuple[int, int]
"""(seconds, nanoseconds), as ``rmw_time_t``."""
INFINITE: Duration = (9223372036, 854775807)
"""``RMW_DURATION_INFINITE``."""
UNSPECIFIED: Duration = (0, 0)
"""``RMW_DURATION_UNSPECIFIED``: the implementation's default (infinite for rmw_zenoh)."""

ZENOH_DEFAULT_DEPTH = 42


@dataclass(frozen=True)
class QosProfile:
    """A ROS 2 QoS profile; the defaults are ``rclcpp``'s (reliable, volatile, keep last 10)."""

    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    history: History = History.KEEP_LAST
    depth: int = 10
    deadline: Duration = UNSPECIFIED
    lifespan: Duration = UNSPECIFIED
    liveliness: Liveliness = Liveliness.SYSTEM_DEFAULT
    liveliness_lease: Duration = UNSPECIFIED

    def adapted(self) -> QosProfile:
        """The profile rmw_zenoh actually uses (its ``best_available_qos``).

        Raises :class:`Ros2Error` for ``UNKNOWN`` policies, which rmw_zenoh refuses.
        """
        if (self.reliability == Reliability.UNKNOWN or self.durability == Durability.UNKNOWN
                or self.history == History.UNKNOWN or self.liveliness == Liveliness.UNKNOWN):
            raise Ros2Error(f"QoS {self} has an UNKNOWN policy, which rmw_zenoh does not support")
        if self.depth < 0:
            raise Ros2Error(f"QoS depth {self.depth} is negative")
        d = ZENOH_DEFAULT
        return replace(
            self,
            reliability=d.reliability if self.reliability == Reliability.SYSTEM_DEFAULT else self.reliability,
            durability=d.durability if self.durability == Durability.SYSTEM_DEFAULT else self.durability,
            history=d.history if self.history == History.SYSTEM_DEFAULT else self.history,
            depth=d.depth if self.depth == 0 else self.depth,
            deadline=d.deadline if self.deadline == UNSPECIFIED else self.deadline,
            lifespan=d.lifespan if self.lifespan == UNSPECIFIED else self.lifespan,
            liveliness=d.liveliness if self.liveliness == Liveliness.SYSTEM_DEFAULT else self.liveliness,
            liveliness_lease=d.liveliness_lease if self.liveliness_lease == UNSPECIFIED
            else self.liveliness_lease,
        )

    def to_keyexpr(self) -> str:
        """The compact form of the adapted profile, as in rmw_zenoh's liveliness tokens."""
        q, d = self.adapted(), ZENOH_DEFAULT

        def part(value: int, default: int) -> str:
            return "" if value == default else str(int(value))

        return (
            f"{part(q.reliability, d.reliability)}:{part(q.durability, d.durability)}:"
            f"{part(q.history, d.history)},{part(q.depth, d.depth)}:"
            f"{part(q.deadline[0], d.deadline[0])},{part(q.deadline[1], d.deadline[1])}:"
            f"{part(q.lifespan[0], d.lifespan[0])},{part(q.lifespan[1], d.lifespan[1])}:"
            f"{part(q.liveliness, d.liveliness)},{part(q.liveliness_lease[0], d.liveliness_lease[0])},"
            f"{part(q.liveliness_lease[1], d.liveliness_lease[1])}"
        )

    @classmethod
    def from_keyexpr(cls, text: str) -> QosProfile:
        """Parse the compact form (empty fields are rmw_zenoh's defaults).

        Raises :class:`Ros2Error` when ``text`` is not of that form.
        """
        d = ZENOH_DEFAULT
        parts = text.split(":")
        groups = [p.split(",") for p in parts]
        if len(parts) != 6 or [len(g) for g in groups] != [1, 1, 2, 2, 2, 3]:
            raise Ros2Error(f"QoS {text!r} is not of rmw_zenoh's form R:D:H,depth:s,ns:s,ns:L,s,ns")

        def num(s: str, default: int) -> int:
            if s == "":
                return default
            if not s.isdigit():
                raise Ros2Error(f"QoS {text!r}: {s!r} is not a non-negative integer")
            return int(s)

        try:
            return cls(
                reliability=Reliability(num(groups[0][0], d.reliability)),
                durability=Durability(num(groups[1][0], d.durability)),
                history=History(num(groups[2][0], d.history)),
                depth=num(groups[2][1], d.depth),
                deadline=(num(groups[3][0], d.deadline[0]), num(groups[3][1], d.deadline[1])),
                lifespan=(num(groups[4][0], d.lifespan[0]), num(groups[4][1], d.lifespan[1])),
                liveliness=Liveliness(num(groups[5][0], d.liveliness)),
                liveliness_lease=(num(groups[5][1], d.liveliness_lease[0]),
                                  num(groups[5][2], d.liveliness_lease[1])),
            )
        except ValueError as exc:
            raise Ros2Error(f"QoS {text!r}: {exc}") from None


ZENOH_DEFAULT = QosProfile(
    reliability=Reliability.RELIABLE, durability=Durability.VOLATILE, history=History.KEEP_LAST,
    depth=ZENOH_DEFAULT_DEPTH, deadline=INFINITE, lifespan=INFINITE,
    liveliness=Liveliness.AUTOMATIC, liveliness_lease=INFINITE,
)
"""rmw_zenoh's defaults (``qos.cpp``), the reference of the compact form."""

DEFAULT = QosProfile()
"""``rclcpp``'s default for publishers and subscriptions (keep last 10)."""
SENSOR_DATA = QosProfile(reliability=Reliability.BEST_EFFORT, depth=5)
"""``rmw_qos_profile_sensor_data``: best effort, keep last 5."""
LATCHED = QosProfile(durability=Durability.TRANSIENT_LOCAL, depth=1)
"""Transient local, keep last 1 (``/tf_static``, ``/robot_description``)."""
