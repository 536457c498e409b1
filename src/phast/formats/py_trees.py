"""PHAST trees as py_trees 2.6 trees.

Two ways to get a py_trees tree with PHAST semantics (docs/design.md §3):

Export
    :func:`to_py_trees` turns a :class:`~phast.tree.CompiledTree` into a py_trees tree of the
    same shape: a ``Selector`` root over one ``Sequence`` per phase (both ``memory=False``),
    whose leaves call the compiled Condition and SCAN closures. The SCAN leaves compose the
    pose exactly as :meth:`CompiledTree.tick` does, through a shared :class:`PyTreesBinding`.

Parsing our files with py_trees' own parser
    :func:`py_trees_node_registry` gives one py_trees ``PortsMixin`` behaviour class per
    palette node type, with the palette's ports as py_trees input ports, so that
    ``py_trees.parsers.behaviour_tree_xml.parse_behaviour_tree_xml(file, node_registry=...)``
    builds a runnable tree from a file written by :func:`phast.dump_tree`. That parser knows
    ``Sequence``/``Fallback`` and defaults them to ``memory=True``; for PHAST trees this is the
    same as ``memory=False`` because no leaf ever returns RUNNING, so every composite restarts
    from its first child on every tick. :func:`load_py_trees` does both steps.

Either way the result is a :class:`PyTreesTree`: :meth:`PyTreesTree.tick` runs one tick with
input ``u`` and period ``dt`` and returns the composed pose; :meth:`PyTreesTree.statuses`
gives every node's status in :attr:`CompiledTree.nodes` order (root, then each phase followed
by its Conditions and SCANs), py_trees' ``INVALID`` mapped to ``NOT_TICKED``.
"""

from __future__ import annotations

import functools
import os
import types
from collections.abc import Iterator, Sequence
from typing import Any, ClassVar

import py_trees
from py_trees.common import Status as PtStatus
from py_trees.composites import Selector
from py_trees.composites import Sequence as PtSequence
from py_trees.parsers.behaviour_tree_xml import parse_behaviour_tree_xml
from py_trees.ports import NoDataAvailable, PortInformation, PortsMixin

from phast.bt.status import Status
from phast.geometry import Pose, pose_compose, pose_inverse
from phast.palette.base import (
    Condition,
    ConditionFn,
    Node,
    NodeError,
    Scan,
    ScanFn,
    compile_node,
)
from phast.palette.blackboard import Blackboard
from phast.palette.ports import Port
from phast.palette.registry import PALETTE, Registry
from phast.tree import CompiledTree
from phast.world import World

__all__ = [
    "ConditionBehaviour",
    "PhastPortsBehaviour",
    "PyTreesBinding",
    "PyTreesNodeRegistry",
    "PyTreesTree",
    "ScanBehaviour",
    "load_py_trees",
    "py_trees_node_class",
    "py_trees_node_registry",
    "py_trees_status",
    "to_py_trees",
]

_SUCCESS = PtStatus.SUCCESS
_FAILURE = PtStatus.FAILURE

_STATUS = {
    PtStatus.SUCCESS: int(Status.SUCCESS),
    PtStatus.FAILURE: int(Status.FAILURE),
    PtStatus.RUNNING: int(Status.RUNNING),
    PtStatus.INVALID: int(Status.NOT_TICKED),
}

# Attributes editors add to nodes that are not ports (BT.CPP / Groot2 metadata).
_METADATA_ATTRS = frozenset({"_description", "_uid", "_fullpath"})


def py_trees_status(status: PtStatus) -> int:
    """A py_trees status as a PHAST :class:`~phast.bt.status.Status` int (INVALID → NOT_TICKED)."""
    return _STATUS[status]


