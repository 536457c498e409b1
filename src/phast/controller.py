"""Controllers: what the runtime ticks once per period to turn input into a pose command.

A :class:`Controller` is a picklable description — a PHAST tree (:class:`TreeController`) or a
baseline (:mod:`phast.baselines`) — that :meth:`~Controller.bind` compiles against a trial's
:class:`~phast.world.World`. The bound object (a :class:`Policy`) has the interface of
:class:`~phast.tree.CompiledTree`: ``tick(u, dt) -> Tick``, ``phase_names`` and ``nodes``.

``interface`` names the input interface the operator drives for this controller
(docs/design.md §8):

``"assisted"``
    a 3-axis device; the controller reshapes the input (PHAST trees, shared-control
    baselines). Pushing towards the target moves and pours, pulling back undoes it
    (docs/design.md §5).
``"modal"``
    a 3-axis device with a mode button that switches between translation and rotation
    (:class:`phast.inputs.interfaces.ModalInterface`), producing 6 components: direct
    teleoperation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

from phast.tree import NodeInfo, PhastTree, Tick
from phast.world import World

Interface = Literal["assisted", "modal"]


class ControllerError(ValueError):
    """A controller that cannot be loaded: a missing or invalid tree file, an unknown name."""


class Policy(Protocol):
    """A controller bound to a world; :class:`~phast.tree.CompiledTree` is one.

    ``tree`` is the PHAST tree it runs, if it is one (monitors and reports show its nodes and
    thresholds); ``None`` for other controllers.
    """

    phase_names: list[str]
    nodes: list[NodeInfo]
    tree: PhastTree | None

    def tick(self, u: Sequence[float], dt: float) -> Tick: ...


class Controller(Protocol):
    """A named, picklable controller description (see the module docstring)."""

    @property
    def name(self) -> str: ...

    @property
    def interface(self) -> Interface: ...

    def bind(self, world: World) -> Policy: ...


@dataclass(frozen=True)
class TreeController:
    """A PHAST tree as a controller (``name`` defaults to the tree's name)."""

    tree: PhastTree
    name: str = ""
    interface: Interface = "assisted"

    def __post_init__(self) -> None:
        if not self.name:
            object.__setattr__(self, "name", self.tree.name)

    def bind(self, world: World) -> Policy:
        """The tree compiled against ``world``; raises :class:`ControllerError` naming every
        node whose objects, keypoints or paths the world lacks (:meth:`check`)."""
        self.check(world)
        return self.tree.compile(world)

    def check(self, world: World) -> None:
        """Raises :class:`ControllerError` with a located line (file, line, node) for every
        name of the tree that ``world`` lacks, and every SCAN acting on an object other than
        the controlled one."""
        problems = world_problems(self.tree, world)
        if problems:
            raise ControllerError("\n".join(problems))


def world_problems(tree: PhastTree, world: World) -> list[str]:
    """``FILE:LINE: error [scene] NODE: PROBLEM`` for every node of ``tree`` whose names
    ``world`` lacks (as ``phast check`` reports them)."""
    out = []
    for phase, node, problem in tree.check_world(world):
        where = phase.source or tree.source or "<tree>"
        line = f":{node.line}" if node.line else ""
        out.append(f"{where}{line}: error [scene] {node.name}: {problem}")
    return out
