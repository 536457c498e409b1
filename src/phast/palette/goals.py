"""The goal the user means: the Condition ``InferGoal`` (docs/design.md §5).

When there is more than one place the user may be heading for (two or three cups), a tree
infers which from the user's input and acts on it through a blackboard entry: ``InferGoal``
writes the most likely candidate to its ``output`` (``{goal}``) and other nodes read it
(``target="{goal}"``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from phast.arith.belief import BELIEF, MAX_GOALS, belief_start, belief_update
from phast.palette.base import NodeError, ThresholdCondition
from phast.palette.blackboard import Blackboard
from phast.palette.ports import Port, blackboard_key
from phast.palette.registry import register
from phast.world import World


@register
class InferGoal(ThresholdCondition):
    """Goal inference: which of ``candidates`` the user is heading for, from its input history.

    The model is maximum-entropy inverse optimal control over the input, the predictor of
    Dragan & Srinivasa ("A policy-blending formalism for shared control", IJRR 2013) as
    Javdani et al. use it for shared autonomy ("Shared autonomy via hindsight optimization",
    RSS 2015): a user heading for goal ``g`` picks input ``u`` with probability
    ``∝ exp(−β (Q_g(x, u) − V_g(x)))``, where ``V_g(x) = |g − x| / v`` is the time to reach
    ``g`` at the nominal speed ``v`` from the object's position ``x``, and ``Q_g`` the time
    after first applying ``u`` for ``dt``. To first order
    ``Q_g − V_g = dt (1 − u·ĝ)``, ``ĝ = (g − x)/|g − x|``, so by Bayes' rule with a uniform
    prior the log-posterior of each goal is, up to a constant shared by all goals,

        ``ℓ_g ← e^(−dt/τ) ℓ_g + β · dt · (u[0:3] · ĝ)``

    every tick, and ``P(g) = exp(ℓ_g) / Σ_h exp(ℓ_h)`` (they sum to 1). ``β`` is
    ``rationality`` (1/s: how much one second of input towards a goal counts), ``τ`` is
    ``memory`` (s): evidence older than a few ``τ`` is forgotten, so that a change of mind,
    or noise believed too early, is undone in bounded time. The belief integrates the input
    of **every** tick of the tree, whether this node is ticked or not (the tree passes each
    tick's input to it first: :meth:`~phast.palette.blackboard.Blackboard.watch`).

    Ticked, it writes the most likely candidate to ``output`` and succeeds when that
    candidate's probability is at least ``confidence``.

    *How fast, with ideal input.* Held still, with full input ``u = ĝ*`` towards the true goal
    and every other candidate at least ``θ`` away from it as seen from the object,
    ``ℓ* − ℓ_g ≥ βτ(1 − cos θ)(1 − e^(−t/τ))``; the true goal's probability is at least
    ``c = confidence`` once that reaches ``L = ln((N − 1) c / (1 − c))`` for ``N``
    candidates, that is within ``T(θ) = −τ ln(1 − L / (βτ(1 − cos θ)))`` seconds
    (:func:`time_to_confidence_s`) — with the defaults (``β = 6``/s, ``τ = 6`` s,
    ``c = 0.8``) and three candidates 30° apart, 3.4 s; 45° apart, 1.3 s. A candidate
    closer to the line than ``L ≤ βτ(1 − cos θ)`` allows is never told apart from it.

    The belief's arithmetic is :mod:`phast.arith.belief` (the batch kernels' and the
    shared-autonomy baselines' too).
    """

    ID = "InferGoal"
    FEATURE = "confidence"
    UNIT = ""
    DOMAIN = (0.0, 1.0)
    POSE_FEATURE = False
    PORTS = (
        Port("object", "object", "the controlled object, whose motion the input commands"),
        Port("candidates", "objects", "the goals the user may mean, comma-separated"),
        Port("output", "blackboard", "blackboard entry for the most likely goal, e.g. {goal}"),
        Port("confidence", "float", "probability of the most likely goal needed to succeed",
             default=0.8, low=0.0, high=1.0),
        Port("rationality", "float", "evidence per second of full input towards a goal",
             unit="1/s", default=6.0, low=0.0, high=100.0, low_open=True),
        Port("memory", "float", "time constant over which old evidence is forgotten",
             unit="s", default=6.0, low=0.0, high=3600.0, low_open=True),
    )

    @property
    def op(self) -> str:
        return "ge"

    @property
    def value(self) -> float:
        return float(self.params["confidence"])

    @property
    def key(self) -> str:
        return str(blackboard_key(self.params["output"]))

    def candidates(self) -> tuple[str, ...]:
        return tuple(self.params["candidates"])

    def feature_key(self) -> str:
        return f"{self.FEATURE}({self.params['output']})"

    def describe(self) -> str:
        return (f"InferGoal({self.params['object']} → {self.params['output']} among "
                f"{', '.join(self.candidates())}) ≥ {self.value:g}")

    def explain(self, world: World, board: Blackboard | None = None) -> str:
        """``cup_a p 0.91 ≥ 0.80 ✓``: what the tree's goal inference believes now."""
        if board is None or self.key not in board.beliefs:
            return f"{self.params['output']}: no belief yet"
        belief = board.belief(self.key)
        name = max(belief, key=lambda k: belief[k])
        p = belief[name]
        mark = "✓" if p >= self.value else "✗"
        return f"{name} p {p:.2f} ≥ {self.value:.2f} {mark}"

    def measure(self, world: World, board: Blackboard | None = None) -> Callable[[], float]:
        """The most likely candidate's probability now; reading it writes ``output``."""
        board = board if board is not None else Blackboard()
        obj = world.get(str(self.params["object"]))
        names = self.candidates()
        cands = [world.get(c) for c in names]
        if obj in cands:
            raise NodeError(f"{self.ID} {self.name!r}: the object {obj.name!r} is one of its own "
                            "candidates")
        key = self.key
        entry = board.entry(key)
        n = len(cands)
        if n > MAX_GOALS:
            raise NodeError(f"{self.ID} {self.name!r} weighs {n} candidates (at most {MAX_GOALS})")
        beta = float(self.params["rationality"])
        tau = float(self.params["memory"])
        belief = BELIEF.new()
        belief_start(belief, n)
        board.beliefs.setdefault(key, (names, belief.probs))

        def update(u: Sequence[float], dt: float) -> None:
            belief_update(belief, obj.pose.position, [c.pose.position for c in cands], n, u, dt,
                          beta, tau)

        board.watch(update)

        def confidence() -> float:
            j = belief.best
            entry.value = cands[j]
            return belief.probs[j]

        return confidence


def time_to_confidence_s(separation_deg: float, candidates: int, confidence: float = 0.8,
                         rationality: float = 6.0, memory_s: float = 6.0) -> float:
    """``T(θ)`` of :class:`InferGoal`: the longest time ideal input takes to make the true
    goal's probability reach ``confidence`` with every other candidate ``separation_deg``
    away from it (``inf`` if it never does)."""
    if candidates < 2:
        return 0.0
    need = math.log((candidates - 1) * confidence / (1.0 - confidence)) if confidence < 1 \
        else math.inf
    if need <= 0.0:
        return 0.0
    full = rationality * memory_s * (1.0 - math.cos(math.radians(separation_deg)))
    if need >= full:
        return math.inf
    return -memory_s * math.log(1.0 - need / full)
