"""A small TF buffer: the newest transform of every frame, and lookups along the frame tree.

ROS 2 publishes its frame tree on ``/tf`` (moving frames, republished continuously) and
``/tf_static`` (fixed frames, published once, latched). :class:`FrameTree` keeps, per child
frame, the newest transform from its parent and when it arrived; :meth:`FrameTree.lookup`
composes the chain from a frame up to an ancestor (``world`` → ``base_link`` → … → ``tool0``)
and says how old its oldest moving link is — static links never age. It holds the newest
transforms only (no interpolation in time, unlike tf2's buffer): a controller that reads the
measured pose once per tick needs no more.

Updates come from Zenoh's threads, lookups from the control loop; a lock keeps them apart.
"""

from __future__ import annotations

import math
import threading
from typing import NamedTuple

from phast.geometry import IDENTITY_POSE, Pose, pose_compose
from phast.interop.ros2.messages import Transforms

MAX_DEPTH = 64
"""The longest chain :meth:`FrameTree.lookup` follows (a guard against a cycle in bad data)."""


class _Link(NamedTuple):
    parent: str
    pose: Pose
    received_s: float
    static: bool


class Lookup(NamedTuple):
    """A frame's pose in an ancestor frame; ``received_s``: when the chain's oldest moving link
    arrived (``time.monotonic()`` s; ``inf`` if every link is static)."""

    pose: Pose
    received_s: float


class FrameTree:
    """The newest transform per child frame (see the module docstring)."""

    def __init__(self) -> None:
        self._links: dict[str, _Link] = {}
        self._lock = threading.Lock()

    def update(self, transforms: Transforms, received_s: float, static: bool = False) -> None:
        """Take a ``TFMessage``'s transforms, received at ``received_s`` (monotonic seconds)."""
        with self._lock:
            for t in transforms.transforms:
                if t.child_frame and t.parent_frame and t.child_frame != t.parent_frame:
                    self._links[t.child_frame] = _Link(t.parent_frame, t.pose, received_s, static)

    def lookup(self, ancestor: str, frame: str) -> Lookup | None:
        """``frame``'s pose in ``ancestor``, or ``None`` if the tree does not (yet) join them."""
        if frame == ancestor:
            return Lookup(IDENTITY_POSE, math.inf)
        chain: list[_Link] = []
        with self._lock:
            current = frame
            while current != ancestor:
                link = self._links.get(current)
                if link is None or len(chain) >= MAX_DEPTH:
                    return None
                chain.append(link)
                current = link.parent
        pose = IDENTITY_POSE
        oldest = math.inf
        for link in reversed(chain):  # from the ancestor down to the frame
            pose = pose_compose(pose, link.pose)
            if not link.static and link.received_s < oldest:
                oldest = link.received_s
        return Lookup(pose, oldest)

    def frames(self) -> list[str]:
        with self._lock:
            return sorted(self._links)