class PyTreesBinding:
    """What the py_trees leaves of one tree share during a tick.

    ``world`` is the world the leaves were compiled against; ``u`` and ``dt`` the input and
    period of the current tick; ``pose`` the controlled object's pose as composed so far;
    ``board`` the PHAST blackboard the leaves share. Call :meth:`begin` before each tick: it
    lets the blackboard's watchers see the input (goal inference) and resets ``pose`` to the
    controlled object's current pose, the starting point of the first SCAN of the active phase
    (docs/design.md §3.1).
    """

    __slots__ = ("_obj", "board", "dt", "pose", "u", "world")

    def __init__(self, world: World, u: Sequence[float] = (0.0, 0.0, 0.0), dt: float = 0.01,
                 board: Blackboard | None = None) -> None:
        self.world = world
        self._obj = world.get(world.controlled)
        self.u = u
        self.dt = dt
        self.pose: Pose = self._obj.pose
        self.board = board if board is not None else Blackboard()

    def begin(self, u: Sequence[float] | None = None, dt: float | None = None) -> None:
        if u is not None:
            self.u = u
        if dt is not None:
            self.dt = dt
        for watch in self.board.watchers:
            watch(self.u, self.dt)
        self.pose = self._obj.pose


# --- leaves wrapping compiled closures ------------------------------------------------------


class ConditionBehaviour(py_trees.behaviour.Behaviour):
    """A py_trees leaf running a compiled Condition: SUCCESS when it holds, else FAILURE."""

    def __init__(self, name: str, fn: ConditionFn, node_id: str = "") -> None:
        super().__init__(name)
        self.fn = fn
        self.node_id = node_id

    def update(self) -> PtStatus:
        return _SUCCESS if self.fn() else _FAILURE


class ScanBehaviour(py_trees.behaviour.Behaviour):
    """A py_trees leaf running a compiled SCAN on the binding's pose; always SUCCESS."""

    def __init__(self, name: str, fn: ScanFn, binding: PyTreesBinding, node_id: str = "") -> None:
        super().__init__(name)
        self.fn = fn
        self.binding = binding
        self.node_id = node_id

    def update(self) -> PtStatus:
        b = self.binding
        b.pose = self.fn(b.pose, b.u, b.dt)
        return _SUCCESS


# --- the tree --------------------------------------------------------------------------------


def _preorder(node: py_trees.behaviour.Behaviour) -> Iterator[py_trees.behaviour.Behaviour]:
    yield node
    for child in node.children:
        yield from _preorder(child)


def base_name(node: py_trees.behaviour.Behaviour) -> str:
    """The last dot-separated part of a node's name.

    py_trees' XML parser names a node ``<parent's name>.<its own name>`` (``pour.translate.near_cup``).
    """
    return node.name.rsplit(".", 1)[-1]


def own_name(node: py_trees.behaviour.Behaviour) -> str:
    """A node's name without the prefix py_trees' XML parser adds (its parent's name and a dot)."""
    parent = node.parent
    if parent is not None and node.name.startswith(parent.name + "."):
        return node.name[len(parent.name) + 1:]
    return node.name


