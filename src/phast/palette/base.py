"""Node families: :class:`Condition` (phase activation) and :class:`Scan` (Shared Control Action).

Every node type declares ``ID``, a docstring, and ``PORTS`` (a tuple of :class:`Port`) once.
Instances hold the parsed port values. Before ticking, a node is **compiled** against a
:class:`~phast.world.World` and the tree's :class:`~phast.palette.blackboard.Blackboard`:
names are resolved to objects, keypoints, paths and blackboard entries, and the node becomes a
plain closure. Compiled closures are what the tick runs; they format no strings and allocate
only the poses they return. ``compile(world, board=None)``: without a board a node gets one
of its own; a user's node may take the world alone (``compile(self, world)``) and is then
compiled so, as long as none of its ports names a blackboard entry.

Conditions
    ``compile(world) -> () -> bool``. A Condition returns SUCCESS when its test holds.

SCANs (paper Eq. 1, ``s_{t+1} = f(u, s_t)``)
    ``compile(world) -> (pose, u, dt) -> pose``. ``pose`` is the controlled object's pose as
    composed so far this tick (the current pose for the first SCAN of a phase), ``u`` the user
    input (3 or 6 components in [-1, 1], world frame: linear then angular), ``dt`` the tick
    period in seconds. A SCAN always returns SUCCESS; its step is proportional to ``dt``.

A node whose arithmetic is a function marked :func:`phast.arith.jitable` runs on the batch
engine too (docs/design.md §17): a SCAN declares ``STEP``, a threshold Condition ``MEASURE``,
and both say which numbers of their ports the function takes (:meth:`Node.arith_args`); they
need no ``compile`` of their own. The functions:

``STEP(pose, u, dims, dt, args, objects) -> pose``
    ``pose`` ``((x, y, z), (w, x, y, z))``, ``u`` the input's ``dims`` components, ``args``
    the numbers, ``objects[k]`` the pose ``(x, y, z, w, x, y, z)`` of the ``k``-th object its
    ports name besides ``object`` (in port order; a blackboard entry read at tick time —
    while one is empty the pose stays as it is);
``MEASURE(args, objects) -> float``
    ``objects[k]`` the ``k``-th object its ports name (every object port, in order); the
    value is compared with ``op`` and ``value`` (NaN while an entry is empty: the condition
    fails).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any, ClassVar

from phast.geometry import Pose
from phast.palette.blackboard import Blackboard
from phast.palette.ports import Port, PortValueError, blackboard_key, value_text
from phast.world import World, WorldError

ConditionFn = Callable[[], bool]
ScanFn = Callable[[Pose, Sequence[float], float], Pose]


def _guess(name: str, names: Sequence[str]) -> str:
    """``", did you mean 'cup'?"`` for the closest of ``names`` to a misspelt ``name``."""
    import difflib

    close = difflib.get_close_matches(str(name), [str(n) for n in names], n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


class NodeError(ValueError):
    """A node built with wrong ports, or compiled against a world that lacks what it names."""


class Node:
    """Base of every palette node type."""

    ID: ClassVar[str] = ""
    KIND: ClassVar[str] = ""
    PORTS: ClassVar[tuple[Port, ...]] = ()
    MAX_ARGS: ClassVar[int] = 16
    """Numbers a node of your own may hand its arithmetic at most (:meth:`arith_args`)."""

    __slots__ = ("line", "name", "params")

    def __init__(self, name: str | None = None, *, line: int = 0, **ports: Any) -> None:
        self.name = name or self.ID
        self.line = line
        self.params: dict[str, Any] = {}
        declared = {p.name: p for p in self.PORTS}
        unknown = sorted(set(ports) - set(declared))
        if unknown:
            raise NodeError(f"{self.ID} has no port {', '.join(map(repr, unknown))}")
        for port in self.PORTS:
            if port.name in ports:
                raw = ports[port.name]
                try:
                    value = port.parse(raw) if isinstance(raw, str) else self._coerce(port, raw)
                except PortValueError as exc:
                    raise NodeError(str(exc)) from None
                self.params[port.name] = value
            elif port.required:
                raise NodeError(f"{self.ID} needs port {port.name!r}: {port.description}")
            else:
                self.params[port.name] = port.default
        self._check_ports()

    def _check_ports(self) -> None:
        """A node type's own checks of its port values together (raise :class:`NodeError`)."""

    @staticmethod
    def _coerce(port: Port, value: Any) -> Any:
        if port.kind in ("float", "int"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise PortValueError(f"port {port.name!r} must be a number, got {value!r}")
            if isinstance(value, int) and value.bit_length() > 63:
                raise PortValueError(f"port {port.name!r} is an integer of {value.bit_length()} "
                                     f"bits, outside the allowed range {port.range_text()}")
            return port.check_range(float(value) if port.kind == "float" else int(value))
        return port.parse(str(value))

    @classmethod
    def port(cls, name: str) -> Port:
        for p in cls.PORTS:
            if p.name == name:
                return p
        raise KeyError(name)

    def objects(self) -> list[str]:
        """Object names this node reads (``{key}`` for a blackboard entry), in port order."""
        return [self.params[p.name] for p in self.PORTS if p.kind == "object"]

    def paths(self) -> list[str]:
        """The scene paths this node follows or measures."""
        return [str(self.params[p.name]) for p in self.PORTS if p.kind == "path"]

    def reads(self) -> list[str]:
        """The blackboard keys this node's object ports read."""
        keys = (blackboard_key(self.params[p.name]) for p in self.PORTS if p.kind == "object")
        return [k for k in keys if k is not None]

    def writes(self) -> list[str]:
        """The blackboard keys this node writes (its output ports)."""
        keys = (blackboard_key(self.params[p.name]) for p in self.PORTS if p.output)
        return [k for k in keys if k is not None]

    def arith_args(self) -> tuple[float, ...]:
        """The numbers of a node of your own's arithmetic (``STEP``, ``MEASURE``): by default
        its float and int ports, in port order."""
        return tuple(float(self.params[p.name]) for p in self.PORTS
                     if p.kind in ("float", "int") and not p.output)

    def arith_objects(self) -> list[str]:
        """The objects (names or ``{key}``) whose poses its arithmetic is given."""
        return [str(self.params[p.name]) for p in self.PORTS if p.kind == "object"
                and not (self.KIND == "Action" and p.name == "object")]

    def check_world(self, world: World) -> list[str]:
        """Problems compiling this node against ``world`` would hit (empty when fine)."""
        problems = []
        for p in self.PORTS:
            value = self.params[p.name]
            if p.kind == "object" and blackboard_key(value) is None and not world.has(value):
                problems.append(
                    f"port {p.name!r} names object {value!r}, which the scene does not have"
                    f"{_guess(value, world.names())} (objects: {', '.join(world.names())})"
                )
            if p.kind == "objects":
                missing = [v for v in value if not world.has(v)]
                if missing:
                    guesses = "".join(_guess(v, world.names()) for v in missing[:1])
                    problems.append(
                        f"port {p.name!r} names {', '.join(map(repr, missing))}, which the scene "
                        f"does not have{guesses} (objects: {', '.join(world.names())})")
            if p.kind == "path" and value not in world.paths:
                problems.append(
                    f"port {p.name!r} names path {value!r}, which the scene does not have"
                    f"{_guess(value, list(world.paths))} (paths: {', '.join(world.paths) or 'none'})"
                )
            if p.kind == "keypoint":
                owner = self.params[p.keypoint_of]
                if world.has(owner) and value not in world.get(owner).keypoints:
                    kps = ", ".join(sorted(world.get(owner).keypoints)) or "none"
                    problems.append(
                        f"port {p.name!r} names keypoint {value!r}, which {owner!r} does not have"
                        f"{_guess(value, list(world.get(owner).keypoints))} (keypoints: {kps})"
                    )
        return problems

    def _require_world(self, world: World) -> None:
        problems = self.check_world(world)
        if problems:
            raise NodeError(f"{self.ID} {self.name!r}: " + "; ".join(problems))

    def ports_text(self) -> dict[str, str]:
        """Port values as they would be written to a file."""
        return {p.name: value_text(self.params[p.name]) for p in self.PORTS}

    def describe(self) -> str:
        """One line for people: ``ProjectToLine(object=bottle, target=cup, speed=0.1 m/s)``."""
        parts = []
        for p in self.PORTS:
            text = value_text(self.params[p.name])
            parts.append(f"{p.name}={text}" + (f" {p.unit}" if p.unit else ""))
        return f"{self.ID}({', '.join(parts)})"

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{self.ID}(name={self.name!r}, {args})"


class Condition(Node):
    """Phase activation test: SUCCESS when the test on the world holds, else FAILURE."""

    KIND = "Condition"

    def compile(self, world: World, board: Blackboard | None = None) -> ConditionFn:
        raise NotImplementedError


@lru_cache(maxsize=256)
def _takes_board(fn: Callable[..., Any]) -> bool:
    try:
        return len(inspect.signature(fn).parameters) >= 3
    except (TypeError, ValueError):
        return True


def takes_board(node: Node, method: str = "compile") -> bool:
    """Whether ``node``'s ``method`` (``compile`` or ``measure``) takes the blackboard."""
    return _takes_board(getattr(type(node), method))


def compile_node(node: Node, world: World, board: Blackboard) -> Any:
    """``node`` compiled against ``world`` and ``board`` (the world alone for a node whose
    ``compile`` takes no board; a :class:`NodeError` if such a node reads a board entry)."""
    if takes_board(node):
        return node.compile(world, board)  # type: ignore[attr-defined]
    if node.reads() or node.writes():
        raise NodeError(f"{node.ID} {node.name!r} reads or writes a blackboard entry, but its "
                        "compile(world) takes no blackboard: name an object instead")
    return node.compile(world)  # type: ignore[attr-defined]


OPS: dict[str, str] = {"lt": "<", "le": "≤", "gt": ">", "ge": "≥"}
OP_PORT = Port("op", "enum", "comparison of the feature with value", choices=tuple(OPS))


def compare_fn(measure: Callable[[], float], op: str, value: float) -> ConditionFn:
    """``() -> measure() <op> value`` as a single closure (no operator lookup per call)."""
    if op == "lt":
        return lambda: measure() < value
    if op == "le":
        return lambda: measure() <= value
    if op == "gt":
        return lambda: measure() > value
    if op == "ge":
        return lambda: measure() >= value
    raise NodeError(f"unknown comparison {op!r}; expected one of {', '.join(OPS)}")


class ThresholdCondition(Condition):
    """A Condition comparing one scalar feature of the world with a threshold.

    Subclasses declare the feature (``FEATURE``, its ``UNIT`` and the ``DOMAIN`` it ranges
    over) and implement :meth:`measure`. The static analysis reasons about these exactly: each
    one is an interval of its feature. The ports ``op`` and ``value`` are the comparison.
    """

    FEATURE: ClassVar[str] = ""
    UNIT: ClassVar[str] = ""
    DOMAIN: ClassVar[tuple[float, float]] = (-math.inf, math.inf)

    def feature_key(self) -> str:
        """Identifies the feature instance, e.g. ``distance(bottle,cup)``."""
        return f"{self.FEATURE}({','.join(self.objects())})"

    POSE_FEATURE: ClassVar[bool] = True
    """Whether the feature is a function of where the objects are (distance, tilt); ``False``
    for features of the tree's own state (goal inference's confidence), which the analysis
    samples over their whole domain."""

    MEASURE: ClassVar[Callable[..., float] | None] = None
    """A node of your own's arithmetic (see the module docstring); ``None`` for nodes that
    implement :meth:`measure`."""

    def measure(self, world: World, board: Blackboard | None = None) -> Callable[[], float]:
        """A closure returning the feature's current value, in ``UNIT`` (by default, for a
        node with ``MEASURE``: that function on the node's numbers and objects)."""
        fn = type(self).MEASURE
        if fn is None:
            raise NotImplementedError
        args = self.arith_args()
        entries = _entries(self, world, board)

        def measured() -> float:
            objects = _poses(entries)
            return _NAN if objects is None else fn(args, objects)

        return measured

    def measure_with(self, world: World, board: Blackboard | None) -> Callable[[], float]:
        """:meth:`measure` with the board when it takes one (a user's may not)."""
        if board is not None and takes_board(self, "measure"):
            return self.measure(world, board)
        if self.reads():
            raise NodeError(f"{self.ID} {self.name!r} reads a blackboard entry, but its "
                            "measure(world) takes no blackboard")
        return self.measure(world)

    def arith_args(self) -> tuple[float, ...]:
        """The numbers of its ports but the threshold ``value``, in port order."""
        return tuple(float(self.params[p.name]) for p in self.PORTS
                     if p.kind in ("float", "int") and not p.output and p.name != "value")

    @property
    def op(self) -> str:
        return str(self.params["op"])

    @property
    def value(self) -> float:
        return float(self.params["value"])

    def compile(self, world: World, board: Blackboard | None = None) -> ConditionFn:
        self._require_world(world)
        return compare_fn(self.measure_with(world, board if board is not None else Blackboard()),
                          self.op, self.value)

    def describe(self) -> str:
        unit = f" {self.UNIT}" if self.UNIT else ""
        return f"{self.ID}({', '.join(self.objects())}) {OPS[self.op]} {self.value:g}{unit}"

    def holds(self, x: float) -> bool:
        """Whether a feature value ``x`` satisfies the comparison."""
        return bool(compare_fn(lambda: x, self.op, self.value)())

    def explain(self, world: World, board: Blackboard | None = None) -> str:
        """``distance 0.34 m ≤ 0.50 ✓`` — the value against the threshold, for monitors."""
        x = self.measure_with(world, board)()
        mark = "✓" if self.holds(x) else "✗"
        unit = f" {self.UNIT}" if self.UNIT else ""
        return f"{self.FEATURE} {x:.2f}{unit} {OPS[self.op]} {self.value:.2f} {mark}"


class Scan(Node):
    """Shared Control Action Node: maps input and the composed pose to the next pose.

    Subclasses implement :meth:`compile`. The returned step must be finite for finite input
    and must not move the object when the input is zero.
    """

    KIND = "Action"
    FILTER: ClassVar[bool] = False
    """A filter changes the pose composed before it in the phase (``KeepOut``); placed first
    it has nothing to change."""

    def _check_ports(self) -> None:
        if blackboard_key(self.params.get("object")) is not None:
            raise NodeError(f"{self.ID}: port 'object' is the controlled object and cannot be a "
                            "blackboard entry (only targets and other objects can)")

    STEP: ClassVar[Callable[..., Any] | None] = None
    """A node of your own's arithmetic (see the module docstring); ``None`` for nodes that
    implement :meth:`compile`."""

    def compile(self, world: World, board: Blackboard | None = None) -> ScanFn:
        """The step (by default, for a node with ``STEP``: that function on the node's
        numbers and objects)."""
        fn = type(self).STEP
        if fn is None:
            raise NotImplementedError
        self._object(world)
        args = self.arith_args()
        entries = _entries(self, world, board)

        def step(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            objects = _poses(entries)
            if objects is None:
                return pose
            moved = fn(pose, u, len(u), dt, args, objects)
            return moved if moved is pose else _NEW(Pose, moved)

        return step

    def _object(self, world: World) -> str:
        obj = str(self.params["object"])
        if blackboard_key(obj) is not None:
            raise NodeError(f"{self.ID} {self.name!r}: port 'object' is the controlled object "
                            "and cannot be a blackboard entry")
        self._require_world(world)
        if obj != world.controlled:
            raise NodeError(
                f"{self.ID} {self.name!r} acts on {obj!r}, but the controlled object is "
                f"{world.controlled!r} (the grasped object, else 'ee')"
            )
        return obj


_NEW = tuple.__new__
_NAN = math.nan


def _entries(node: Node, world: World, board: Blackboard | None) -> list[Any]:
    from phast.palette.blackboard import object_entry

    node._require_world(world)
    board = board if board is not None else Blackboard()
    return [object_entry(world, board, name) for name in node.arith_objects()]


def _poses(entries: Sequence[Any]) -> list[list[float]] | None:
    """The entries' objects' poses as 7 numbers each, ``None`` when one is empty."""
    out = []
    for e in entries:
        o = e.value
        if o is None:
            return None
        (x, y, z), (w, qx, qy, qz) = o.pose
        out.append([x, y, z, w, qx, qy, qz])
    return out


def world_object_or_error(world: World, name: str) -> Any:
    try:
        return world.get(name)
    except WorldError as exc:
        raise NodeError(str(exc)) from None

