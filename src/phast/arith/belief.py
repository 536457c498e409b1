"""The goal belief: which of several candidates the user's input heads for (docs/design.md §5).

Maximum-entropy inverse optimal control over the input, the predictor of Dragan & Srinivasa
("A policy-blending formalism for shared control", IJRR 2013) as Javdani et al. use it for
shared autonomy ("Shared autonomy via hindsight optimization", RSS 2015); the palette's
``InferGoal`` derives it. Every tick, with ``ĝ`` the unit vector from the controlled object
to candidate ``g``:

    ``ℓ_g ← e^(−dt/τ) ℓ_g + β · dt · (u[0:3] · ĝ)``,  ``P(g) = exp(ℓ_g) / Σ_h exp(ℓ_h)``

``β`` the rationality (1/s), ``τ`` the memory (s). The most likely goal is the first of
equals. ``InferGoal`` and the shared-autonomy baselines (``blend``, ``auto``) keep a
:data:`BELIEF` record each and call :func:`belief_update`.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.records import F8, I8, RecordType, field

MAX_GOALS = 8
"""Candidate goals a belief weighs at most."""

BELIEF = RecordType("Belief", [
    field("logits", F8, MAX_GOALS), field("probs", F8, MAX_GOALS), field("best", I8),
    field("dt", default=-1.0), field("decay", default=1.0),
], "A goal belief: the log-posteriors and probabilities of the candidates, the most likely "
   "(an index), the period its decay was computed for and the decay.")


@jitable
def belief_start(b: Any, n: int) -> None:
    """A belief over ``n`` candidates with nothing seen yet: uniform."""
    for i in range(MAX_GOALS):
        b.logits[i] = 0.0
        b.probs[i] = 1.0 / n if i < n else 0.0
    b.best = 0
    b.dt = -1.0
    b.decay = 1.0


@jitable
def belief_update(b: Any, x: Any, goals: Any, n: int, u: Any, dt: float, rationality: float,
                  memory_s: float) -> None:
    """One tick of the belief ``b`` over the ``n`` candidates at ``goals[i]`` (positions) for
    the controlled object at ``x`` and the input ``u`` (module docstring)."""
    if dt != b.dt:
        b.dt = dt
        b.decay = math.exp(-dt / memory_s)
    decay = b.decay
    k = rationality * dt
    top = -math.inf
    logits = b.logits
    for i in range(n):
        g = goals[i]
        gx = g[0] - x[0]
        gy = g[1] - x[1]
        gz = g[2] - x[2]
        d = math.sqrt(gx * gx + gy * gy + gz * gz)
        toward = (u[0] * gx + u[1] * gy + u[2] * gz) / d if d > 1e-9 else 0.0
        v = decay * logits[i] + k * toward
        logits[i] = v
        if v > top:
            top = v
    probs = b.probs
    total = 0.0
    for i in range(n):
        e = math.exp(logits[i] - top)
        probs[i] = e
        total += e
    best = 0
    pb = -1.0
    for i in range(n):
        p = probs[i] / total
        probs[i] = p
        if p > pb:
            best = i
            pb = p
    b.best = best