class PyTreesTree:
    """A py_trees tree with PHAST semantics, and the binding its leaves share.

    ``root`` is a plain py_trees behaviour: it can be ticked, displayed or put in a
    ``py_trees.trees.BehaviourTree`` like any other. :meth:`tick` adds what a PHAST tick
    needs around ``root.tick_once()``. ``prefixed``: the node names carry their parents'
    names, as py_trees' XML parser makes them (``pour.translate.near_cup``).
    """

    def __init__(self, root: py_trees.behaviour.Behaviour, binding: PyTreesBinding, *,
                 prefixed: bool = False) -> None:
        self.root = root
        self.binding = binding
        self.prefixed = prefixed
        self.nodes = list(_preorder(root))
        self.phases = list(root.children)
        world = binding.world
        self._grasp_inv = pose_inverse(world.grasp_offset) if world.grasped is not None else None

    def tick(self, u: Sequence[float] | None = None, dt: float | None = None) -> Pose:
        """One tick; returns the controlled object's commanded pose (the current one on hold).

        Before ticking, the whole tree is interrupted (every node back to ``INVALID``), so that
        afterwards a node's status is ``INVALID`` exactly when this tick skipped it. py_trees
        itself leaves nodes that a tick did not reach with the status of their last tick.
        """
        self.root.stop(PtStatus.INVALID)
        self.binding.begin(u, dt)
        self.root.tick_once()
        return self.binding.pose

    @property
    def pose(self) -> Pose:
        """The pose the SCANs composed on the last tick (the controlled object's pose on hold)."""
        return self.binding.pose

    @property
    def command(self) -> Pose:
        """The end-effector pose for :attr:`pose` (through the grasp offset, docs/design.md §3.5)."""
        gi = self._grasp_inv
        return self.binding.pose if gi is None else pose_compose(self.binding.pose, gi)

    @property
    def active(self) -> int:
        """Index of the phase that succeeded on the last tick, ``-1`` when none did (hold)."""
        for k, phase in enumerate(self.phases):
            if phase.status == _SUCCESS:
                return k
        return -1

    def statuses(self) -> list[int]:
        """Every node's status as a PHAST status int, in :attr:`CompiledTree.nodes` order."""
        return [_STATUS[n.status] for n in self.nodes]

    def names(self) -> list[str]:
        """Node names in :attr:`CompiledTree.nodes` order (without the parser's prefixes)."""
        if not self.prefixed:
            return [n.name for n in self.nodes]
        return [own_name(n) for n in self.nodes]

    def leaf_ids(self) -> list[list[str]]:
        """Per phase, the palette ID of each leaf (``Distance``, ``RotateAbout`` …)."""
        return [[getattr(leaf, "node_id", type(leaf).__name__) for leaf in phase.children]
                for phase in self.phases]


def to_py_trees(
    compiled: CompiledTree,
    u: Sequence[float] = (0.0, 0.0, 0.0),
    dt: float = 0.01,
) -> PyTreesTree:
    """``compiled`` as a py_trees tree whose leaves call the same compiled closures.

    ``u`` and ``dt`` are the input and period used when :meth:`PyTreesTree.tick` is called
    without them (or when ``root`` is ticked directly after ``binding.begin()``).
    """
    binding = PyTreesBinding(compiled.world, u, dt, compiled.board)
    src = compiled.tree
    phases = []
    for k, base, conds, scans in compiled._phases:
        leaves: list[py_trees.behaviour.Behaviour] = []
        for j, cond in enumerate(conds):
            node_id = src.phases[k].conditions[j].ID if src is not None else ""
            leaves.append(ConditionBehaviour(compiled.nodes[base + 1 + j].name, cond, node_id))
        for j, scan in enumerate(scans):
            node_id = src.phases[k].scans[j].ID if src is not None else ""
            name = compiled.nodes[base + 1 + len(conds) + j].name
            leaves.append(ScanBehaviour(name, scan, binding, node_id))
        phases.append(PtSequence(compiled.nodes[base].name, memory=False, children=leaves))
    root = Selector(compiled.nodes[0].name, memory=False, children=phases)
    return PyTreesTree(root, binding)


# --- palette nodes as py_trees PortsMixin behaviours (for py_trees' XML parser) ---------------


def _port_information(port: Port) -> PortInformation:
    data_type: type = {"float": float, "int": int}.get(port.kind, str)
    extra = [x for x in (port.unit, port.range_text()) if x]
    description = port.description + (f" ({'; '.join(extra)})" if extra else "")
    if port.required:
        return PortInformation(data_type=data_type, required=True, description=description)
    return PortInformation(data_type=data_type, required=False, description=description,
                           default_value=data_type(port.default))


