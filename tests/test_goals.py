"""InferGoal and blackboard ports (phast.palette.goals, phast.palette.blackboard)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast.geometry import IDENTITY_QUAT, Pose
from phast.palette import Blackboard, InferGoal, NodeError, ProjectToLine, time_to_confidence_s
from phast.tree import Phase, PhastTree
from phast.world import World, WorldObject

CUPS = ("cup_a", "cup_b", "cup_c")


def world(angles_deg=(-60.0, 0.0, 60.0), r=0.5) -> World:
    cups = [WorldObject(name, Pose((r * math.cos(math.radians(a)), r * math.sin(math.radians(a)),
                                    0.0), IDENTITY_QUAT))
            for name, a in zip(CUPS, angles_deg, strict=True)]
    return World([WorldObject("bottle", Pose((0, 0, 0), IDENTITY_QUAT)), *cups],
                 grasped="bottle")


def infer(**ports) -> InferGoal:
    return InferGoal(object="bottle", candidates=",".join(CUPS), output="{goal}", **ports)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)), min_size=1,
                max_size=60),
       st.floats(0.1, 50.0), st.floats(0.1, 100.0), st.sampled_from([0.001, 0.01, 0.1]))
def test_the_probabilities_sum_to_one(inputs, beta, tau, dt):
    w = world()
    board = Blackboard()
    infer(rationality=beta, memory=tau).compile(w, board)
    for u in inputs:
        for watch in board.watchers:
            watch(u, dt)
        probs = board.belief("goal").values()
        assert sum(probs) == pytest.approx(1.0, abs=1e-9)
        assert all(0.0 <= p <= 1.0 for p in probs)


@settings(max_examples=100, deadline=None)
@given(st.floats(-180.0, 180.0), st.floats(35.0, 120.0), st.integers(0, 2),
       st.floats(0.3, 0.9))
def test_with_ideal_input_it_names_the_true_goal_within_the_stated_time(base, gap, true, conf):
    """Held still, with full input towards the true goal, every other candidate at least
    ``gap`` degrees away: the true goal is named with probability ``confidence`` within
    ``time_to_confidence_s`` (plus one tick)."""
    angles = (base - gap, base, base + gap)
    w = world(angles)
    board = Blackboard()
    cond = infer(confidence=conf).compile(w, board)
    goal = w.get(CUPS[true]).pose.position
    n = math.hypot(goal[0], goal[1])
    u = (goal[0] / n, goal[1] / n, 0.0)
    limit = time_to_confidence_s(gap, 3, conf)  # the nearest other candidate is gap away
    assert math.isfinite(limit)
    dt = 0.01
    ticks = 0
    while True:
        for watch in board.watchers:
            watch(u, dt)
        ticks += 1
        if cond():
            break
        assert ticks * dt <= limit + dt, (ticks * dt, limit)
    assert board.get("goal") == CUPS[true]


def test_the_stated_time_with_the_defaults():
    assert time_to_confidence_s(30.0, 3) == pytest.approx(3.38, abs=0.01)
    assert time_to_confidence_s(45.0, 3) == pytest.approx(1.32, abs=0.01)
    assert time_to_confidence_s(5.0, 3) == math.inf


def test_the_belief_sees_every_tick_and_a_scan_reads_the_goal_at_tick_time():
    """A tree whose first phase is never active still infers the goal: the belief
    integrates every tick's input; ProjectToLine reads {goal} when it runs."""
    w = world()
    far = InferGoal("sure", object="bottle", candidates="cup_a,cup_b,cup_c", output="{goal}",
                    confidence=0.99)
    tree = PhastTree("T", [
        Phase("confident", [far], [ProjectToLine("go", object="bottle", target="{goal}")]),
        Phase("unsure", [], [ProjectToLine("go2", object="bottle", target="{goal}")]),
    ])
    compiled = tree.compile(w)
    toward_c = (math.cos(math.radians(60)), math.sin(math.radians(60)), 0.0)
    for _ in range(50):
        tick = compiled.tick(toward_c, 0.01)
    assert compiled.board.get("goal") == "cup_c"
    assert tick.active in (0, 1)
    # The command moves along the line to cup_c.
    p = tick.pose.position
    assert p[1] / p[0] == pytest.approx(math.tan(math.radians(60)), rel=1e-6)


def test_an_empty_entry_leaves_the_pose_and_fails_conditions():
    from phast.palette import Distance
    w = world()
    board = Blackboard()
    scan = ProjectToLine(object="bottle", target="{goal}").compile(w, board)
    pose = w.get("bottle").pose
    assert scan(pose, (1.0, 0.0, 0.0), 0.01) is pose
    near = Distance(a="bottle", b="{goal}", op="lt", value=10.0).compile(w, board)
    far = Distance(a="bottle", b="{goal}", op="ge", value=0.0).compile(w, board)
    assert near() is False and far() is False
    board.entry("goal").value = w.get("cup_a")
    assert near() is True


def test_ports_that_cannot_be_entries():
    with pytest.raises(NodeError, match="cannot be a blackboard entry"):
        ProjectToLine(object="{me}", target="cup_a")
    with pytest.raises(NodeError, match="blackboard entry is written"):
        InferGoal(object="bottle", candidates="cup_a", output="goal")
    with pytest.raises(NodeError, match="own candidates"):
        InferGoal(object="bottle", candidates="bottle,cup_a", output="{g}").compile(world())
