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

import math
from collections.abc import Sequence
from dataclasses import dataclass

from phast.controller import Interface, Policy
from phast.geometry import Vec3
from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S, Direct
from phast.shapes import Cuboid, Cylinder, Sphere
from phast.tree import NodeInfo, Phase, PhastTree, Tick
from phast.world import World, WorldObject

STANCE_UP_M = 0.05
STANCE_MARGIN_M = 0.01
SLOW_M = 0.05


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
    """The predictor of ``InferGoal`` over ``candidates`` (see the module docstring)."""

    __slots__ = ("_decay", "_dt", "best", "beta", "cands", "logits", "obj", "probs", "tau")

    def __init__(self, obj: WorldObject, candidates: Sequence[WorldObject],
                 rationality: float = 6.0, memory_s: float = 6.0) -> None:
        self.obj = obj
        self.cands = list(candidates)
        n = len(self.cands)
        self.logits = [0.0] * n
        self.probs = [1.0 / n] * n if n else []
        self.best = 0
        self.beta = rationality
        self.tau = memory_s
        self._dt = -1.0
        self._decay = 1.0

    def update(self, u: Sequence[float], dt: float) -> None:
        if dt != self._dt:
            self._dt = dt
            self._decay = math.exp(-dt / self.tau)
        x = self.obj.pose.position
        k = self.beta * dt
        top = -math.inf
        logits = self.logits
        for i, c in enumerate(self.cands):
            g = c.pose.position
            gx, gy, gz = g[0] - x[0], g[1] - x[1], g[2] - x[2]
            d = math.sqrt(gx * gx + gy * gy + gz * gz)
            toward = (u[0] * gx + u[1] * gy + u[2] * gz) / d if d > 1e-9 else 0.0
            logits[i] = self._decay * logits[i] + k * toward
            top = max(top, logits[i])
        total = 0.0
        for i, v in enumerate(logits):
            self.probs[i] = math.exp(v - top)
            total += self.probs[i]
        best, pb = 0, -1.0
        for i in range(len(logits)):
            p = self.probs[i] / total
            self.probs[i] = p
            if p > pb:
                best, pb = i, p
        self.best = best

    @property
    def confidence(self) -> float:
        return self.probs[self.best] if self.probs else 0.0


ObstacleBox = tuple[float, float, float, float]
"""What stands in the way: (x, y, horizontal radius, top z), metres."""
LIFT_MARGIN_M = 0.04


def obstacle_boxes(world: World, skip: Sequence[str] = ()) -> list[ObstacleBox]:
    """Every object of the world with a shape but the controlled one and ``skip``."""
    out: list[ObstacleBox] = []
    for name in world.names():
        obj = world.get(name)
        if name == world.controlled or name in skip or obj.shape is None:
            continue
        shape = obj.shape
        z = obj.pose.position[2]
        if isinstance(shape, Cylinder):
            radius, top = shape.radius_m, z + shape.top_z_m
        elif isinstance(shape, Cuboid):
            radius, top = 0.5 * math.hypot(shape.size_m[0], shape.size_m[1]), \
                z + 0.5 * shape.size_m[2]
        elif isinstance(shape, Sphere):
            radius, top = shape.radius_m, z + shape.radius_m
        else:
            continue
        out.append((obj.pose.position[0], obj.pose.position[1], radius, top))
    return out


def _lift(obj: WorldObject, p: Vec3, g: Vec3, boxes: Sequence[ObstacleBox]) -> Vec3 | None:
    """The displacement to aim for instead of ``g − p`` while something ahead is too high to
    pass (the operator's rule, ``PouringPlan._lift``)."""
    dx, dy = g[0] - p[0], g[1] - p[1]
    length = math.hypot(dx, dy)
    if length < 1e-6:
        return None
    half = 0.5 * obj.height_m
    reach = obj.radius_m + 0.03
    for ox, oy, radius, top in boxes:
        s = ((ox - p[0]) * dx + (oy - p[1]) * dy) / length
        if s < -radius - reach or s > length + radius:
            continue
        px, py = p[0] + s * dx / length, p[1] + s * dy / length
        if math.hypot(ox - px, oy - py) > radius + reach:
            continue
        need = top + half + LIFT_MARGIN_M
        if p[2] < need - 0.005 and s - radius - reach < 0.05:
            return (0.0, 0.0, need - p[2] + 0.01)
        return (dx, dy, max(need - p[2], g[2] - p[2]))
    return None


def stance_velocity(obj: WorldObject, cup: WorldObject,
                    boxes: Sequence[ObstacleBox] = ()) -> tuple[Vec3, float]:
    """The robot's linear command (normalised: full deflection = nominal speed) towards the
    pouring stance beside ``cup``, lifting over ``boxes`` in the way, and the distance (m)
    still to go to the stance."""
    p = obj.pose.position
    c = cup.pose.position
    hx, hy = c[0] - p[0], c[1] - p[1]
    n = math.hypot(hx, hy)
    hx, hy = (hx / n, hy / n) if n > 1e-6 else (1.0, 0.0)
    back = 0.5 * obj.height_m + STANCE_MARGIN_M
    g = (c[0] - back * hx, c[1] - back * hy, c[2] + STANCE_UP_M)
    e = (g[0] - p[0], g[1] - p[1], g[2] - p[2])
    err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    lift = _lift(obj, p, g, boxes) if boxes else None
    if lift is not None:
        e = lift
        d = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        if d < 1e-9:
            return (0.0, 0.0, 0.0), err
        s = min(1.0, d / SLOW_M) / d
        return (e[0] * s, e[1] * s, e[2] * s), err
    if err < 1e-9:
        return (0.0, 0.0, 0.0), 0.0
    s = min(1.0, err / SLOW_M) / err
    return (e[0] * s, e[1] * s, e[2] * s), err


def _direct_tree(controlled: str) -> PhastTree:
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
        self._direct = _direct_tree(world.controlled).compile(world)
        self.alpha_max = alpha_max
        self.p0 = p0
        self.phase_names: list[str] = self._direct.phase_names
        self.nodes: list[NodeInfo] = self._direct.nodes
        self.tree: PhastTree | None = None

    def tick(self, u: Sequence[float], dt: float) -> Tick:
        belief = self._belief
        belief.update(u, dt)
        if belief.cands:
            p = belief.confidence
            alpha = self.alpha_max * min(1.0, max(0.0, (p - self.p0) / (1.0 - self.p0)))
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
        self._direct = _direct_tree(world.controlled).compile(world)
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
            p = self._obj.pose.position
            c = goal.pose.position
            hx, hy = c[0] - p[0], c[1] - p[1]
            n = math.hypot(hx, hy) or 1.0
            ax, ay = -hy / n, hx / n  # ẑ × toward: tipping the top towards the cup
            ask = u[3] * ax + u[4] * ay
            k = self.tilt_rate if ask > self.gate else (-self.tilt_rate if ask < -self.gate
                                                         else 0.0)
            w = (k * ax, k * ay, 0.0)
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
