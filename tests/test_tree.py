"""Tick semantics of PHAST trees (docs/design.md §3)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phast import geometry as g
from phast.bt import Status, reset, trace
from phast.formats.btcpp import read_tree
from phast.palette import Direct, Distance, ProjectToLine, RotateAbout, Tilt
from phast.scene import load_scene
from phast.tree import CompiledTree, Phase, PhastTree, TreeError

ACTIVITIES = Path(__file__).resolve().parents[1] / "activities"

S, F, N = int(Status.SUCCESS), int(Status.FAILURE), int(Status.NOT_TICKED)


def place(world, distance_m, tilt_deg):
    """Put the bottle ``distance_m`` from the cup (horizontally, at rim height) tilted towards it."""
    cup = world.pose_of("cup").position
    pos = (cup[0] + distance_m, cup[1], cup[2])
    q = g.quat_from_axis_angle((0.0, -1.0, 0.0), math.radians(tilt_deg))
    world.get("bottle").pose = g.Pose(pos, q)


def test_first_phase_whose_conditions_hold_is_active(world, pour_paper_path):
    tree = read_tree(pour_paper_path).compile(world)
    names = [n.name for n in tree.nodes]
    place(world, 0.15, 45.0)
    t = tree.tick((-1.0, 0.0, 0.0), 0.01)
    assert tree.phase_name(t.active) == "rotate_base"
    st = dict(zip(names, t.statuses, strict=True))
    assert st["pour"] == S
    assert st["translate"] == F and st["near_cup"] == S and st["not_too_close"] == F
    assert st["project_to_cup"] == N  # skipped: its phase failed first
    assert st["rotate_base"] == S and st["tilted"] == S and st["close"] == S
    assert st["rotate_about_base"] == S
    assert st["rotate_neck"] == N and st["upright"] == N and st["rotate_about_neck"] == N


def test_no_active_phase_holds_the_current_pose(world, pour_paper_path):
    tree = read_tree(pour_paper_path).compile(world)
    place(world, 0.8, 60.0)  # the paper's hole: far and tilted
    before = world.pose_of("bottle")
    t = tree.tick((1.0, 1.0, 1.0), 0.01)
    assert t.held and t.active == -1
    assert t.pose == before
    assert t.command == world.ee_command_for(before)
    assert t.statuses[0] == F
    phases = [n.slot for n in tree.nodes if n.kind == "phase"]
    assert all(t.statuses[i] == F for i in phases)
    scans = [n.slot for n in tree.nodes if n.kind == "scan"]
    assert all(t.statuses[i] == N for i in scans)


def test_scans_compose_in_order(world):
    """Each SCAN receives the pose the previous one produced."""
    tree = PhastTree("T", [Phase("both", [], [
        Direct(object="bottle", speed=0.1),
        RotateAbout(object="bottle", point="base", target="cup", rate=30.0),
    ])])
    compiled = tree.compile(world)
    u = g.horizontal_unit(world.pose_of("bottle").position, world.pose_of("cup").position)
    t = compiled.tick(u, 0.1)
    direct = Direct(object="bottle", speed=0.1).compile(world)
    rotate = RotateAbout(object="bottle", point="base", target="cup", rate=30.0).compile(world)
    expected = rotate(direct(world.pose_of("bottle"), u, 0.1), u, 0.1)
    assert t.pose == expected
    assert t.statuses == [S, S, S, S]


def test_phase_without_conditions_is_always_active(world):
    tree = PhastTree("T", [Phase("free", [], [Direct(object="bottle")])]).compile(world)
    t = tree.tick((0.0, 0.0, 1.0), 0.5)
    assert t.active == 0
    assert t.pose.position[2] == pytest.approx(world.pose_of("bottle").position[2] + 0.05)


def test_command_goes_through_the_grasp_offset(world):
    offset = g.Pose((0.0, 0.0, 0.05), g.quat_from_axis_angle((1.0, 0.0, 0.0), 0.3))
    world.grasp_offset = offset
    world.set_ee_pose(world.ee_pose)
    tree = PhastTree("T", [Phase("free", [], [Direct(object="bottle")])]).compile(world)
    t = tree.tick((1.0, 0.0, 0.0), 0.1)
    # Applying the commanded EE pose puts the bottle where the SCAN wanted it.
    world.set_ee_pose(t.command)
    assert world.pose_of("bottle").position == pytest.approx(t.pose.position, abs=1e-12)


def test_tick_does_not_move_the_world(world, pour_path):
    tree = read_tree(pour_path).compile(world)
    before = world.snapshot()
    tree.tick((1.0, 0.0, 0.0), 0.01)
    assert world.snapshot() == before


def test_structural_rules_in_python():
    with pytest.raises(TreeError, match="no SCAN"):
        PhastTree("T", [Phase("p", [Tilt(object="bottle", op="lt", value=3)], [])])
    with pytest.raises(TreeError, match="twice"):
        PhastTree("T", [Phase("p", [], [Direct(object="bottle")]),
                        Phase("p", [], [Direct(object="bottle")])])


def test_compiled_tree_from_plain_callables(world):
    calls = []
    tree = CompiledTree([
        ("a", [lambda: False], [lambda p, u, dt: calls.append("a") or p]),
        ("b", [lambda: True, lambda: True], [lambda p, u, dt: calls.append("b") or p]),
    ], world)
    t = tree.tick((0.0, 0.0, 0.0), 0.01)
    assert t.active == 1 and calls == ["b"]
    assert [n.kind for n in tree.nodes] == ["root", "phase", "condition", "scan", "phase",
                                            "condition", "condition", "scan"]
    assert t.statuses == [S, F, F, N, S, S, S, S]


@settings(max_examples=150, deadline=None)
@given(
    distance=st.floats(0.0, 1.2),
    tilt=st.floats(0.0, 180.0),
    u=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
    which=st.sampled_from(["pour_paper.xml", "pour.xml"]),
)
def test_compiled_tick_equals_reference_engine(distance, tilt, u, which):
    """The flat compiled tick gives the statuses and pose of a plain reactive BT."""
    world = load_scene().build_world()
    place(world, distance, tilt)
    compiled = read_tree(ACTIVITIES / which).compile(world)
    t = compiled.tick(u, 0.01)
    root, pose = compiled.to_reference(u, 0.01)
    reset(root)
    status = root.tick()
    assert [int(s) for s in trace(root)] == t.statuses
    assert (status == Status.SUCCESS) == (t.active >= 0)
    assert pose() == t.pose


def test_pour_is_a_full_partition(world, pour_path):
    """The corrected tree has an active phase everywhere on the distance × tilt plane."""
    tree = read_tree(pour_path).compile(world)
    for d in [0.0, 0.1, 0.2, 0.35, 0.5, 0.5001, 0.8, 2.0]:
        for tilt in [0.0, 15.0, 30.0, 30.01, 60.0, 120.0, 180.0]:
            place(world, d, tilt)
            assert tree.tick((0.0, 0.0, 0.0), 0.01).active >= 0, (d, tilt)


def test_paper_tree_tilts_far_from_the_cup(world, pour_paper_path):
    """The paper's flaw (docs/design.md §1 errata): far and upright, rotate_neck is active."""
    tree = read_tree(pour_paper_path).compile(world)
    assert world.distance_m("bottle", "cup") > 0.5
    u = g.horizontal_unit(world.pose_of("bottle").position, world.pose_of("cup").position)
    t = tree.tick(u, 0.1)
    assert tree.phase_name(t.active) == "rotate_neck"
    assert g.tilt_rad(t.pose.quat) > 0.0


def test_unused_scans_compile(world):
    ProjectToLine(object="bottle", target="cup").compile(world)
    Distance(a="ee", b="cup", op="lt", value=1.0).compile(world)


def test_reference_engine_starts_each_tick_from_the_current_pose(world, pour_path):
    compiled = read_tree(pour_path).compile(world)
    root, pose = compiled.to_reference((1.0, 0.0, 0.0), 0.1)
    results = []
    for _ in range(2):
        reset(root)
        root.tick()
        results.append(pose())
    assert results[0] == results[1] == compiled.tick((1.0, 0.0, 0.0), 0.1).pose
