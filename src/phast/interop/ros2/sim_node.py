"""``phast sim-node``: PHAST's simulation served as a ROS 2 node, to test a ROS stack against.

:class:`SimNode` runs a simulated arm (``kinematic``, or the JACO in ``mujoco``) and the
scene's task in real time and speaks the same topics as a real arm's driver would, as the
scene's ``[robot.ros2]`` names them (:mod:`phast.interop.ros2.config`):

in
    ``/phast/ee_target`` (``geometry_msgs/msg/PoseStamped``, world frame): the end-effector
    target. The newest valid one is the arm's command; with none for ``command_timeout_s``
    (0.25 s: the input watchdog's default) the arm holds where it is. Targets in another frame
    or otherwise invalid are refused and counted.
out, every tick
    ``/phast/ee_pose`` (``PoseStamped``): the measured end-effector pose;
    ``/tf`` (``tf2_msgs/msg/TFMessage``): world → end effector and world → the grasped
    object; ``/joint_states`` (``sensor_msgs/msg/JointState``) for an arm with joints
    (MuJoCo's JACO; the kinematic arm has none);
out, latched once
    ``/tf_static``: world → every other object of the scene (the cup);
out, every ``task_state_period_s`` (0.05 s)
    ``/phast/task_state`` (``std_msgs/msg/String``): the task's state as JSON (pouring: the
    liquid poured, spilled, left, the bottle's tilt, ...), with ``task`` and ``time_s``.

Frames: the world frame and the end effector's are ``[robot.ros2.frames]``'s; an object's
frame is its entry in ``frames.objects``, or its name. ``phast run TREE --robot ros2`` with the
same scene drives it over the wire. The node starts at the scene's start; run a fresh one for
each trial.
"""

from __future__ import annotations

import gc
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from phast.interop.ros2.codecs import JOINT_STATE, POSE_STAMPED, TASK_STATE, TF_MESSAGE
from phast.interop.ros2.config import Ros2Settings
from phast.interop.ros2.errors import Ros2Error
from phast.interop.ros2.messages import FrameTransform, JointStates, StampedPose, TaskState, Transforms
from phast.interop.ros2.node import Ros2Node
from phast.interop.ros2.qos import LATCHED
from phast.robots.base import Articulated, RobotFault
from phast.robots.registry import RobotUnavailable, make_robot
from phast.runtime.clock import RealTimeClock
from phast.scene import Scene
from phast.tasks.registry import task_class

DEFAULT_NAME = "phast_sim"
CONNECT_TIMEOUT_S = 5.0
WARM_UP_TICKS = 5
"""Steps the arm takes, holding still, before the node serves (kernels compile on first use)."""


class SimNodeError(RuntimeError):
    """The node cannot start: an unknown simulation, no router, a task the scene cannot hold."""


@dataclass(frozen=True)
class SimNodeSummary:
    """What a sim node did, for its exit message (``phast sim-node --json``)."""

    sim: str
    reason: str
    ticks: int
    time_s: float
    targets: dict[str, Any]
    held_ticks: int
    published: dict[str, int]
    missed_deadlines: int
    max_lateness_ms: float
    connection: dict[str, Any]
    task: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"sim": self.sim, "reason": self.reason, "ticks": self.ticks, "time_s": self.time_s,
                "targets": self.targets, "held_ticks": self.held_ticks, "published": self.published,
                "missed_deadlines": self.missed_deadlines, "max_lateness_ms": self.max_lateness_ms,
                "connection": self.connection,
                "task": self.task}


