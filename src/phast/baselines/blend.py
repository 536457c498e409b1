"""Shared autonomy baselines: ``blend`` (goal inference and predict-then-blend) and ``auto``
(autonomy, the upper bound), docs/design.md §16.

Both infer which cup the user means from its input, with the maximum-entropy predictor the
palette's ``InferGoal`` uses (Dragan & Srinivasa, "A policy-blending formalism for shared
control", IJRR 2013, as in Javdani et al., RSS 2015): every tick
``ℓ_g ← e^(−dt/τ) ℓ_g + β·dt·(u[0:3]·ĝ)``, ``P(g) = softmax(ℓ)``, ``ĝ`` the unit vector from
the bottle to cup ``g``. The candidates are the world's open cylinders (the cups), unless
given.

The robot's own policy for goal ``g`` (what it predicts the user wants) brings the bottle to
the pouring stance beside ``g`` — its centre half the bottle's height plus 1 cm short of the
cup's axis, 5 cm above the rim, on the side it comes from — at the nominal speed
(proportionally slower within 5 cm), upright and without sideways lean. It knows the world's
other objects (the other cups, an obstacle) and lifts the bottle over one in the way, by the
rule the simulated operator uses (``avoid``): up when close and too low, then on at a height
that clears it until past it.

``blend`` (predict-then-blend, Dragan & Srinivasa 2013): the linear command is
``(1 − α) u + α u_robot`` with the arbitration ``α = α_max · clip((p − p₀)/(1 − p₀), 0, 1)``
growing with the confidence ``p`` of the most likely goal; the angular command is the user's
(the robot predicts where to pour, not how much). The input is simultaneous 6-D (``six``).

``auto`` (autonomy): once the most likely goal's probability reaches ``confidence`` (at once
with a single cup) the robot moves the bottle to the stance itself, whatever the input, and
tips it at ``tilt_rate`` towards the cup while the user's angular input asks to tip (its
tipping component above ``gate``), back while it asks to untip, holding otherwise: the user
only says *pour* and *stop*. Before it is confident, the user's linear input moves the
bottle. It is the upper bound of how much a controller can take off the user; it does not
know what the user means beyond what the input shows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from phast.arith.assist import blend_share, stance_command, tip_gate
from phast.arith.belief import BELIEF, belief_start, belief_update
from phast.controller import Interface, Policy
from phast.geometry import Vec3
from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S, Direct
from phast.shapes import Cylinder, footprint
from phast.tree import NodeInfo, Phase, PhastTree, Tick
from phast.world import World, WorldObject


def cup_candidates(world: World) -> list[WorldObject]:
    """The world's open cylinders other than the controlled object (the cups)."""
    out = []
    for name in world.names():
        if name == world.controlled:
            continue
        obj = world.get(name)
        if isinstance(obj.shape, Cylinder) and obj.shape.open_top:
            out.append(obj)
    return out


def goal_candidates(world: World, names: Sequence[str] = ()) -> list[WorldObject]:
    """The goals a shared-autonomy baseline weighs: the objects ``names``, else the world's
    cups (:func:`cup_candidates`)."""
    return [world.get(c) for c in names] if names else cup_candidates(world)


class GoalBelief:
    """The predictor of ``InferGoal`` over ``candidates`` (:mod:`phast.arith.belief`: it owns a
    :data:`~phast.arith.belief.BELIEF` record)."""

    __slots__ = ("beta", "cands", "obj", "record", "tau")

    def __init__(self, obj: WorldObject, candidates: Sequence[WorldObject],
                 rationality: float = 6.0, memory_s: float = 6.0) -> None:
        self.obj = obj
        self.cands = list(candidates)
        self.beta = rationality
        self.tau = memory_s
        self.record = BELIEF.new()
        belief_start(self.record, max(1, len(self.cands)))

    def update(self, u: Sequence[float], dt: float) -> None:
        belief_update(self.record, self.obj.pose.position, [c.pose.position for c in self.cands],
                      len(self.cands), u, dt, self.beta, self.tau)

    @property
    def best(self) -> int:
        return int(self.record.best)

    @property
    def probs(self) -> list[float]:
        return list(self.record.probs[:len(self.cands)])

    @property
    def confidence(self) -> float:
        return float(self.record.probs[self.record.best]) if self.cands else 0.0


ObstacleBox = tuple[float, float, float, float]
"""What stands in the way: (x, y, horizontal radius, top z), metres."""


def obstacle_boxes(world: World, skip: Sequence[str] = ()) -> list[ObstacleBox]:
    """Every object of the world with a shape but the controlled one and ``skip``
    (:func:`~phast.shapes.footprint`)."""
    return [footprint(obj.shape, obj.pose.position) for name in world.names()
            if name != world.controlled and name not in skip
            and (obj := world.get(name)).shape is not None]


def stance_velocity(obj: WorldObject, cup: WorldObject,
                    boxes: Sequence[ObstacleBox] = ()) -> tuple[Vec3, float]:
    """The robot's linear command (normalised: full deflection = nominal speed) towards the
    pouring stance beside ``cup``, lifting over ``boxes`` in the way, and the distance (m)
    still to go to the stance (:func:`phast.arith.assist.stance_command`)."""
    flat = [v for b in boxes for v in b]
    x, y, z, err = stance_command(obj.pose.position, cup.pose.position, obj.height_m,
                                  obj.radius_m, flat, 0, len(boxes))
    return (x, y, z), err


