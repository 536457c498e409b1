"""Controllers as programs for the batch kernels: a tree's or a machine's structure as arrays.

:func:`compile_controller` turns a controller into a :class:`Program` for a world
:class:`Layout` (object and keypoint names → indices). Nodes become rows of tables —
conditions ``(kind, objects, op, value)``, SCANs ``(kind, objects, keypoint, numbers)``,
goal inferences ``(output entry, candidates)`` — and the structure becomes *groups* owning
ranges of those rows: a PHAST tree's phases (conditions, then SCANs), or a state machine's
states (SCANs, and the transitions leaving it with their guards). Object ports that name a
blackboard entry (``{goal}``) become entries of the trial's blackboard. What a node needs of
each trial's world (the pair models of its clearances, its paths) is the program's
:class:`Needs`, filled in per trial (:mod:`phast.eval.batch.nodes`). The kernel
(:mod:`phast.kernels.policy`) interprets the tables, so any tree or machine made of the
built-in palette nodes runs without compiling new code.

The shared-autonomy baselines ``blend`` and ``auto`` (:mod:`phast.baselines.blend`) become
their Direct tree with the mode :data:`~phast.kernels.assist.BLEND` or
:data:`~phast.kernels.assist.AUTO` and an :class:`Assist`: what each trial's world gives them
(the candidate goals, their obstacles) is filled in per trial
(:mod:`phast.eval.batch.assist`).

What the kernels cannot run raises :class:`BatchUnsupported` with the reason: a node type
that is not one of the built-in ones (a user-registered node, a subclass), a node that names
what the world does not have, a controller that is neither a PHAST tree, the direct
baseline, a state machine of built-in nodes nor ``blend`` or ``auto`` (with at most
:data:`~phast.kernels.records.MAX_GOALS` candidate goals, names the scene has).
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from phast.baselines.blend import AutoController, BlendController, GoalBelief, direct_tree
from phast.baselines.direct import DirectController
from phast.baselines.fsm import StateMachine
from phast.baselines.sct import SCTController
from phast.controller import TreeController
from phast.eval.fitting import FittedTree, fit_tree
from phast.kernels.assist import AUTO, BLEND
from phast.kernels.policy import (
    CLEARANCE,
    CONFIDENCE,
    DIRECT,
    DISTANCE,
    FOLLOW_PATH,
    GE,
    GT,
    HAND_FRAME,
    HOLD_UPRIGHT,
    KEEP_OUT,
    LE,
    LT,
    MACHINE,
    MAX_USER_OBJECTS,
    PROGRESS,
    PROJECT_TO_LINE,
    ROTATE_ABOUT,
    TILT,
    TREE,
    USER,
    USER_STEP,
    WORLD_FRAME,
)
from phast.kernels.records import MAX_GOALS, ProgramArrays
from phast.kernels.user import measure_address, step_address
from phast.palette.base import Condition, Node, Scan, ThresholdCondition
from phast.palette.conditions import Distance, Tilt
from phast.palette.following import FollowPath, PathProgress
from phast.palette.goals import InferGoal
from phast.palette.obstacles import Clearance, KeepOut
from phast.palette.ports import blackboard_key
from phast.palette.scans import Direct, ProjectToLine, RotateAbout
from phast.palette.upright import HoldUpright
from phast.tree import PhastTree
from phast.world import World

_OPS = {"lt": LT, "le": LE, "gt": GT, "ge": GE}
_CONDITIONS: tuple[type, ...] = (Distance, Tilt, PathProgress, Clearance, InferGoal)
_SCANS: tuple[type, ...] = (Direct, ProjectToLine, RotateAbout, FollowPath, KeepOut, HoldUpright)
"""The node types the kernels run (exactly these types: a subclass may tick differently)."""


def _not_compiled(what: str, node: Condition | Scan, kinds: tuple[type, ...]) -> str:
    known = ", ".join(k.__name__ for k in kinds)
    if isinstance(node, kinds):
        return (f"{what} {node.name!r} is a subclass of {node.ID}, not a built-in node (the "
                f"kernels run {known})")
    if type(node).__module__.startswith("phast.palette."):
        return f"{what} {node.name!r} ({node.ID}) is not one of the nodes the kernels run ({known})"
    return (f"{what} {node.name!r} is a {node.ID}, a user's node, not a built-in node (the "
            f"kernels run {known})")


class BatchUnsupported(ValueError):
    """Something the batch kernels cannot run; such trials run on the reference engine."""


@dataclass(frozen=True)
class Layout:
    """The names of a world's objects (index order of the object arrays, ``ee`` first), each
    object's keypoint names, and the controlled object."""

    objects: tuple[str, ...]
    keypoints: tuple[tuple[str, ...], ...]
    controlled: str

    @classmethod
    def of(cls, world: World) -> Layout:
        names = tuple(world.names())
        return cls(names, tuple(tuple(sorted(world.get(n).keypoints)) for n in names),
                   world.controlled)

    def index(self, name: str) -> int:
        return self.objects.index(name)

    def has(self, name: str) -> bool:
        """Whether the world has an object ``name`` (what fitting a tree asks,
        :func:`~phast.eval.fitting.fit_tree`)."""
        return name in self.objects

    def keypoint(self, obj: str, name: str) -> int:
        return self.keypoints[self.index(obj)].index(name)

    @property
    def max_keypoints(self) -> int:
        return max((len(k) for k in self.keypoints), default=0)


