"""Shared parts of the tick benchmarks: the benchmark trees, the three engines, the timer.

Every engine ticks the same tree with the same leaf callables (docs/design.md §9):

* ``phast``: :class:`phast.tree.CompiledTree`, ticked with :meth:`~CompiledTree.tick`.
* ``py_trees``: the :func:`phast.formats.py_trees.to_py_trees` export (``memory=False``
  composites), ticked with ``root.tick_once()`` after resetting the composed pose.
* ``behaviortreepy``: BehaviorTree.CPP 4.8 with Python leaves, one registered node type per
  leaf closing over its callable, in a ``ReactiveFallback`` of ``ReactiveSequence``\\ s built
  from an XML string, ticked with ``tick_exactly_once()``.

A leaf callable is a Condition ``() -> bool`` or an Action (SCAN) ``(pose, u, dt) -> pose``;
the Actions of a tick compose the pose, starting from the controlled object's current pose.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from phast import geometry as g
from phast.formats.btcpp import read_tree
from phast.formats.py_trees import to_py_trees
from phast.geometry import Pose
from phast.palette.base import ConditionFn, ScanFn
from phast.scene import load_scene
from phast.tree import CompiledTree
from phast.world import World

ROOT = Path(__file__).resolve().parents[1]
ACTIVITIES = ROOT / "activities"

IMPLS = ("phast", "py_trees", "behaviortreepy")
TREES = ("bare", "pour")
DT = 0.01  # 100 Hz

Phases = list[tuple[str, list[ConditionFn], list[ScanFn]]]
Tick = Callable[[], object]


# --- the benchmark trees ---------------------------------------------------------------------


def cond_true() -> bool:
    return True


def cond_false() -> bool:
    return False


def act(pose: Pose, u: Sequence[float], dt: float) -> Pose:
    return pose


@dataclass
class Case:
    """A benchmark tree: its phases (leaf callables), the world they read, and the input."""

    name: str
    world: World
    phases: Phases
    u: tuple[float, ...]
    dt: float = DT
    compiled: CompiledTree | None = None

    def phast(self) -> CompiledTree:
        if self.compiled is None:
            self.compiled = CompiledTree(self.phases, self.world, root_name=self.name)
        return self.compiled


def bare_case() -> Case:
    """A Fallback of three Sequences of two Conditions and one Action, trivial leaves.

    The first two Sequences fail on their second Condition; the third succeeds.
    """
    phases: Phases = [
        ("s0", [cond_true, cond_false], [act]),
        ("s1", [cond_true, cond_false], [act]),
        ("s2", [cond_true, cond_true], [act]),
    ]
    return Case("bare", load_scene().build_world(), phases, (0.0, 0.0, 0.0))


def pour_world(distance_m: float = 0.15, tilt_deg: float = 45.0) -> tuple[World, tuple[float, ...]]:
    """The default scene with the bottle ``distance_m`` from the cup, tilted towards it.

    The bottle is placed on the horizontal line from the cup towards its start position, at
    rim height; returns the world and an input pushing towards the cup (so RotateAbout pours).
    """
    world = load_scene().build_world()
    cup = world.pose_of("cup").position
    start = world.pose_of("bottle").position
    h = g.horizontal_unit(cup, start)
    assert h is not None
    pos = (cup[0] + distance_m * h[0], cup[1] + distance_m * h[1], cup[2])
    axis = (h[1], -h[0], 0.0)  # z × (−h): tips the top towards the cup
    q = g.quat_from_axis_angle(axis, math.radians(tilt_deg))
    world.set_ee_pose(world.ee_command_for(Pose(pos, q)))
    return world, (-0.8 * h[0], -0.8 * h[1], 0.0)


def pour_case() -> Case:
    """``pour_paper`` with the palette's leaves, bottle 0.15 m from the cup and tilted 45°."""
    world, u = pour_world()
    compiled = read_tree(ACTIVITIES / "pour_paper.xml").compile(world)
    phases: Phases = [(name, list(conds), list(scans))
                      for (_, _, conds, scans), name in zip(compiled._phases, compiled.phase_names,
                                                            strict=True)]
    return Case("pour", world, phases, u, compiled=compiled)