def direct_tree(controlled: str) -> PhastTree:
    scan = Direct("move", object=controlled, speed=NOMINAL_SPEED_M_S, rate=NOMINAL_RATE_DEG_S)
    return PhastTree("Direct", [Phase("direct", [], [scan])], root_name="direct")


class BlendPolicy:
    """``blend`` bound to a world (see the module docstring)."""

    __slots__ = ("_belief", "_boxes", "_direct", "_obj", "alpha_max", "nodes", "p0",
                 "phase_names", "tree")

    def __init__(self, world: World, candidates: Sequence[str], alpha_max: float,
                 p0: float, avoid: bool) -> None:
        obj = world.get(world.controlled)
        cands = goal_candidates(world, candidates)
        self._obj = obj
        self._boxes = [obstacle_boxes(world, [c.name]) if avoid else [] for c in cands]
        self._belief = GoalBelief(obj, cands)
        self._direct = direct_tree(world.controlled).compile(world)
        self.alpha_max = alpha_max
        self.p0 = p0
        self.phase_names: list[str] = self._direct.phase_names
        self.nodes: list[NodeInfo] = self._direct.nodes
        self.tree: PhastTree | None = None

    def tick(self, u: Sequence[float], dt: float) -> Tick:
        belief = self._belief
        belief.update(u, dt)
        if belief.cands:
            alpha = blend_share(belief.confidence, self.alpha_max, self.p0)
            if alpha > 0.0:
                r, _ = stance_velocity(self._obj, belief.cands[belief.best],
                                       self._boxes[belief.best])
                b = 1.0 - alpha
                lin = (b * u[0] + alpha * r[0], b * u[1] + alpha * r[1], b * u[2] + alpha * r[2])
                u = (*lin, *u[3:6]) if len(u) == 6 else lin
        return self._direct.tick(u, dt)


@dataclass(frozen=True)
class BlendController:
    """``blend``: goal inference and predict-then-blend (see the module docstring)."""

    name: str = "blend"
    interface: Interface = "six"
    candidates: tuple[str, ...] = ()
    alpha_max: float = 0.7
    p0: float = 0.4
    avoid: bool = True

    def bind(self, world: World) -> Policy:
        return BlendPolicy(world, self.candidates, self.alpha_max, self.p0, self.avoid)


class AutoPolicy:
    """``auto`` bound to a world (see the module docstring)."""

    __slots__ = ("_belief", "_boxes", "_direct", "_goal", "_obj", "_world", "avoid",
                 "confidence", "gate", "nodes", "phase_names", "tilt_rate", "tree")

    def __init__(self, world: World, candidates: Sequence[str], confidence: float,
                 gate: float, tilt_rate: float, avoid: bool) -> None:
        obj = world.get(world.controlled)
        cands = goal_candidates(world, candidates)
        self._obj = obj
        self._world = world
        self.avoid = avoid
        self._boxes: list[ObstacleBox] = []
        self._belief = GoalBelief(obj, cands)
        self._direct = direct_tree(world.controlled).compile(world)
        self._goal: WorldObject | None = cands[0] if len(cands) == 1 else None
        if self._goal is not None and avoid:
            self._boxes = obstacle_boxes(world, [self._goal.name])
        self.confidence = confidence
        self.gate = gate
        self.tilt_rate = tilt_rate
        self.phase_names: list[str] = self._direct.phase_names
        self.nodes: list[NodeInfo] = self._direct.nodes
        self.tree: PhastTree | None = None

    def tick(self, u: Sequence[float], dt: float) -> Tick:
        belief = self._belief
        if self._goal is None and belief.cands:
            belief.update(u, dt)
            if belief.confidence >= self.confidence:
                self._goal = belief.cands[belief.best]
                self._boxes = obstacle_boxes(self._world, [self._goal.name]) if self.avoid \
                    else []
        goal = self._goal
        if goal is None:
            lin = (u[0], u[1], u[2])
            return self._direct.tick((*lin, 0.0, 0.0, 0.0), dt)
        r, err = stance_velocity(self._obj, goal, self._boxes)
        w = (0.0, 0.0, 0.0)
        if len(u) == 6 and err < 0.02:
            w0, w1 = tip_gate(self._obj.pose.position, goal.pose.position, u[3], u[4],
                              self.gate, self.tilt_rate)
            w = (w0, w1, 0.0)
        return self._direct.tick((*r, *w), dt)


@dataclass(frozen=True)
class AutoController:
    """``auto``: autonomy once the goal is known; the user says pour and stop."""

    name: str = "auto"
    interface: Interface = "six"
    candidates: tuple[str, ...] = ()
    confidence: float = 0.8
    gate: float = 0.2
    tilt_rate: float = 0.3
    avoid: bool = True

    def bind(self, world: World) -> Policy:
        return AutoPolicy(world, self.candidates, self.confidence, self.gate, self.tilt_rate,
                          self.avoid)