@dataclass(frozen=True)
class Assist:
    """What a shared-autonomy baseline takes from each trial's world: the candidate goals it
    names (empty: the world's cups, :func:`~phast.baselines.blend.cup_candidates`), whether
    it lifts the controlled object over obstacles, and its constants in the order of the
    first columns of :data:`~phast.kernels.records.TRIAL`'s ``assist`` (``alpha_max``,
    ``p0``, ``confidence``, ``gate``, ``tilt_rate``, the belief's rationality and memory in
    seconds; what a baseline does not use is 0)."""

    candidates: tuple[str, ...]
    avoid: bool
    constants: tuple[float, ...]


@dataclass(frozen=True)
class Needs:
    """What a program's nodes need of each trial's world: the clearance pairs (the shapes of
    two objects), the paths (by name), the number of path search hints, beliefs and
    blackboard entries."""

    pairs: tuple[tuple[str, str], ...] = ()
    paths: tuple[str, ...] = ()
    hints: int = 0
    beliefs: int = 0
    keys: tuple[str, ...] = ()


@dataclass(frozen=True)
class Program:
    """A compiled controller: the kernel's tables, the names results are reported by,
    what its nodes need of each trial (``assist`` for a shared-autonomy baseline)."""

    name: str
    arrays: ProgramArrays
    phase_names: tuple[str, ...]
    layout: Layout
    needs: Needs = Needs()
    assist: Assist | None = None