class SimNode:
    """A simulation as a ROS 2 node (see the module docstring)."""

    def __init__(self, scene: Scene, sim: str = "mujoco", settings: Ros2Settings | None = None, *,
                 name: str = DEFAULT_NAME, rate_hz: float = 100.0, command_timeout_s: float = 0.25,
                 task_state_period_s: float = 0.05) -> None:
        self.scene = scene
        self.sim = sim
        self.settings = settings or Ros2Settings()
        self.name = name
        self.rate_hz = rate_hz
        self.command_timeout_s = command_timeout_s
        self.task_state_period_s = task_state_period_s

    def run(self, duration_s: float | None = None, stop: threading.Event | None = None,
            ready: Callable[[str], None] | None = None) -> SimNodeSummary:
        """Serve until ``stop`` is set or ``duration_s`` has passed; ``ready`` is told once the
        topics are declared. Raises :class:`SimNodeError` when it cannot start."""
        s, scene = self.settings, self.scene
        world = scene.build_world()
        task = task_class(scene)(scene, world)
        try:
            robot = make_robot(self.sim, scene)
        except RobotUnavailable as exc:
            raise SimNodeError(str(exc)) from None
        try:
            robot.connect(world)
        except RobotFault as exc:
            robot.close()
            raise SimNodeError(f"the {self.sim} simulation cannot start: {exc}") from None
        task.start()
        try:
            node = Ros2Node(self.name, domain=s.domain, namespace=s.namespace, endpoint=s.zenoh,
                            listen=s.listen, mode=s.mode)
        except Ros2Error as exc:
            robot.close()
            raise SimNodeError(str(exc)) from None
        try:
            return self._serve(node, robot, world, task, duration_s, stop or threading.Event(), ready)
        finally:
            try:
                robot.hold()
            finally:
                robot.close()
                node.close()

    def _serve(self, node: Ros2Node, robot: Any, world: Any, task: Any, duration_s: float | None,
               stop: threading.Event, ready: Callable[[str], None] | None) -> SimNodeSummary:
        s, scene = self.settings, self.scene
        world_frame = s.frames.world
        if not node.wait_for_router(CONNECT_TIMEOUT_S):
            raise SimNodeError(f"no Zenoh router at {s.zenoh} after {CONNECT_TIMEOUT_S:g} s (start "
                               "rmw_zenohd or phast zenoh-router, or pass --zenoh)")
        targets = node.subscription(s.topics.ee_target, POSE_STAMPED, frame_id=world_frame)
        ee_pub = node.publisher(s.topics.ee_pose, POSE_STAMPED)
        tf_pub = node.publisher(s.topics.tf, TF_MESSAGE)
        static_pub = node.publisher(s.topics.tf_static, TF_MESSAGE, qos=LATCHED)
        state_pub = node.publisher(s.topics.task_state, TASK_STATE)
        joints_pub = (node.publisher(s.topics.joint_states, JOINT_STATE)
                      if isinstance(robot, Articulated) else None)
        frame_of = dict(s.frames.objects)
        grasped = world.grasped
        held_obj = world.get(grasped) if grasped is not None else None
        held_frame = frame_of.get(grasped, grasped) if grasped is not None else ""
        stamp = time.time_ns()
        static_pub.publish(Transforms(tuple(
            FrameTransform(world_frame, frame_of.get(name, name), stamp, world.pose_of(name))
            for name in world.names() if name not in ("ee", grasped))))

        dt = 1.0 / self.rate_hz
        for _ in range(WARM_UP_TICKS):  # first steps may compile kernels: not while serving
            robot.command(world.ee.pose)
            robot.step(dt)
        n_ticks = math.inf if duration_s is None else max(1, round(duration_s / dt))
        clock = RealTimeClock(dt)
        if ready is not None:
            ready(f"{self.sim} simulation of {scene.name!r} on ROS 2 domain {s.domain} via {s.zenoh}: "
                  f"targets on {targets.topic.name}, poses on {ee_pub.topic.name} and {tf_pub.topic.name}")
        gc_was_enabled = gc.isenabled()
        gc.collect()
        gc.disable()  # as in a real-time trial: no collection pauses while serving
        try:
            return self._loop(node, robot, world, task, targets, clock, n_ticks, dt, stop,
                              (ee_pub, tf_pub, static_pub, state_pub, joints_pub), held_obj, held_frame)
        finally:
            if gc_was_enabled:
                gc.enable()

    def _loop(self, node: Ros2Node, robot: Any, world: Any, task: Any, targets: Any,
              clock: RealTimeClock, n_ticks: float, dt: float, stop: threading.Event,
              pubs: tuple[Any, ...], held_obj: Any, held_frame: str) -> SimNodeSummary:
        s = self.settings
        world_frame, ee_frame = s.frames.world, s.frames.ee
        ee_pub, tf_pub, static_pub, state_pub, joints_pub = pubs
        state_every = max(1, round(self.task_state_period_s / dt))
        held = 0
        reason = "stopped"
        k = 0
        clock.start()
        while k < n_ticks and not stop.is_set():
            clock.wait(k)
            newest = targets.latest()
            if newest is not None and \
                    time.monotonic() - newest.received_monotonic_s <= self.command_timeout_s:
                robot.command(newest.value.pose)
            else:
                robot.command(world.ee.pose)
                held += 1
            try:
                robot.step(dt)
            except RobotFault as exc:
                reason = f"the simulation failed: {exc}"
                break
            task.step(dt)
            k += 1
            stamp = time.time_ns()
            ee = world.ee.pose
            ee_pub.publish(StampedPose(world_frame, stamp, ee))
            if held_obj is not None:
                tf_pub.publish(Transforms((FrameTransform(world_frame, ee_frame, stamp, ee),
                                           FrameTransform(world_frame, held_frame, stamp, held_obj.pose))))
            else:
                tf_pub.publish(Transforms((FrameTransform(world_frame, ee_frame, stamp, ee),)))
            if joints_pub is not None:
                joints_pub.publish(JointStates(stamp, robot.joint_names,
                                               tuple(float(q) for q in robot.joint_positions())))
            if k % state_every == 0:
                state_pub.publish(TaskState({"task": task.NAME, "time_s": round(k * dt, 6),
                                             **task.channel_state()}))
        else:
            reason = "duration over" if k >= n_ticks else "stopped"
        st = targets.stats()
        c = node.connection_stats()
        published = {p.topic.name: p.published for p in (ee_pub, tf_pub, static_pub, state_pub, joints_pub)
                     if p is not None}
        return SimNodeSummary(
            sim=self.sim, reason=reason, ticks=k, time_s=round(k * dt, 6),
            targets={"received": st.received, "accepted": st.accepted, "rejected": dict(st.rejected),
                     "last_rejection": st.last_rejection},
            held_ticks=held, published=published, missed_deadlines=clock.missed,
            max_lateness_ms=round(max(clock.lateness_us(), default=0.0) / 1000.0, 3),
            connection={"router_connected": c.router_connected, "router_losses": c.router_losses,
                        "router_connects": c.router_connects},
            task=task.metrics(),
        )
