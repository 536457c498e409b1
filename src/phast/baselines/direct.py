"""Direct teleoperation: the baseline every assistance is measured against."""

from __future__ import annotations

from dataclasses import dataclass, field

from phast.controller import Interface, Policy
from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S, Direct
from phast.tree import Phase, PhastTree
from phast.world import World


@dataclass(frozen=True)
class DirectController:
    """Direct teleoperation: one always-active phase with the ``Direct`` SCAN.

    Driven through a modal 3-axis interface (translation or rotation at a time), like the
    joystick of an assistive arm such as the Kinova JACO. ``speed`` (m/s) and ``rate``
    (deg/s) at full input are the palette's nominal SCAN speeds, the same as the PHAST trees'.
    """

    name: str = "direct"
    speed: float = NOMINAL_SPEED_M_S
    rate: float = NOMINAL_RATE_DEG_S
    interface: Interface = field(default="modal")

    def tree(self, controlled: str) -> PhastTree:
        scan = Direct("move", object=controlled, speed=self.speed, rate=self.rate)
        return PhastTree("Direct", [Phase("direct", [], [scan])], root_name="direct")

    def bind(self, world: World) -> Policy:
        return self.tree(world.controlled).compile(world)