class PhastPortsBehaviour(PortsMixin, py_trees.behaviour.Behaviour):
    """Base of the py_trees behaviours made from palette node types.

    The parser constructs it with the node's (prefixed) name and passes the XML attributes as
    port values; :meth:`setup_ports` then builds the palette node from them (checked exactly
    like PHAST's own reader checks them) and compiles it against the binding's world. When a
    port is wired to a blackboard key that has no value yet, building waits for the first tick.
    Port values are read once.
    """

    NODE: ClassVar[type[Condition] | type[Scan]]

    def __init__(self, name: str, binding: PyTreesBinding, behaviour_class_name: str | None = None,
                 **attributes: str) -> None:
        unknown = sorted(set(attributes) - _METADATA_ATTRS)
        if unknown:
            raise NodeError(f"{self.NODE.ID} has no port {', '.join(map(repr, unknown))}")
        super().__init__(name=name, behaviour_class_name=behaviour_class_name)
        self.binding = binding
        self.node_id = self.NODE.ID
        self.node: Condition | Scan | None = None
        self._fn: Any = None
        self._scan = issubclass(self.NODE, Scan)

    def setup_ports(self, port_remappings: dict | None = None, subtree_namespace: str = "/",
                    logger: Any = None) -> None:
        super().setup_ports(port_remappings, subtree_namespace, logger)
        try:
            self.bind()
        except NoDataAvailable:
            self._fn = None

    def bind(self) -> None:
        """Build the palette node from the port values and compile it against the world."""
        values = {port: self.get_input(port) for port in self.input_ports()}
        self.node = self.NODE(base_name(self), **values)
        self._fn = compile_node(self.node, self.binding.world, self.binding.board)

    def update(self) -> PtStatus:
        if self._fn is None:
            self.bind()
        if self._scan:
            b = self.binding
            b.pose = self._fn(b.pose, b.u, b.dt)
            return _SUCCESS
        return _SUCCESS if self._fn() else _FAILURE


def py_trees_node_class(node_type: type[Node]) -> type[PhastPortsBehaviour]:
    """The py_trees ``PortsMixin`` behaviour class for a palette node type (made once).

    Its ``INPUT_PORTS`` are the node type's ports (``float`` ports as ``float``, the others as
    ``str``, with the palette's defaults). It is not added to py_trees' global registry.
    """
    cls = _CLASSES.get(node_type)
    if cls is None:
        cls = _CLASSES[node_type] = _make_node_class(node_type)
    return cls


_CLASSES: dict[type[Node], type[PhastPortsBehaviour]] = {}


def _make_node_class(node_type: type[Node]) -> type[PhastPortsBehaviour]:
    ns = {
        "NODE": node_type,
        "INPUT_PORTS": {p.name: _port_information(p) for p in node_type.PORTS},
        "OUTPUT_PORTS": {},
        "__doc__": node_type.__doc__,
        "__module__": __name__,
    }
    return types.new_class(node_type.ID, (PhastPortsBehaviour,), {"register": False},
                           lambda body: body.update(ns))


class PyTreesNodeRegistry(dict[str, Any]):
    """A ``node_registry`` for py_trees' XML parser: palette ID → behaviour constructor.

    ``binding`` is what every leaf the parser builds from it shares: pass it to
    :class:`PyTreesTree` together with the parsed root.
    """

    binding: PyTreesBinding

    def tree(self, root: py_trees.behaviour.Behaviour) -> PyTreesTree:
        return PyTreesTree(root, self.binding, prefixed=True)


def py_trees_node_registry(
    world: World,
    binding: PyTreesBinding | None = None,
    *,
    registry: Registry = PALETTE,
) -> PyTreesNodeRegistry:
    """py_trees behaviour constructors for every node type of ``registry``, bound to ``world``.

    Pass the result as ``node_registry`` to
    ``py_trees.parsers.behaviour_tree_xml.parse_behaviour_tree_xml``.
    """
    if binding is None:
        binding = PyTreesBinding(world)
    elif binding.world is not world:
        raise ValueError("the binding belongs to another world")
    out = PyTreesNodeRegistry()
    out.binding = binding
    for node_type in registry:
        out[node_type.ID] = functools.partial(py_trees_node_class(node_type), binding=binding)
    return out


def load_py_trees(
    path: str | os.PathLike[str],
    world: World,
    *,
    registry: Registry = PALETTE,
) -> PyTreesTree:
    """Parse a BT.CPP v4 tree file with py_trees' own XML parser, using the palette's nodes."""
    node_registry = py_trees_node_registry(world, registry=registry)
    root = parse_behaviour_tree_xml(os.fspath(path), node_registry=node_registry)
    return node_registry.tree(root)
