"""``--robot ros2``: an arm on ROS 2, driven through Zenoh in rmw_zenoh's wire format.

:class:`Ros2Robot` is a :class:`~phast.robots.base.RealRobot`: the loop drives it like a
simulation (``command`` then ``step(dt)`` each tick) and the trial runs in real time.

Out: every tick, the end-effector target the safety stage let through, as
``geometry_msgs/msg/PoseStamped`` in the world frame on ``/phast/ee_target``; optionally also
as a velocity, ``geometry_msgs/msg/TwistStamped`` (what MoveIt Servo takes): the step from
the measured pose to the target divided by the tick, in the world frame or the end
effector's. The safety stage bounds that step, so the twist is bounded by its speed limits.

In: the measured end-effector pose, either as ``PoseStamped`` in the world frame
(``state = "pose"``, topic ``/phast/ee_pose``) or from the TF tree (``state = "tf"``: the
end-effector frame looked up in the world frame through ``/tf`` and ``/tf_static``), and
optionally tracked objects' poses the same way. Each tick the newest measurement goes into
the world (the grasped object follows). A measurement older than ``state_timeout_s``
(0.1 s) — the driver stopped, the link broke, or only invalid samples arrived — is a
:class:`~phast.robots.base.RobotFault` with its reason: the trial ends and the robot is told
to hold (the target becomes the last measured pose). Bad samples are rejected and counted
(:meth:`Ros2Robot.counts`, in the trial's result), never used.

Settings: ``[robot.ros2]`` of the scene (:mod:`phast.interop.ros2.config`); ``--zenoh``
overrides the router endpoint.
"""

from __future__ import annotations

import math
import time
from typing import Any

from phast.geometry import Pose, quat_conj, quat_mul, quat_rotate, quat_to_rotvec
from phast.interop.ros2.codecs import POSE_STAMPED, TF_MESSAGE, TWIST_STAMPED
from phast.interop.ros2.config import Ros2Settings, ros2_settings_from_dict
from phast.interop.ros2.errors import Ros2Error
from phast.interop.ros2.messages import StampedPose, StampedTwist, Transforms
from phast.interop.ros2.node import Publisher, Received, Ros2Node, Subscription
from phast.interop.ros2.qos import LATCHED
from phast.interop.ros2.tf import FrameTree
from phast.robots.base import RobotFault, RobotState
from phast.scene import Scene
from phast.world import World

CONNECT_TIMEOUT_S = 5.0
"""How long :meth:`Ros2Robot.connect` waits for the router and for the first measured state."""
GRACE_S = 0.02
"""How long a tick that finds the state too old yields, so that Zenoh's threads can hand over
samples that arrived while the loop's thread was busy, before it declares the robot lost."""