CASES: dict[str, Callable[[], Case]] = {"bare": bare_case, "pour": pour_case}


# --- engines: each returns a zero-argument tick and a function giving the composed pose ------


Engine = tuple[Tick, Callable[[], Pose]]


def phast_engine(case: Case) -> Engine:
    tree = case.phast()
    u, dt = case.u, case.dt

    def tick() -> object:
        return tree.tick(u, dt)

    def pose() -> Pose:
        return tree.tick(u, dt).pose

    return tick, pose


def py_trees_engine(case: Case) -> Engine:
    exported = to_py_trees(case.phast(), case.u, case.dt)
    root, binding = exported.root, exported.binding
    begin = binding.begin

    def tick() -> object:
        begin()
        root.tick_once()
        return binding.pose

    def pose() -> Pose:
        tick()
        return binding.pose

    return tick, pose


class _Pose:
    __slots__ = ("value",)

    def __init__(self, value: Pose) -> None:
        self.value = value


def behaviortreepy_engine(case: Case) -> Engine:
    """BT.CPP 4.8 via behaviortreepy: Python nodes cannot declare ports, so every leaf gets its
    own node ID (``P<phase>C<j>`` for Conditions, ``P<phase>S<j>`` for SCANs) whose callback
    closes over the leaf callable."""
    import behaviortreepy as bt

    success, failure = bt.NodeStatus.SUCCESS, bt.NodeStatus.FAILURE
    obj = case.world.get(case.world.controlled)
    state = _Pose(obj.pose)
    u, dt = case.u, case.dt
    factory = bt.BehaviorTreeFactory()
    lines = [f'<root BTCPP_format="4" main_tree_to_execute="{case.name}">',
             f'<BehaviorTree ID="{case.name}">',
             f"<ReactiveFallback name={quoteattr(case.name)}>"]
    for k, (name, conds, scans) in enumerate(case.phases):
        lines.append(f"<ReactiveSequence name={quoteattr(name)}>")
        for j, cond in enumerate(conds):
            def condition(node: object, cond: ConditionFn = cond) -> object:
                return success if cond() else failure

            factory.register_simple_condition(f"P{k}C{j}", condition)
            lines.append(f'<P{k}C{j} name="P{k}C{j}"/>')
        for j, scan in enumerate(scans):
            def action(node: object, scan: ScanFn = scan) -> object:
                state.value = scan(state.value, u, dt)
                return success

            factory.register_simple_action(f"P{k}S{j}", action)
            lines.append(f'<P{k}S{j} name="P{k}S{j}"/>')
        lines.append("</ReactiveSequence>")
    lines += ["</ReactiveFallback>", "</BehaviorTree>", "</root>"]
    tree = factory.create_tree_from_text("\n".join(lines))
    tick_bt = tree.tick_exactly_once

    def tick() -> object:
        state.value = obj.pose
        return tick_bt()

    def pose() -> Pose:
        tick()
        return state.value

    tick.keep_alive = (factory, tree)  # type: ignore[attr-defined]
    return tick, pose


ENGINES: dict[str, Callable[[Case], Engine]] = {
    "phast": phast_engine,
    "py_trees": py_trees_engine,
    "behaviortreepy": behaviortreepy_engine,
}


# --- timing ----------------------------------------------------------------------------------


def time_ticks(tick: Tick, ticks: int, warmup: int) -> list[int]:
    """Nanoseconds of each of ``ticks`` calls of ``tick()``, after ``warmup`` untimed calls."""
    for _ in range(warmup):
        tick()
    gc.collect()
    clock = time.perf_counter_ns
    out = [0] * ticks
    for i in range(ticks):
        t0 = clock()
        tick()
        out[i] = clock() - t0
    return out


def summarize(samples_ns: list[int]) -> dict[str, float | int]:
    """``{"median_us", "p99_us", "ticks"}`` (nearest-rank percentiles)."""
    s = sorted(samples_ns)
    n = len(s)

    def rank(q: float) -> float:
        return s[max(0, math.ceil(q * n) - 1)] / 1000.0

    return {"median_us": round(rank(0.5), 3), "p99_us": round(rank(0.99), 3), "ticks": n}