class _Tables:
    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.conds: list[tuple[tuple[int, ...], float]] = []
        self.scans: list[tuple[tuple[int, ...], tuple[float, ...]]] = []
        self.pairs: list[tuple[str, str]] = []
        self.paths: list[str] = []
        self.hints = 0
        self.beliefs: list[tuple[list[int], tuple[float, float]]] = []
        self.keys: list[str] = []
        self.users: list[tuple[list[int], tuple[float, ...]]] = []

    def _key(self, name: str) -> int:
        if name not in self.keys:
            self.keys.append(name)
        return self.keys.index(name)

    def _object(self, node: Condition | Scan, port: str) -> int:
        """The table's reference of the object a port names: its index, or ``-(k + 1)`` for
        blackboard entry ``k``."""
        name = str(node.params[port])
        key = blackboard_key(name)
        if key is not None:
            return -(self._key(key) + 1)
        if name not in self.layout.objects:
            raise BatchUnsupported(f"{node.ID} {node.name!r} names object {name!r}, which the "
                                   "scene does not have")
        return self.layout.index(name)

    def _pair(self, node: Condition | Scan) -> int:
        pair = (str(node.params["object"]), str(node.params["obstacle"]))
        for name in pair:
            if name not in self.layout.objects:
                raise BatchUnsupported(f"{node.ID} {node.name!r} names object {name!r}, which "
                                       "the scene does not have")
        self.pairs.append(pair)
        return len(self.pairs) - 1

    def _path(self, node: Condition | Scan) -> tuple[int, int]:
        name = str(node.params["path"])
        if name not in self.paths:
            self.paths.append(name)
        self.hints += 1
        return self.paths.index(name), self.hints - 1

    def _user(self, node: Condition | Scan, address: int) -> int:
        """A row of the user tables for a node of a user's own: its arithmetic's address, its
        numbers and its objects."""
        args = node.arith_args()
        refs = [self._object(node, p.name) for p in node.PORTS if p.kind == "object"
                and not (isinstance(node, Scan) and p.name == "object")]
        if len(args) > node.MAX_ARGS or len(refs) > MAX_USER_OBJECTS:
            raise BatchUnsupported(f"{node.ID} {node.name!r} hands its arithmetic more than "
                                   f"{node.MAX_ARGS} numbers or {MAX_USER_OBJECTS} objects")
        self.users.append(([address, len(args), len(refs), *refs], args))
        return len(self.users) - 1

    def condition(self, c: Condition) -> None:
        if not isinstance(c, ThresholdCondition):
            raise BatchUnsupported(_not_compiled("condition", c, _CONDITIONS))
        kind = type(c)
        op = _OPS[str(c.op)]
        measure = kind.MEASURE
        if kind not in _CONDITIONS and measure is not None:
            row = (USER, 0, 0, op, self._user(c, measure_address(measure)), 0)
            self.conds.append((row, float(c.value)))
            return
        if kind is Distance:
            row = (DISTANCE, self._object(c, "a"), self._object(c, "b"), op, 0, 0)
        elif kind is Tilt:
            row = (TILT, self._object(c, "object"), 0, op, 0, 0)
        elif kind is PathProgress:
            slot, hint = self._path(c)
            row = (PROGRESS, self._object(c, "object"), 0, op, slot, hint)
        elif kind is Clearance:
            row = (CLEARANCE, self._object(c, "object"), self._object(c, "obstacle"), op,
                   self._pair(c), 0)
        elif isinstance(c, InferGoal) and kind is InferGoal:
            names = c.candidates()
            if len(names) > MAX_GOALS:
                raise BatchUnsupported(f"InferGoal {c.name!r} weighs {len(names)} candidates "
                                       f"(the kernels weigh at most {MAX_GOALS})")
            self._object(c, "object")
            cands = [self._candidate(c, n) for n in names]
            self.beliefs.append(([self._key(c.key), len(cands), *cands],
                                 (float(c.params["rationality"]), float(c.params["memory"]))))
            row = (CONFIDENCE, 0, 0, op, len(self.beliefs) - 1, 0)
        else:
            raise BatchUnsupported(_not_compiled("condition", c, _CONDITIONS))
        self.conds.append((row, float(c.value)))

    def _candidate(self, node: Condition, name: str) -> int:
        if name not in self.layout.objects:
            raise BatchUnsupported(f"{node.ID} {node.name!r} names candidate {name!r}, which "
                                   "the scene does not have")
        return self.layout.index(name)

    def scan(self, s: Scan) -> None:
        kind = type(s)
        if kind not in _SCANS and kind.STEP is None:
            raise BatchUnsupported(_not_compiled("SCAN", s, _SCANS))
        obj = self._object(s, "object")
        if obj < 0 or self.layout.objects[obj] != self.layout.controlled:
            raise BatchUnsupported(f"SCAN {s.name!r} acts on {s.params['object']!r}, not on "
                                   "the controlled object")
        if kind not in _SCANS and kind.STEP is not None:
            self.scans.append(((USER_STEP, obj, 0, 0, self._user(s, step_address(kind.STEP)),
                                0), (0.0, 0.0, 0.0)))
            return
        p = s.params
        if kind is Direct:
            self.scans.append(((DIRECT, obj, 0, 0, 0, 0),
                               (float(p["speed"]), math.radians(float(p["rate"])), 0.0)))
        elif kind is ProjectToLine:
            self.scans.append(((PROJECT_TO_LINE, obj, self._object(s, "target"), 0, 0, 0),
                               (float(p["speed"]), 0.0, 0.0)))
        elif kind is RotateAbout:
            point = str(p["point"])
            names = self.layout.keypoints[obj]
            if point not in names:
                raise BatchUnsupported(f"SCAN {s.name!r} names keypoint {point!r}, which "
                                       f"{self.layout.objects[obj]!r} does not have")
            self.scans.append(((ROTATE_ABOUT, obj, self._object(s, "target"),
                                names.index(point), 0, 0),
                               (math.radians(float(p["rate"])),
                                math.radians(float(p["max_tilt"])), 0.0)))
        elif kind is FollowPath:
            slot, hint = self._path(s)
            self.scans.append(((FOLLOW_PATH, obj, 0, 0, slot, hint),
                               (float(p["speed"]), float(p["tolerance"]), 0.0)))
        elif kind is KeepOut:
            self.scans.append(((KEEP_OUT, obj, self._object(s, "obstacle"), 0, self._pair(s),
                                0), (float(p["margin"]), 0.0, 0.0)))
        else:
            self.scans.append(((HOLD_UPRIGHT, obj, 0, 0, 0, 0),
                               (math.cos(math.radians(float(p["max_tilt"]))), 0.0, 0.0)))

    def arrays(self, mode: int, initial: int, groups: list[tuple[int, ...]],
               trans: list[tuple[int, int, int]], frame: int = WORLD_FRAME) -> ProgramArrays:
        beliefs_i = np.full((len(self.beliefs), 2 + MAX_GOALS), 0, dtype=np.int64)
        beliefs_f = np.zeros((len(self.beliefs), 2))
        for k, (ints, floats) in enumerate(self.beliefs):
            beliefs_i[k, :len(ints)] = ints
            beliefs_f[k] = floats
        user_i = np.zeros((len(self.users), 3 + MAX_USER_OBJECTS), dtype=np.int64)
        user_f = np.zeros((len(self.users), Node.MAX_ARGS))
        for k, (ints, args) in enumerate(self.users):
            user_i[k, :len(ints)] = ints
            user_f[k, :len(args)] = args
        return ProgramArrays(
            mode, initial, frame,
            np.array([r for r, _ in self.conds], dtype=np.int64).reshape(-1, 6),
            np.array([v for _, v in self.conds], dtype=float),
            np.array([r for r, _ in self.scans], dtype=np.int64).reshape(-1, 6),
            np.array([f for _, f in self.scans], dtype=float).reshape(-1, 3),
            np.array(groups, dtype=np.int64).reshape(-1, 7),
            np.array(trans, dtype=np.int64).reshape(-1, 3),
            beliefs_i, beliefs_f, user_i, user_f,
        )

    def needs(self) -> Needs:
        return Needs(tuple(self.pairs), tuple(self.paths), self.hints, len(self.beliefs),
                     tuple(self.keys))