class Ros2Robot:
    """An arm on ROS 2 (see the module docstring)."""

    name = "ros2"

    def __init__(self, settings: Ros2Settings | None = None, *,
                 connect_timeout_s: float = CONNECT_TIMEOUT_S) -> None:
        self.settings = settings or Ros2Settings()
        self.state_timeout_s = self.settings.state_timeout_s
        self.connect_timeout_s = connect_timeout_s
        self.node: Ros2Node | None = None
        self._world: World | None = None
        self._target_pub: Publisher[StampedPose] | None = None
        self._twist_pub: Publisher[StampedTwist] | None = None
        self._ee_sub: Subscription[StampedPose] | None = None
        self._object_subs: dict[str, Subscription[StampedPose]] = {}
        self._subs: list[Subscription[Any]] = []
        self._tree = FrameTree()
        self._object_frames: dict[str, str] = {}
        self._t0 = 0.0
        self._target: Pose | None = None
        self._measured: Pose | None = None
        self._measured_at = -math.inf
        self._twist_ee = False
        self.targets_sent = 0
        self.holds_sent = 0
        self.faults = 0
        self._fault = ""
        self._fault_age_s: float | None = None

    @classmethod
    def from_scene(cls, scene: Scene, *, zenoh: str | None = None) -> Ros2Robot:
        """The robot that the scene's ``[robot.ros2]`` describes (``zenoh``: another router).

        Raises :class:`~phast.interop.ros2.errors.Ros2ConfigError` with the file and key of
        every problem.
        """
        settings = ros2_settings_from_dict(scene.robot_settings.get("ros2"), scene.source or scene.name)
        if zenoh is not None:
            settings = settings.with_endpoint(zenoh)
        return cls(settings)

    # --- the Robot seam --------------------------------------------------------------------
    def connect(self, world: World) -> None:
        """Join the ROS graph, declare the topics, wait for the first measured state."""
        s = self.settings
        tracked = dict(s.topics.objects) if s.state == "pose" else dict(s.frames.objects)
        for name in tracked:
            if not world.has(name):
                raise RobotFault(f"[robot.ros2] tracks {name!r}, which the scene does not have "
                                 f"(objects: {', '.join(n for n in world.names() if n != 'ee')})")
            if name == world.grasped:
                raise RobotFault(f"[robot.ros2] tracks {name!r}, but it is in the gripper: its "
                                 "pose follows the end effector's")
        try:
            self.node = node = Ros2Node(s.node, domain=s.domain, namespace=s.namespace,
                                        endpoint=s.zenoh, listen=s.listen, mode=s.mode)
        except Ros2Error as exc:
            raise RobotFault(f"cannot join ROS 2: {exc}") from None
        try:
            self._declare(node, tracked)
            if not node.wait_for_router(self.connect_timeout_s):
                raise RobotFault(f"no Zenoh router at {s.zenoh} after {self.connect_timeout_s:g} s "
                                 "(start rmw_zenohd, or phast zenoh-router, or pass --zenoh)")
            deadline = time.monotonic() + self.connect_timeout_s
            while self._newest() is None:
                if time.monotonic() > deadline:
                    raise RobotFault(f"no end-effector state from {self._state_source()} within "
                                     f"{self.connect_timeout_s:g} s (is the arm's driver, or "
                                     f"phast sim-node, running?){self._rejections()}")
                time.sleep(0.005)
        except BaseException:
            self.close()
            raise
        self._world = world
        self._t0 = time.monotonic()
        self._take_state(time.monotonic())

    def _declare(self, node: Ros2Node, tracked: dict[str, str]) -> None:
        s = self.settings
        self._target_pub = node.publisher(s.topics.ee_target, POSE_STAMPED)
        if s.topics.ee_twist:
            self._twist_pub = node.publisher(s.topics.ee_twist, TWIST_STAMPED)
            self._twist_ee = s.frames.twist_frame == s.frames.ee and s.frames.ee != s.frames.world
        world_frame = s.frames.world
        if s.state == "pose":
            self._ee_sub = node.subscription(s.topics.ee_pose, POSE_STAMPED, frame_id=world_frame)
            self._subs.append(self._ee_sub)
            for name, topic in tracked.items():
                sub = node.subscription(topic, POSE_STAMPED, frame_id=world_frame)
                self._object_subs[name] = sub
                self._subs.append(sub)
        else:
            self._object_frames = tracked
            tree = self._tree

            def on_tf(r: Received[Transforms]) -> None:
                tree.update(r.value, r.received_monotonic_s)

            def on_tf_static(r: Received[Transforms]) -> None:
                tree.update(r.value, r.received_monotonic_s, static=True)

            self._subs.append(node.subscription(s.topics.tf, TF_MESSAGE, on_tf))
            self._subs.append(node.subscription(s.topics.tf_static, TF_MESSAGE, on_tf_static, qos=LATCHED))

    def command(self, ee_pose: Pose) -> None:
        self._target = ee_pose

    def step(self, dt: float) -> None:
        """Send the target (and twist), then take the newest measured state into the world."""
        target = self._target
        if target is not None and self._target_pub is not None:
            self._send(target, dt)
        now = time.monotonic()
        self._take_state(now)
        age = now - self._measured_at
        if age > self.state_timeout_s:
            age = self._wait_briefly(now)
        if age > self.state_timeout_s:
            self.faults += 1
            self._fault_age_s = age
            self._fault = (f"no end-effector state from {self._state_source()} for {age:.2f} s "
                           f"(more than {self.state_timeout_s:g} s): the arm's driver or the link "
                           f"to it stopped{self._rejections()}")
            raise RobotFault(self._fault)

    def state(self) -> RobotState:
        if self._measured is None:
            raise RobotFault("the ROS 2 robot is not connected")
        return RobotState(self._measured_at - self._t0, self._measured)

    def hold(self) -> None:
        """Make the last measured pose the target (and send a zero twist)."""
        if self._measured is None or self._target_pub is None or self.node is None:
            return
        self._target = self._measured
        try:
            self._target_pub.publish(StampedPose(self.settings.frames.world, time.time_ns(), self._measured))
            if self._twist_pub is not None:
                self._twist_pub.publish(StampedTwist(self.settings.frames.twist_frame, time.time_ns(),
                                                     (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
            self.holds_sent += 1
        except Ros2Error:
            pass  # the session is gone: nothing can be told any more

    def close(self) -> None:
        if self.node is not None:
            node, self.node = self.node, None
            node.close()

    # --- counts (the trial's summary) -----------------------------------------------------
    def counts(self) -> dict[str, Any]:
        """What went over the link and what was refused (see :class:`phast.runtime.result.Counting`)."""
        rejected: dict[str, int] = {}
        topics: dict[str, Any] = {}
        last = ""
        for sub in self._subs:
            st = sub.stats()
            for reason, n in st.rejected.items():
                rejected[reason] = rejected.get(reason, 0) + n
            topics[st.topic] = {"received": st.received, "accepted": st.accepted,
                                "rejected": st.rejected_total}
            last = st.last_rejection or last
        out: dict[str, Any] = {
            "targets_sent": self.targets_sent,
            "twists_sent": self._twist_pub.published if self._twist_pub is not None else 0,
            "holds_sent": self.holds_sent,
            "rejected": rejected,
            "last_rejection": last,
            "topics": topics,
            "state_faults": self.faults,
            "fault": self._fault,
            "fault_state_age_s": None if self._fault_age_s is None else round(self._fault_age_s, 4),
            "state_age_s": round(time.monotonic() - self._measured_at, 4)
            if math.isfinite(self._measured_at) else None,
        }
        if self.node is not None:
            c = self.node.connection_stats()
            out.update(router_connected=c.router_connected, router_losses=c.router_losses,
                       router_connects=c.router_connects)
        return out

    # --- internals ------------------------------------------------------------------------
    def _send(self, target: Pose, dt: float) -> None:
        s = self.settings
        stamp = time.time_ns()
        assert self._target_pub is not None
        self._target_pub.publish(StampedPose(s.frames.world, stamp, target))
        self.targets_sent += 1
        measured = self._measured
        if self._twist_pub is not None and measured is not None and dt > 0.0:
            (px, py, pz), (tx, ty, tz) = measured.position, target.position
            linear = ((tx - px) / dt, (ty - py) / dt, (tz - pz) / dt)
            rv = quat_to_rotvec(quat_mul(target.quat, quat_conj(measured.quat)))
            angular = (rv[0] / dt, rv[1] / dt, rv[2] / dt)
            if self._twist_ee:  # world → end-effector frame
                inverse = quat_conj(measured.quat)
                linear, angular = quat_rotate(inverse, linear), quat_rotate(inverse, angular)
            self._twist_pub.publish(StampedTwist(s.frames.twist_frame, stamp, linear, angular))

    def _wait_briefly(self, since: float) -> float:
        """The state's age after yielding for up to :data:`GRACE_S`: samples that arrived while
        this thread held the interpreter (a slow start, a long tick) are taken in then."""
        deadline = since + GRACE_S
        while True:
            time.sleep(0.001)
            now = time.monotonic()
            self._take_state(now)
            age = now - self._measured_at
            if age <= self.state_timeout_s or now >= deadline:
                return age

    def _newest(self) -> tuple[Pose, float] | None:
        if self._ee_sub is not None:
            r = self._ee_sub.latest()
            return None if r is None else (r.value.pose, r.received_monotonic_s)
        found = self._tree.lookup(self.settings.frames.world, self.settings.frames.ee)
        return None if found is None else (found.pose, min(found.received_s, time.monotonic()))

    def _take_state(self, now: float) -> None:
        newest = self._newest()
        if newest is not None:
            self._measured, self._measured_at = newest
        world = self._world
        if world is None or self._measured is None:
            return
        world.set_ee_pose(self._measured)
        for name, sub in self._object_subs.items():
            r = sub.latest()
            if r is not None:
                world.get(name).pose = r.value.pose
        for name, frame in self._object_frames.items():
            found = self._tree.lookup(self.settings.frames.world, frame)
            if found is not None:
                world.get(name).pose = found.pose

    def _state_source(self) -> str:
        s = self.settings
        if s.state == "pose":
            return s.topics.ee_pose
        return f"TF ({s.frames.world} → {s.frames.ee} on {s.topics.tf}, {s.topics.tf_static})"

    def _rejections(self) -> str:
        last = ""
        for sub in self._subs:
            last = sub.stats().last_rejection or last
        return f"; the last sample refused: {last}" if last else ""
