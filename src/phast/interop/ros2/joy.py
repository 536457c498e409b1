"""``--input ros2-joy[:SPEC]``: ``sensor_msgs/msg/Joy`` from a ROS 2 topic as PHAST's input.

A ROS joystick driver (``joy_node``), a SpaceMouse driver (``spacenav_node``) or anything else
that publishes ``sensor_msgs/msg/Joy`` drives PHAST. Each message that arrives becomes one
input sample: the chosen axes, in order, as the sample's components (world frame: x forward,
y left, z up; then, for 6-axis samples, the rotations), at the time it arrived.

``SPEC`` is ``TOPIC`` (default ``/joy``) optionally followed by ``?key=value&...``:

* ``axes=1,0,4`` — which Joy axes give the components (default ``1,0,4``: a gamepad's left
  stick forward/back and left/right, the right stick up/down, as ROS's ``joy_node`` numbers
  them); ``-N`` inverts axis ``N`` (``-0`` too). Three or six entries.
* ``zenoh=tcp/localhost:7447`` — the router (``phast run --zenoh`` also sets it);
* ``domain=0`` — the ROS domain id.

The input stage validates what arrives (values outside [-1, 1] are rejected, a stream that
stops makes the robot hold after the input watchdog's timeout); a message that is not a valid
``Joy`` (malformed CDR, NaN axes, another type on the topic) is refused before that and
counted (:meth:`JoySource.counts`, ``counts.input`` in ``phast run --json``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any
from urllib.parse import parse_qs

from phast.inputs.base import InputError, Sample, SourceError, TrialView
from phast.interop.ros2.codecs import JOY
from phast.interop.ros2.errors import Ros2Error
from phast.interop.ros2.messages import JoyInput
from phast.interop.ros2.names import fully_qualified_topic
from phast.interop.ros2.node import Received, Ros2Node, Subscription
from phast.interop.ros2.session import DEFAULT_ROUTER, endpoint_problem

DEFAULT_AXES: tuple[str, ...] = ("1", "0", "4")
CONNECT_TIMEOUT_S = 5.0


class JoySource:
    """An input source fed by ``sensor_msgs/msg/Joy`` messages (see the module docstring)."""

    name = "ros2-joy"
    mode_switches = 0

    def __init__(self, topic: str = "/joy", *, axes: Sequence[str] = DEFAULT_AXES,
                 endpoint: str = DEFAULT_ROUTER, domain: int = 0, node_name: str = "phast_joy") -> None:
        try:
            self.topic = fully_qualified_topic(topic)
        except Ros2Error as exc:
            raise SourceError(f"ros2-joy: {exc}") from None
        if len(axes) not in (3, 6):
            raise SourceError(f"ros2-joy: axes must name 3 or 6 Joy axes, got {len(axes)}")
        picks: list[tuple[int, float]] = []
        for a in axes:
            text = a.strip()
            sign = -1.0 if text.startswith("-") else 1.0
            digits = text.lstrip("-")
            if not digits.isdigit():
                raise SourceError(f"ros2-joy: axis {a!r} is not an axis number (e.g. 1, or -1 to invert)")
            picks.append((int(digits), sign))
        self._picks = tuple(picks)
        problem = endpoint_problem(endpoint)
        if problem:
            raise SourceError(f"ros2-joy: zenoh {problem}")
        self.endpoint = endpoint
        self.domain = domain
        self.node_name = node_name
        self._node: Ros2Node | None = None
        self._sub: Subscription[JoyInput] | None = None
        self._lock = threading.Lock()
        self._pending: list[Sample] = []
        self._t0 = 0.0
        self.too_few_axes = 0

    @classmethod
    def from_spec(cls, argument: str) -> JoySource:
        """``TOPIC?axes=1,0,4&zenoh=ENDPOINT&domain=N`` (every part optional)."""
        topic, _, query = argument.partition("?")
        try:
            params = parse_qs(query, strict_parsing=bool(query))
        except ValueError:
            raise SourceError(f"ros2-joy: {query!r} is not key=value&key=value") from None
        unknown = sorted(set(params) - {"axes", "zenoh", "domain"})
        if unknown:
            raise SourceError(f"ros2-joy: unknown option {unknown[0]!r} (axes, zenoh, domain)")
        kwargs: dict[str, Any] = {}
        if "axes" in params:
            kwargs["axes"] = tuple(params["axes"][-1].split(","))
        if "zenoh" in params:
            kwargs["endpoint"] = params["zenoh"][-1]
        if "domain" in params:
            text = params["domain"][-1]
            if not text.isdigit() or int(text) > 232:
                raise SourceError(f"ros2-joy: domain {text!r} must be an integer in [0, 232]")
            kwargs["domain"] = int(text)
        return cls(topic or "/joy", **kwargs)

    def with_endpoint(self, endpoint: str) -> JoySource:
        """The same source on another router (``phast run --zenoh``)."""
        axes = tuple(("-" if sign < 0 else "") + str(i) for i, sign in self._picks)
        return JoySource(self.topic, axes=axes, endpoint=endpoint, domain=self.domain,
                         node_name=self.node_name)

    # --- the InputSource protocol ---------------------------------------------------------
    def start(self, view: TrialView, seed: int) -> None:
        """Join the ROS graph and subscribe; raises :class:`InputError` if that fails."""
        self.close()
        try:
            self._node = Ros2Node(self.node_name, domain=self.domain, endpoint=self.endpoint)
        except Ros2Error as exc:
            raise InputError(f"ros2-joy cannot join ROS 2: {exc}") from None
        if not self._node.wait_for_router(CONNECT_TIMEOUT_S):
            self.close()
            raise InputError(f"ros2-joy: no Zenoh router at {self.endpoint}")
        with self._lock:
            self._pending = []
        self._t0 = time.monotonic()
        self._sub = self._node.subscription(self.topic, JOY, self._on_joy)

    def _on_joy(self, r: Received[JoyInput]) -> None:
        axes = r.value.axes
        n = len(axes)
        try:
            values = tuple(sign * axes[i] for i, sign in self._picks) if n else ()
        except IndexError:
            values = ()
        if not values:
            self.too_few_axes += 1
            return
        sample: Sample = (r.received_monotonic_s - self._t0, values)
        with self._lock:
            self._pending.append(sample)

    def read(self, t: float) -> Sequence[Sample]:
        with self._lock:
            out, self._pending = self._pending, []
        return out

    def counts(self) -> dict[str, Any]:
        """Messages received, accepted, refused by reason, and too short for the axes chosen."""
        if self._sub is None:
            return {"received": 0, "accepted": 0, "rejected": {}, "too_few_axes": self.too_few_axes}
        st = self._sub.stats()
        return {"topic": st.topic, "received": st.received, "accepted": st.accepted,
                "rejected": dict(st.rejected), "last_rejection": st.last_rejection,
                "too_few_axes": self.too_few_axes}

    def close(self) -> None:
        if self._node is not None:
            node, self._node = self._node, None
            node.close()
