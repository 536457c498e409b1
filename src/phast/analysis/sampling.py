"""Sampling the world for conditions the analysis cannot reason about exactly.

A user-registered :class:`~phast.palette.base.Condition` that is not a
:class:`~phast.palette.base.ThresholdCondition` is a black box: the analysis moves the
controlled object through many poses around the objects the tree names (distance to them
uniform up to a radius beyond the largest distance threshold, tilt uniform in 0–180°, random
heading), evaluates every such condition and every feature in each pose, and draws its
conclusions from those states. Findings that rest on samples are labelled approximate.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass

from phast.analysis.features import FeatureSpace, condition_feature_id, is_threshold
from phast.geometry import Pose, Vec3, quat_from_axis_angle, quat_mul
from phast.palette.base import Condition, NodeError, ThresholdCondition, compile_node
from phast.palette.blackboard import Blackboard
from phast.palette.goals import InferGoal
from phast.palette.ports import blackboard_key
from phast.tree import PhastTree
from phast.world import EE, World, WorldError


class SamplingError(ValueError):
    """The world cannot be sampled for this tree (it lacks an object the tree names)."""


@dataclass(frozen=True)
class SampledState:
    """One sampled state: the feature values and the truth of every opaque condition."""

    point: tuple[float, ...]
    holds: dict[int, bool]  # id(condition) -> whether it held
    position: Vec3
    tilt_deg: float


def _board(tree: PhastTree, world: World) -> Blackboard:
    """A blackboard whose entries hold the first candidate of the goal inference writing them
    (a sampled state takes the entry as written, docs/design.md §5)."""
    board = Blackboard()
    for phase in tree.phases:
        for node in [*phase.conditions, *phase.scans]:
            if isinstance(node, InferGoal) and world.has(node.candidates()[0]):
                board.entry(node.key).value = world.get(node.candidates()[0])
    return board


def _uniform(rng: random.Random, lo: float, hi: float) -> Callable[[], float]:
    return lambda: lo + (hi - lo) * rng.random()


def _measures(tree: PhastTree, space: FeatureSpace, world: World,
              rng: random.Random) -> list[Callable[[], float]]:
    by_id: dict[str, ThresholdCondition] = {}
    for phase in tree.phases:
        for cond in phase.conditions:
            if is_threshold(cond):
                assert isinstance(cond, ThresholdCondition)
                by_id.setdefault(condition_feature_id(cond), cond)
    board = _board(tree, world)
    out: list[Callable[[], float]] = []
    for f in space:
        tc = by_id.get(f.id)
        if tc is not None and not tc.POSE_FEATURE:
            out.append(_uniform(rng, f.domain.lo, f.domain.hi))
        elif tc is not None:
            problems = tc.check_world(world)
            if problems:
                raise SamplingError(f"{tc.ID} {tc.name!r}: " + "; ".join(problems))
            try:
                out.append(tc.measure_with(world, board))
            except (NodeError, WorldError) as exc:
                raise SamplingError(f"{tc.ID} {tc.name!r}: {exc}") from None
        elif f.name == "distance" and len(f.objects) == 2:
            a, b = (board.get(k) or o if (k := blackboard_key(o)) else o for o in f.objects)
            for name in (a, b):
                if not world.has(name):
                    raise SamplingError(f"the world has no object {name!r}")
            out.append(_distance(world, a, b))
        else:
            raise SamplingError(f"cannot measure {f.key} in the world")
    return out


def _distance(world: World, a: str, b: str) -> Callable[[], float]:
    return lambda: world.distance_m(a, b)


def opaque_conditions(tree: PhastTree) -> list[Condition]:
    return [c for p in tree.phases for c in p.conditions if not is_threshold(c)]


def sample_world(tree: PhastTree, space: FeatureSpace, world: World, n: int = 4000,
                 seed: int = 0) -> list[SampledState]:
    """``n`` states of ``world`` with the controlled object moved around; the world is
    restored afterwards."""
    rng = random.Random(seed)
    measures = _measures(tree, space, world, random.Random(seed + 1))
    board = _board(tree, world)
    opaque: list[tuple[int, Callable[[], bool]]] = []
    for cond in opaque_conditions(tree):
        try:
            opaque.append((id(cond), compile_node(cond, world, board)))
        except (NodeError, WorldError) as exc:
            raise SamplingError(f"{cond.ID} {cond.name!r}: {exc}") from None
    controlled = world.controlled
    named = {o for p in tree.phases for node in [*p.conditions, *p.scans] for o in node.objects()
             if blackboard_key(o) is None}
    others = [world.get(o).pose.position for o in sorted(named)
              if o not in (controlled, EE) and world.has(o)]
    if others:
        centre = tuple(sum(p[i] for p in others) / len(others) for i in range(3))
    else:
        centre = world.get(controlled).pose.position
    dmax = max([t for f in space if f.name == "distance" for t in f.thresholds] or [0.5])
    radius = max(1.0, 2.0 * dmax)
    saved = world.snapshot()
    out = []
    try:
        for _ in range(n):
            r = radius * rng.random()
            z = 2.0 * rng.random() - 1.0
            phi = 2.0 * math.pi * rng.random()
            s = math.sqrt(max(0.0, 1.0 - z * z))
            pos = (centre[0] + r * s * math.cos(phi), centre[1] + r * s * math.sin(phi),
                   centre[2] + r * z)
            tilt = math.pi * rng.random()
            q = quat_mul(quat_from_axis_angle((0.0, 0.0, 1.0), 2.0 * math.pi * rng.random()),
                         quat_mul(quat_from_axis_angle((1.0, 0.0, 0.0), tilt),
                                  quat_from_axis_angle((0.0, 0.0, 1.0),
                                                       2.0 * math.pi * rng.random())))
            pose = Pose(pos, q)
            if controlled == EE or world.grasped == controlled:
                world.set_ee_pose(world.ee_command_for(pose))
            else:
                world.get(controlled).pose = pose
            point = tuple(float(m()) for m in measures)
            holds = {k: bool(fn()) for k, fn in opaque}
            out.append(SampledState(point, holds, pos, math.degrees(tilt)))
    finally:
        world.restore(saved)
    return out
