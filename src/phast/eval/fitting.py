"""A tree written for up to several cups, run in a scene with fewer (docs/design.md §16).

Randomised scenes have one to three cups (``cup_a``, ``cup_b``, ``cup_c``). A tree written for
three — ``InferGoal`` over ``cup_a,cup_b,cup_c``, a ``KeepOut`` per cup and one for the
``obstacle`` — runs in a scene with fewer by a fixed, documented rule, applied when the tree is
bound to the trial's world (:class:`FittedTree`), never by looking at results:

1. an ``objects`` port (``InferGoal``'s ``candidates``) keeps the names the world has;
2. a SCAN with an ``object`` port naming an object the world lacks (a ``KeepOut`` from an
   absent cup or obstacle) is left out;
3. a Condition naming an absent object reads as if the object were infinitely far: one that
   compares with ``gt`` or ``ge`` (far enough from it, ``Clearance ... op="gt"``) holds and is
   left out; any other (``lt``, ``le``: near it) never holds, and its phase is left out; so
   is a phase whose candidate list is left empty;
4. a phase left without a SCAN is left out.

Blackboard entries (``{goal}``) are not names of the world and are kept.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Protocol, TypeVar

from phast.controller import Interface, Policy
from phast.palette.base import Condition, Node, NodeError, Scan
from phast.palette.ports import blackboard_key
from phast.scene.model import Scene
from phast.tree import Phase, PhastTree, TreeError
from phast.world import World, WorldError

N = TypeVar("N", bound=Node)


class Names(Protocol):
    """What fitting asks of a world: whether it has an object of a name (a :class:`World`, or
    the batch engine's layout of one)."""

    def has(self, name: str) -> bool: ...


def _fit_node(node: N, world: Names) -> N | None:
    """``node`` fitted to ``world`` (rules 1-2), ``None`` when it names what is absent."""
    changed = False
    for port in node.PORTS:
        value = node.params.get(port.name)
        if port.kind == "object":
            if blackboard_key(value) is None and not world.has(str(value)):
                return None
        elif port.kind == "objects":
            names = tuple(value or ())
            kept = tuple(n for n in names if world.has(n))
            if not kept:
                return None
            if kept != names:
                changed = True
    if not changed:
        return node
    ports = {p.name: node.params[p.name] for p in node.PORTS}
    for port in node.PORTS:
        if port.kind == "objects":
            ports[port.name] = ",".join(n for n in ports[port.name] if world.has(n))
    return type(node)(node.name, line=node.line, **ports)


def fit_tree(tree: PhastTree, world: Names) -> PhastTree:
    """``tree`` with what ``world`` lacks left out (see the module docstring)."""
    phases: list[Phase] = []
    for phase in tree.phases:
        conditions: list[Condition] = []
        never = False
        for c in phase.conditions:
            fitted = _fit_node(c, world)
            if fitted is not None:
                conditions.append(fitted)
            elif str(c.params.get("op", "")) not in ("gt", "ge"):
                never = True
        if never:
            continue
        scans: list[Scan] = [s for s in (_fit_node(s, world) for s in phase.scans)
                             if s is not None]
        if not scans:
            continue
        phases.append(replace(phase, conditions=conditions, scans=scans))
    return replace(tree, phases=phases)


@dataclass(frozen=True)
class FittedTree:
    """A PHAST tree fitted to each trial's world when it is bound (a controller)."""

    tree: PhastTree
    name: str
    interface: Interface = "assisted"

    def bind(self, world: World) -> Policy:
        return fit_tree(self.tree, world).compile(world)


def fit_problem(tree: PhastTree, scenes: Sequence[tuple[str, Scene]]) -> str | None:
    """Why ``tree`` cannot run in ``scenes``: it does not name every goal a scene may mean (a
    tree written for other scenes), or fitted to a scene it cannot be compiled; else
    ``None``."""
    goals = {g for _, scene in scenes for g in scene.goals}
    named: set[str] = set()
    for phase in tree.phases:
        for node in (*phase.conditions, *phase.scans):
            for port in node.PORTS:
                value = node.params.get(port.name)
                if port.kind == "object" and blackboard_key(value) is None:
                    named.add(str(value))
                elif port.kind == "objects":
                    named.update(str(v) for v in value or ())
    missing = sorted(goals - named)
    if missing:
        return (f"it does not name {', '.join(map(repr, missing))}, a goal of the sweep's "
                "scenes")
    for sid, scene in scenes:
        world = scene.build_world()
        try:
            fit_tree(tree, world).compile(world)
        except (TreeError, NodeError, WorldError, ValueError) as exc:
            return f"it cannot run in scene {sid}: {exc}"
    return None