def compile_tree(tree: PhastTree, layout: Layout, name: str = "",
                 frame: int = WORLD_FRAME) -> Program:
    """A PHAST tree of built-in nodes as a program (``frame``: of its angular input)."""
    t = _Tables(layout)
    groups: list[tuple[int, ...]] = []
    for k, phase in enumerate(tree.phases):
        c0 = len(t.conds)
        for c in phase.conditions:
            t.condition(c)
        s0 = len(t.scans)
        for s in phase.scans:
            t.scan(s)
        groups.append((c0, len(t.conds), s0, len(t.scans), k, 0, 0))
    arrays = t.arrays(TREE, 0, groups, [], frame)
    return Program(name or tree.name, arrays, tuple(p.name for p in tree.phases), layout,
                   t.needs())


def compile_machine(machine: StateMachine, layout: Layout, name: str = "") -> Program:
    """A state machine of built-in nodes as a program (states in order; a state without
    SCANs is a hold, reported as no active phase)."""
    t = _Tables(layout)
    index = {s.name: i for i, s in enumerate(machine.states)}
    moving = [s.name for s in machine.states if not s.hold]
    groups: list[tuple[int, ...]] = []
    trans: list[tuple[int, int, int]] = []
    for state in machine.states:
        s0 = len(t.scans)
        for s in state.scans:
            t.scan(s)
        s1 = len(t.scans)
        t0 = len(trans)
        for tr in machine.outgoing(state.name):
            g0 = len(t.conds)
            for g in tr.guards:
                t.condition(g)
            trans.append((index[tr.target], g0, len(t.conds)))
        active = moving.index(state.name) if state.name in moving else -1
        groups.append((0, 0, s0, s1, active, t0, len(trans)))
    arrays = t.arrays(MACHINE, index[machine.initial], groups, trans)
    return Program(name or machine.name, arrays, tuple(moving), layout, t.needs())


