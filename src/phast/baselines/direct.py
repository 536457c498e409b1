"""Direct teleoperation: the baselines every assistance is measured against
(docs/design.md §16).

- ``direct``: one always-active phase with the ``Direct`` SCAN, driven through a modal 3-axis
  interface (translation or rotation at a time, a mode button between them) whose rotation is
  about the hand's own axes, like the joystick of an assistive arm such as the Kinova JACO.
- ``direct6``: the same SCAN driven with simultaneous 6-D velocity in the world frame, the
  standard of intracortical BCI arm control (Collinger et al., Lancet 2013; Wodlinger et al.,
  J Neural Eng 2015).
- ``autoswitch``: ``direct`` whose mode the system switches (Herlant, Holladay & Srinivasa,
  "Assistive teleoperation of robot arms via automatic time-optimal mode switching", HRI
  2016); modelled optimistically as switching at once, when the operator would, never wrongly
  (:mod:`phast.inputs.interfaces`).

``speed`` (m/s) and ``rate`` (deg/s) at full input are the palette's nominal SCAN speeds, the
same as the PHAST trees'.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from phast.controller import Interface, Policy
from phast.geometry import quat_rotate
from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S, Direct
from phast.tree import NodeInfo, Phase, PhastTree, Tick
from phast.world import World, WorldObject


class HandFramePolicy:
    """A policy whose angular input (``u[3:6]``) is about the controlled object's own axes:
    it is turned into the world frame, ``R(q) u``, before the wrapped policy sees it."""

    __slots__ = ("_obj", "_policy", "nodes", "phase_names", "tree")

    def __init__(self, policy: Policy, obj: WorldObject) -> None:
        self._policy = policy
        self._obj = obj
        self.phase_names: list[str] = policy.phase_names
        self.nodes: list[NodeInfo] = policy.nodes
        self.tree = policy.tree

    def tick(self, u: Sequence[float], dt: float) -> Tick:
        if len(u) == 6 and (u[3] or u[4] or u[5]):
            w = quat_rotate(self._obj.pose.quat, (u[3], u[4], u[5]))
            u = (u[0], u[1], u[2], w[0], w[1], w[2])
        return self._policy.tick(u, dt)


@dataclass(frozen=True)
class DirectController:
    """Direct teleoperation (see the module docstring); ``frame`` is the frame of the angular
    input: ``"hand"`` (the controlled object's) or ``"world"``."""

    name: str = "direct"
    speed: float = NOMINAL_SPEED_M_S
    rate: float = NOMINAL_RATE_DEG_S
    interface: Interface = field(default="modal-hand")
    frame: Literal["hand", "world"] = "hand"

    def tree(self, controlled: str) -> PhastTree:
        scan = Direct("move", object=controlled, speed=self.speed, rate=self.rate)
        return PhastTree("Direct", [Phase("direct", [], [scan])], root_name="direct")

    def bind(self, world: World) -> Policy:
        policy = self.tree(world.controlled).compile(world)
        if self.frame == "hand":
            return HandFramePolicy(policy, world.get(world.controlled))
        return policy


def direct6() -> DirectController:
    """``direct6``: simultaneous 6-D velocity, world frame."""
    return DirectController(name="direct6", interface="six", frame="world")


def autoswitch() -> DirectController:
    """``autoswitch``: ``direct`` with the mode switched by the system."""
    return DirectController(name="autoswitch", interface="modal-auto", frame="hand")
