"""PHAST trees: a Fallback root over phases, each a Sequence of Conditions then SCANs.

Tick semantics (docs/design.md §3, contract):

1. Every tick re-evaluates from the first phase (reactive, memoryless). The **active phase**
   is the first whose Conditions all hold; its SCANs run in order and compose, each receiving
   the pose the previous one produced, starting from the controlled object's current pose.
   Exactly one pose command results per tick.
2. Conditions return SUCCESS/FAILURE, SCANs SUCCESS. Every tick records every node's status,
   ``NOT_TICKED`` for skipped nodes: :attr:`Tick.statuses`, indexed like
   :attr:`CompiledTree.nodes` (root, then each phase followed by its Conditions and SCANs).
3. No active phase (root FAILURE): the command is **hold** (the current pose) and
   :attr:`Tick.active` is ``-1``. A phase without Conditions is always active.

:class:`PhastTree` is the structure (what a file describes); :meth:`PhastTree.compile` binds it
to a :class:`~phast.world.World` and returns a :class:`CompiledTree` whose :meth:`tick` runs
flat closures: no strings, no logging, one list and one result tuple allocated per tick.

A compiled tree owns a :class:`~phast.palette.blackboard.Blackboard` (:attr:`CompiledTree.board`):
``InferGoal`` writes its entries, object ports ``{key}`` read them. Before the phases are
evaluated, every watcher the nodes registered on it sees the tick's input (goal inference
integrates the whole input history, whichever phase is active).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from phast.bt.nodes import ActionLeaf, ConditionLeaf, Fallback
from phast.bt.nodes import Sequence as BTSequence
from phast.bt.status import Status
from phast.geometry import Pose, pose_inverse
from phast.palette.base import Condition, ConditionFn, Node, Scan, ScanFn, compile_node
from phast.palette.blackboard import Blackboard
from phast.world import World

_new = tuple.__new__
_S = int(Status.SUCCESS)
_F = int(Status.FAILURE)
_N = int(Status.NOT_TICKED)


def _is_identity(p: Pose) -> bool:
    return tuple(p.position) == (0.0, 0.0, 0.0) and tuple(p.quat) == (1.0, 0.0, 0.0, 0.0)


class TreeError(ValueError):
    """A tree that breaks a structural rule of docs/design.md §4 (built in Python, not from a file)."""


@dataclass
class Phase:
    """One activity phase: Conditions (all must hold) then SCANs (composed in order)."""

    name: str
    conditions: list[Condition] = field(default_factory=list)
    scans: list[Scan] = field(default_factory=list)
    line: int = 0
    source: str = ""


@dataclass
class PhastTree:
    """A PHAST tree: named phases in priority order under a Fallback root.

    ``document`` is the file a tree was read from, kept whole by the reader
    (:mod:`phast.formats.btcpp`) so that writing the tree back keeps the file's SubTrees,
    includes, descriptions and comments; ``None`` for a tree built in Python.
    """

    name: str
    phases: list[Phase]
    root_name: str = ""
    source: str = ""
    line: int = 0
    document: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise TreeError("; ".join(problems))
        if not self.root_name:
            self.root_name = self.name

    def problems(self) -> list[str]:
        out = []
        seen: set[str] = set()
        for phase in self.phases:
            if not phase.scans:
                out.append(f"phase {phase.name!r} has no SCAN")
            if phase.name in seen:
                out.append(f"phase name {phase.name!r} is used twice")
            seen.add(phase.name)
        if not self.phases:
            out.append("a tree needs at least one phase")
        return out

    def phase(self, name: str) -> Phase:
        for phase in self.phases:
            if phase.name == name:
                return phase
        raise KeyError(name)

    def node_names(self) -> list[str]:
        """Names in trace order: root, then each phase and its Conditions and SCANs."""
        names = [self.root_name]
        for phase in self.phases:
            names.append(phase.name)
            names.extend(c.name for c in phase.conditions)
            names.extend(s.name for s in phase.scans)
        return names

    def check_world(self, world: World) -> list[tuple[Phase, Node, str]]:
        """Every node whose names the world lacks, with the problem."""
        out: list[tuple[Phase, Node, str]] = []
        for phase in self.phases:
            for node in [*phase.conditions, *phase.scans]:
                for problem in node.check_world(world):
                    out.append((phase, node, problem))
                obj = str(node.params.get("object", ""))
                if isinstance(node, Scan) and world.has(obj) and obj != world.controlled:
                    out.append((phase, node, (
                        f"acts on {obj!r}, but the controlled object is {world.controlled!r}"
                    )))
        return out

    def compile(self, world: World) -> CompiledTree:
        """Bind to ``world``: resolve names and turn every node into a closure (with a fresh
        blackboard, which the compiled tree owns)."""
        board = Blackboard()
        phases = [
            (
                phase.name,
                [compile_node(c, world, board) for c in phase.conditions],
                [compile_node(s, world, board) for s in phase.scans],
            )
            for phase in self.phases
        ]
        return CompiledTree(phases, world, root_name=self.root_name, tree=self, board=board)


class Tick(NamedTuple):
    """What one tick produced.

    ``active``: index of the active phase, ``-1`` when none was (hold). ``pose``: the
    controlled object's commanded pose. ``command``: the end-effector pose to send.
    ``statuses``: every node's :class:`Status` as an int, in :attr:`CompiledTree.nodes` order.
    """

    active: int
    pose: Pose
    command: Pose
    statuses: list[int]

    @property
    def held(self) -> bool:
        return self.active < 0


class NodeInfo(NamedTuple):
    slot: int  # position in Tick.statuses
    name: str
    kind: str  # "root", "phase", "condition", "scan"
    phase: int  # phase index, -1 for the root


class CompiledTree:
    """A PHAST tree bound to a world, ready to tick.

    Built by :meth:`PhastTree.compile`, or directly from ``(name, conditions, scans)`` triples
    of plain callables (``() -> bool`` and ``(pose, u, dt) -> pose``). Names and the grasp
    offset are resolved at compile time: compile again after the world's grasp changes.
    """

    __slots__ = (
        "_grasp_inv",
        "_obj",
        "_phases",
        "_template",
        "_watchers",
        "board",
        "nodes",
        "phase_names",
        "tree",
        "world",
    )

    def __init__(
        self,
        phases: Sequence[tuple[str, Sequence[ConditionFn], Sequence[ScanFn]]],
        world: World,
        *,
        root_name: str = "root",
        tree: PhastTree | None = None,
        board: Blackboard | None = None,
    ) -> None:
        self.world = world
        self.tree = tree
        self.board = board if board is not None else Blackboard()
        self._watchers = tuple(self.board.watchers)
        nodes = [NodeInfo(0, root_name, "root", -1)]
        compiled = []
        for k, (name, conds, scans) in enumerate(phases):
            base = len(nodes)
            nodes.append(NodeInfo(base, name, "phase", k))
            src = tree.phases[k] if tree is not None else None
            for j, _ in enumerate(conds):
                cname = src.conditions[j].name if src else f"{name}.c{j}"
                nodes.append(NodeInfo(len(nodes), cname, "condition", k))
            for j, _ in enumerate(scans):
                sname = src.scans[j].name if src else f"{name}.s{j}"
                nodes.append(NodeInfo(len(nodes), sname, "scan", k))
            compiled.append((k, base, tuple(conds), tuple(scans)))
        self._phases = tuple(compiled)
        self._template = [_N] * len(nodes)
        self.nodes = nodes
        self.phase_names = [name for name, _, _ in phases]
        self._obj = world.get(world.controlled)
        # None when the command is the pose itself (nothing grasped, or an identity grasp).
        gi = pose_inverse(world.grasp_offset) if world.grasped is not None else None
        self._grasp_inv = None if gi is None or _is_identity(gi) else gi

    def tick(self, u: Sequence[float], dt: float) -> Tick:
        """One tick with input ``u`` (3 or 6 components) and period ``dt`` seconds."""
        st = self._template.copy()
        if self._watchers:
            for watch in self._watchers:
                watch(u, dt)
        pose = self._obj.pose
        for k, base, conds, scans in self._phases:
            i = base
            for cond in conds:
                i += 1
                if not cond():
                    st[i] = _F
                    break
                st[i] = _S
            else:
                st[0] = _S
                st[base] = _S
                for scan in scans:
                    i += 1
                    pose = scan(pose, u, dt)
                    st[i] = _S
                cmd = pose if self._grasp_inv is None else self._command(pose)
                return _new(Tick, (k, pose, cmd, st))
            st[base] = _F
        st[0] = _F
        cmd = pose if self._grasp_inv is None else self._command(pose)
        return _new(Tick, (-1, pose, cmd, st))

    def _command(self, pose: Pose) -> Pose:
        """The end-effector pose ``pose ∘ grasp⁻¹``: :func:`phast.geometry.pose_compose` written out."""
        gi = self._grasp_inv
        if gi is None:
            return pose
        (vx, vy, vz), (bw, bx, by, bz) = gi
        (px, py, pz), (w, x, y, z) = pose
        tx = 2.0 * (y * vz - z * vy)
        ty = 2.0 * (z * vx - x * vz)
        tz = 2.0 * (x * vy - y * vx)
        return _new(Pose, ((
            px + (vx + w * tx + (y * tz - z * ty)),
            py + (vy + w * ty + (z * tx - x * tz)),
            pz + (vz + w * tz + (x * ty - y * tx)),
        ), (
            w * bw - x * bx - y * by - z * bz,
            w * bx + x * bw + y * bz - z * by,
            w * by - x * bz + y * bw + z * bx,
            w * bz + x * by - y * bx + z * bw,
        )))

    def phase_name(self, active: int) -> str | None:
        return None if active < 0 else self.phase_names[active]

    def to_reference(self, u: Sequence[float], dt: float) -> tuple[Fallback, Callable[[], Pose]]:
        """The same tree in the reference engine :mod:`phast.bt` (for differential tests).

        Returns the root and a function giving the pose the SCANs composed on the last tick.
        Each tick starts from the controlled object's current pose, like :meth:`tick`.
        """
        obj = self._obj
        state = {"pose": obj.pose}
        children = []
        for _, base, conds, scans in self._phases:
            leaves: list[ConditionLeaf | ActionLeaf] = [
                ConditionLeaf(self.nodes[base + 1 + j].name, c) for j, c in enumerate(conds)
            ]
            for j, scan in enumerate(scans):
                def run(scan: ScanFn = scan, first: bool = j == 0) -> None:
                    start = obj.pose if first else state["pose"]
                    state["pose"] = scan(start, u, dt)
                leaves.append(ActionLeaf(self.nodes[base + 1 + len(conds) + j].name, run))
            children.append(BTSequence(self.nodes[base].name, leaves))
        root = Fallback(self.nodes[0].name, children)

        def pose() -> Pose:
            return state["pose"] if root.status is Status.SUCCESS else obj.pose

        return root, pose
