"""Guarded finite-state machines over SCAN states: the structure of Shared Control Templates.

A Shared Control Template (Quere et al., ICRA 2020) describes an assistive activity as a
finite-state machine. Each **state** has an *input mapping* (how the low-dimensional input
becomes motion) and *active constraints* (what the motion is kept to); **transitions** between
states fire when their **guards** (conditions on the world) hold. Unlike a PHAST tree, the
machine keeps its current state between ticks and only looks at the transitions leaving it.

Here a state's input mapping and constraints are palette SCANs — the same closures a PHAST tree
runs — and guards are palette Conditions, so a machine and a tree built from the same nodes
differ only in structure.

Tick semantics (:meth:`CompiledStateMachine.tick`):

1. The transitions leaving the current state are tried in order; the first whose guards all
   hold fires and the machine enters its target (at most one transition per tick).
2. The (new) current state's SCANs run in order and compose, starting from the controlled
   object's current pose, exactly like a PHAST phase. A state without SCANs holds.
3. ``Tick.active`` is the index of the current state in ``phase_names`` (``-1`` for a hold
   state); ``Tick.statuses`` follow :attr:`CompiledStateMachine.nodes`: the root, then each
   state followed by the guards of its outgoing transitions and its SCANs.

:func:`tree_to_fsm` translates a PHAST tree of threshold Conditions into the machine that
behaves like it, for measuring how large such a machine is (:mod:`phast.baselines.authoring`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from phast.analysis.features import FeatureSpace, condition_feature_id, is_threshold
from phast.analysis.intervals import Box, Interval, Region, box_empty, region_subtract
from phast.bt.status import Status
from phast.geometry import Pose, pose_compose, pose_inverse
from phast.palette.base import Condition, ConditionFn, Scan, ScanFn, ThresholdCondition
from phast.tree import NodeInfo, PhastTree, Tick
from phast.world import World

_S = int(Status.SUCCESS)
_F = int(Status.FAILURE)
_N = int(Status.NOT_TICKED)
_new = tuple.__new__


class MachineError(ValueError):
    """A state machine that breaks a structural rule (unknown state, duplicate name...)."""


@dataclass
class State:
    """One state: its SCANs (input mapping, then active constraints) run while it is current.

    ``mapping`` and ``constraints`` say in words what the SCANs do, in the vocabulary of
    Shared Control Templates; they are documentation and do not change behaviour.
    """

    name: str
    scans: list[Scan] = field(default_factory=list)
    mapping: str = ""
    constraints: tuple[str, ...] = ()

    @property
    def hold(self) -> bool:
        return not self.scans


@dataclass
class Transition:
    """``source`` → ``target`` when every guard holds (an empty guard list always fires)."""

    source: str
    target: str
    guards: list[Condition] = field(default_factory=list)

    @property
    def name(self) -> str:
        return f"{self.source}->{self.target}"


@dataclass
class StateMachine:
    """States, guarded transitions (tried in list order per source) and the initial state."""

    name: str
    states: list[State]
    transitions: list[Transition]
    initial: str = ""

    def __post_init__(self) -> None:
        if not self.initial and self.states:
            self.initial = self.states[0].name
        problems = self.problems()
        if problems:
            raise MachineError("; ".join(problems))

    def problems(self) -> list[str]:
        out = []
        names = [s.name for s in self.states]
        if not names:
            out.append("a state machine needs at least one state")
        for name in sorted({n for n in names if names.count(n) > 1}):
            out.append(f"state name {name!r} is used twice")
        known = set(names)
        if self.states and self.initial not in known:
            out.append(f"initial state {self.initial!r} is not a state")
        for t in self.transitions:
            for end in (t.source, t.target):
                if end not in known:
                    out.append(f"transition {t.name} names unknown state {end!r}")
            if t.source == t.target:
                out.append(f"transition {t.name} leads back to its own state")
        return out

    def state(self, name: str) -> State:
        for s in self.states:
            if s.name == name:
                return s
        raise KeyError(name)

    def outgoing(self, name: str) -> list[Transition]:
        return [t for t in self.transitions if t.source == name]

    def compile(self, world: World) -> CompiledStateMachine:
        return CompiledStateMachine(self, world)


class CompiledStateMachine:
    """A :class:`StateMachine` bound to a world: the :class:`~phast.controller.Policy`
    interface (``tick(u, dt) -> Tick``, ``phase_names``, ``nodes``), plus ``current``.

    ``phase_names`` are the names of the states that move the object (hold states report
    ``active == -1``, like a PHAST tree with no active phase).
    """

    def __init__(self, machine: StateMachine, world: World) -> None:
        self.machine = machine
        self.world = world
        self.tree: PhastTree | None = None  # not a PHAST tree
        index = {s.name: i for i, s in enumerate(machine.states)}
        nodes = [NodeInfo(0, machine.name, "root", -1)]
        self.phase_names = [s.name for s in machine.states if not s.hold]
        phase_of = {s.name: k for k, s in enumerate(s for s in machine.states if not s.hold)}
        self._active = tuple(phase_of.get(s.name, -1) for s in machine.states)
        compiled = []
        for i, state in enumerate(machine.states):
            k = self._active[i]
            base = len(nodes)
            nodes.append(NodeInfo(base, state.name, "phase", k))
            outs = []
            for t in machine.outgoing(state.name):
                guards: list[tuple[int, ConditionFn]] = []
                for g in t.guards:
                    guards.append((len(nodes), g.compile(world)))
                    nodes.append(NodeInfo(len(nodes), f"{t.name}:{g.name}", "condition", k))
                outs.append((index[t.target], tuple(guards)))
            scans: list[tuple[int, ScanFn]] = []
            for s in state.scans:
                scans.append((len(nodes), s.compile(world)))
                nodes.append(NodeInfo(len(nodes), s.name, "scan", k))
            compiled.append((base, tuple(outs), tuple(scans)))
        self.nodes = nodes
        self._states = tuple(compiled)
        self._template = [_N] * len(nodes)
        self._obj = world.get(world.controlled)
        # The grasp offset's inverse, None when the command is the pose itself.
        gi = pose_inverse(world.grasp_offset) if world.grasped is not None else None
        identity = gi is not None and tuple(gi.position) == (0.0, 0.0, 0.0) \
            and tuple(gi.quat) == (1.0, 0.0, 0.0, 0.0)
        self._grasp_inv = None if gi is None or identity else gi
        self._initial = index[machine.initial]
        self.current = self._initial
        self.transitions_fired = 0

    def reset(self) -> None:
        """Back to the initial state (a new trial)."""
        self.current = self._initial
        self.transitions_fired = 0

    @property
    def state_name(self) -> str:
        return self.machine.states[self.current].name

    def phase_name(self, active: int) -> str | None:
        return None if active < 0 else self.phase_names[active]

    def tick(self, u: Sequence[float], dt: float) -> Tick:
        st = self._template.copy()
        cur = self.current
        _, outs, _ = self._states[cur]
        for target, guards in outs:
            for slot, guard in guards:
                if guard():
                    st[slot] = _S
                else:
                    st[slot] = _F
                    break
            else:
                cur = target
                self.current = target
                self.transitions_fired += 1
                break
        base, _, scans = self._states[cur]
        st[0] = _S
        st[base] = _S
        pose: Pose = self._obj.pose
        for slot, scan in scans:
            pose = scan(pose, u, dt)
            st[slot] = _S
        gi = self._grasp_inv
        cmd = pose if gi is None else pose_compose(pose, gi)
        return _new(Tick, (self._active[cur], pose, cmd, st))


# --- translation of a PHAST tree -------------------------------------------------------------

Wiring = Literal["complete", "adjacent"]
HOLD_STATE = "none"


def _closure(iv: Interval) -> Interval:
    return Interval(iv.lo, iv.hi, True, True)


def _touch(a: Box, b: Box) -> bool:
    """Whether the closures of two boxes meet (the regions are neighbours or overlap)."""
    return not box_empty(tuple(_closure(x).intersect(_closure(y)) for x, y in zip(a, b, strict=True)))


def _bound_conditions(space: FeatureSpace, protos: dict[int, ThresholdCondition], box: Box,
                      implied: Region) -> list[Condition]:
    """Threshold Conditions whose conjunction is ``box`` (bounds at the feature's domain are
    left out, and so are bounds that every point of the closure of ``implied`` meets)."""
    out: list[Condition] = []
    for i, (f, iv) in enumerate(zip(space.features, box, strict=True)):
        proto = protos[i]
        ports = {k: v for k, v in proto.params.items() if k not in ("op", "value")}
        bounds = []
        if (iv.lo, iv.lo_closed) != (f.domain.lo, f.domain.lo_closed):
            bounds.append(("ge" if iv.lo_closed else "gt", iv.lo,
                           Interval(iv.lo, float("inf"), iv.lo_closed, False)))
        if (iv.hi, iv.hi_closed) != (f.domain.hi, f.domain.hi_closed):
            bounds.append(("le" if iv.hi_closed else "lt", iv.hi,
                           Interval(float("-inf"), iv.hi, False, iv.hi_closed)))
        for op, value, holds in bounds:
            if implied and all(_closure(b[i]).issubset(holds) for b in implied):
                continue
            name = f"{f.name}_{op}_{value:g}"
            out.append(type(proto)(name, **ports, op=op, value=value))
    return out


def phase_regions(tree: PhastTree) -> tuple[FeatureSpace, dict[int, ThresholdCondition],
                                             list[tuple[str, Region]]]:
    """Each phase's activation region (its Conditions minus every earlier phase's), then the
    hold region (no phase active) as :data:`HOLD_STATE` if it is not empty."""
    space = FeatureSpace()
    protos: dict[int, ThresholdCondition] = {}
    for phase in tree.phases:
        for c in phase.conditions:
            if not is_threshold(c):
                raise MachineError(
                    f"condition {c.name!r} ({c.ID}) is not a threshold on a declared feature; "
                    "its region cannot be computed"
                )
            assert isinstance(c, ThresholdCondition)
            space.add_condition(c)
            protos.setdefault(space.index(condition_feature_id(c)), c)
    rest: Region = [space.domain()]
    out: list[tuple[str, Region]] = []
    for phase in tree.phases:
        box = list(space.domain())
        for c in phase.conditions:
            assert isinstance(c, ThresholdCondition)
            i, iv = space.interval_of(c)
            box[i] = box[i].intersect(iv)
        own = [] if box_empty(tuple(box)) else [tuple(box)]
        region: Region = []
        for b in own:
            region.extend(_intersect_region(rest, b))
        out.append((phase.name, region))
        for b in own:
            rest = region_subtract(rest, b)
    if rest:
        out.append((HOLD_STATE, rest))
    return space, protos, out


def _intersect_region(region: Region, box: Box) -> Region:
    out: Region = []
    for b in region:
        cut = tuple(x.intersect(y) for x, y in zip(b, box, strict=True))
        if not box_empty(cut):
            out.append(cut)
    return out


def tree_to_fsm(tree: PhastTree, wiring: Wiring = "complete", initial: str | None = None
                ) -> StateMachine:
    """The state machine that does what ``tree`` does: one state per phase with the phase's
    SCANs (plus a hold state where no phase is active), and transitions into each state's
    activation region.

    A PHAST tree switches between any two phases whenever the world crosses into the other's
    region, so the machine needs, for each ordered pair of states, one transition per box of
    the target's region (guards are conjunctions, so a region of several boxes needs several
    transitions), with guards bounding that box.

    ``wiring="complete"``: every pair, guards bound the whole box — equivalent to the tree on
    every tick whatever the world does. ``wiring="adjacent"``: only pairs of regions that
    touch, and a guard is left out when the source region already implies it — what a
    designer who assumes continuous motion would write; equivalent while the world moves
    continuously.
    """
    space, protos, regions = phase_regions(tree)
    states = []
    for name, _ in regions:
        if name == HOLD_STATE:
            states.append(State(HOLD_STATE, [], mapping="none: hold the pose"))
        else:
            states.append(State(name, list(tree.phase(name).scans)))
    transitions = []
    for src, src_region in regions:
        if not src_region:
            continue
        for dst, dst_region in regions:
            if dst == src:
                continue
            for box in dst_region:
                if wiring == "adjacent":
                    if not any(_touch(a, box) for a in src_region):
                        continue
                    guards = _bound_conditions(space, protos, box, src_region)
                else:
                    guards = _bound_conditions(space, protos, box, [])
                transitions.append(Transition(src, dst, guards))
    first = initial or next((n for n, r in regions if r), regions[0][0])
    return StateMachine(f"{tree.name}_fsm", states, transitions, initial=first)