_BELIEF = inspect.signature(GoalBelief).parameters


def compile_assist(controller: BlendController | AutoController, layout: Layout) -> Program:
    """``blend`` or ``auto`` as a program: its Direct tree in the baseline's mode."""
    name = controller.name
    for c in controller.candidates:
        if c not in layout.objects:
            raise BatchUnsupported(f"controller {name!r} names candidate goal {c!r}, which the "
                                   "scene does not have")
    if len(controller.candidates) > MAX_GOALS:
        raise BatchUnsupported(f"controller {name!r} weighs {len(controller.candidates)} "
                               f"candidate goals (the kernels weigh at most {MAX_GOALS})")
    belief = (float(_BELIEF["rationality"].default), float(_BELIEF["memory_s"].default))
    if isinstance(controller, BlendController):
        if controller.p0 == 1.0:
            raise BatchUnsupported(f"controller {name!r} has p0 = 1 (its arbitration divides "
                                   "by 1 - p0)")
        mode = BLEND
        constants = (float(controller.alpha_max), float(controller.p0), 0.0, 0.0, 0.0, *belief)
    else:
        mode = AUTO
        constants = (0.0, 0.0, float(controller.confidence), float(controller.gate),
                     float(controller.tilt_rate), *belief)
    program = compile_tree(direct_tree(layout.controlled), layout, name)
    return replace(program, arrays=program.arrays._replace(mode=mode),
                   needs=replace(program.needs, beliefs=1),
                   assist=Assist(tuple(controller.candidates), bool(controller.avoid), constants))


def compile_controller(controller: Any, layout: Layout) -> Program:
    """The program of one of the controllers the kernels know (exact types, not
    subclasses: a subclass may tick differently); raises :class:`BatchUnsupported`."""
    kind = type(controller)
    if kind is TreeController:
        return compile_tree(controller.tree, layout, controller.name)
    if kind is FittedTree:  # fitted to the objects the world has, as its bind does
        return compile_tree(fit_tree(controller.tree, layout), layout, controller.name)
    if kind is DirectController:
        frame = HAND_FRAME if controller.frame == "hand" else WORLD_FRAME
        return compile_tree(controller.tree(layout.controlled), layout, controller.name, frame)
    if kind is SCTController:
        return compile_machine(controller.machine(layout.controlled), layout, controller.name)
    if kind is BlendController or kind is AutoController:
        return compile_assist(controller, layout)
    raise BatchUnsupported(f"controller {getattr(controller, 'name', kind.__name__)!r} "
                           f"({kind.__name__}) has no batch program")
