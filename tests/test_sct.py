"""The SCT baseline: its state machine, its use of the palette, and authoring sizes."""

from __future__ import annotations

import itertools
import math
import random
from collections import Counter

import pytest

from phast.baselines import SCTController, State, StateMachine, Transition, pour_sct, tree_to_fsm
from phast.baselines.authoring import (
    banded_tree,
    edit_cost,
    fsm_elements,
    fsm_size,
    hover_phase,
    tree_elements,
    tree_size,
    with_phase,
)
from phast.baselines.fsm import HOLD_STATE, MachineError
from phast.baselines.registry import BASELINES, load_controller
from phast.baselines.sct import CLOSE_M, FAR_M, TILT_DEG, pour_hover_sct
from phast.bt.status import Status
from phast.formats.btcpp import read_tree
from phast.geometry import Pose, quat_from_axis_angle
from phast.palette import PALETTE, Direct, Distance, ProjectToLine, RotateAbout, Scan, Tilt
from phast.scene import load_scene
from phast.tree import Phase, PhastTree
from phast.world import World

S, F, N = int(Status.SUCCESS), int(Status.FAILURE), int(Status.NOT_TICKED)
PUSH = (1.0, 0.0, 0.0)
# Distances inside each band of pour.xml, whatever its thresholds.
FAR = FAR_M + 0.2
MID = 0.5 * (FAR_M + CLOSE_M)
NEAR = CLOSE_M - 0.03
TILTED = TILT_DEG + 10.0


def place(world: World, d: float, tilt_deg: float = 0.0) -> None:
    """Put the bottle ``d`` metres from the cup (level with its opening, on the −x side),
    tilted by ``tilt_deg`` about the horizontal axis perpendicular to bottle→cup."""
    cx, cy, cz = world.get("cup").pose.position
    q = quat_from_axis_angle((0.0, 1.0, 0.0), math.radians(tilt_deg))
    world.set_ee_pose(Pose((cx - d, cy, cz), q))


# --- the machine against the tree file ---------------------------------------------------------

def _thresholds(conds: list) -> set[tuple[str, float]]:
    return {(c.FEATURE, c.value) for c in conds}


def test_sct_uses_the_thresholds_and_scans_of_pour_xml(pour_path):
    tree = read_tree(pour_path)
    sct = pour_sct()
    tree_conds = [c for p in tree.phases for c in p.conditions]
    guards = [g for t in sct.transitions for g in t.guards]
    assert _thresholds(guards) == _thresholds(tree_conds)
    assert _thresholds(guards) == {
        ("distance", FAR_M), ("distance", CLOSE_M), ("tilt", TILT_DEG)}
    # One state per phase, running exactly the phase's SCANs (same types, same ports).
    assert sorted(s.name for s in sct.states) == sorted(p.name for p in tree.phases)
    for phase in tree.phases:
        state = sct.state(phase.name)
        assert [(type(s), s.params) for s in state.scans] == \
            [(type(s), s.params) for s in phase.scans]


def test_hand_written_sct_is_the_neighbour_machine_of_pour_xml(pour_path):
    """Written by hand, it is element for element what translating the tree with transitions
    between neighbouring regions gives."""
    tree = read_tree(pour_path)
    assert fsm_elements(pour_sct()) == fsm_elements(tree_to_fsm(tree, "adjacent"))
    hover = with_phase(tree, hover_phase(), before="tip")
    assert fsm_elements(pour_hover_sct()) == fsm_elements(tree_to_fsm(hover, "adjacent"))


def test_every_state_runs_palette_scans():
    for machine in (pour_sct(), pour_hover_sct()):
        for state in machine.states:
            assert state.scans
            for scan in state.scans:
                assert isinstance(scan, Scan)
                assert PALETTE.get(scan.ID) is type(scan)
                assert isinstance(scan, (Direct, ProjectToLine, RotateAbout))
        for t in machine.transitions:
            assert t.guards and all(isinstance(g, (Distance, Tilt)) for g in t.guards)


@pytest.mark.parametrize(("d", "tilt", "phase"), [
    (FAR, 0.0, "free_motion"), (MID, 0.0, "approach"), (NEAR, 0.0, "tip"),
    (NEAR, TILTED, "pour"), (MID, TILTED, "pour"),
])
def test_sct_moves_the_bottle_like_the_tree_in_each_phase(pour_path, d, tilt, phase):
    """Same SCAN closures: once in the state the tree would choose, the same pose command."""
    tree_world = load_scene().build_world()
    sct_world = load_scene().build_world()
    place(tree_world, d, tilt)
    place(sct_world, d, tilt)
    compiled = read_tree(pour_path).compile(tree_world)
    machine = pour_sct().compile(sct_world)
    for _ in range(3):  # at most one transition per tick: let the machine get there
        machine.tick((0.0, 0.0, 0.0), 0.01)
    assert machine.state_name == phase
    u = (0.6, -0.3, 0.2)
    a = compiled.tick(u, 0.01)
    b = machine.tick(u, 0.01)
    assert compiled.phase_names[a.active] == phase == machine.phase_names[b.active]
    assert a.pose == b.pose
    assert a.command == b.command


# --- transitions -------------------------------------------------------------------------------

def test_guarded_transitions_along_a_pour(world):
    m = pour_sct().compile(world)
    assert m.state_name == "free_motion"
    place(world, FAR)
    assert m.phase_names[m.tick(PUSH, 0.01).active] == "free_motion"
    place(world, MID)
    tick = m.tick(PUSH, 0.01)
    assert m.state_name == "approach" and m.phase_names[tick.active] == "approach"
    place(world, NEAR)
    m.tick(PUSH, 0.01)
    assert m.state_name == "tip"
    place(world, NEAR, TILTED)
    m.tick(PUSH, 0.01)
    assert m.state_name == "pour"
    place(world, NEAR, TILT_DEG - 2.0)
    m.tick(PUSH, 0.01)
    assert m.state_name == "tip"
    place(world, MID, TILT_DEG - 2.0)
    m.tick(PUSH, 0.01)
    assert m.state_name == "approach"
    place(world, FAR, 0.0)
    m.tick(PUSH, 0.01)
    assert m.state_name == "free_motion"
    assert m.transitions_fired == 6
    m.reset()
    assert m.state_name == "free_motion" and m.transitions_fired == 0


def test_at_most_one_transition_per_tick(world, pour_path):
    """The tree jumps straight to tip; the machine needs two transitions, one per tick."""
    place(world, NEAR)
    tree = read_tree(pour_path).compile(world)
    m = pour_sct().compile(world)
    assert tree.phase_names[tree.tick(PUSH, 0.01).active] == "tip"
    assert m.phase_names[m.tick(PUSH, 0.01).active] == "approach"
    assert m.phase_names[m.tick(PUSH, 0.01).active] == "tip"


def test_the_state_is_kept_between_ticks(world, pour_path):
    """Memory is the structural difference: without a way back from tip, the machine stays in
    tip where the memoryless tree returns to approach."""
    full = pour_sct()
    pruned = StateMachine("pruned", full.states,
                          [t for t in full.transitions if t.name != "tip->approach"])
    m = pruned.compile(world)
    tree = read_tree(pour_path).compile(world)
    for d in (MID, NEAR):
        place(world, d)
        m.tick(PUSH, 0.01)
    assert m.state_name == "tip"
    place(world, MID)
    assert tree.phase_names[tree.tick(PUSH, 0.01).active] == "approach"
    for _ in range(3):
        assert m.phase_names[m.tick(PUSH, 0.01).active] == "tip"


def test_statuses_and_nodes(world):
    m = pour_sct().compile(world)
    kinds = Counter(n.kind for n in m.nodes)
    assert kinds == {"root": 1, "phase": 4, "condition": 14, "scan": 4}
    place(world, MID)
    tick = m.tick(PUSH, 0.01)
    st = tick.statuses
    by_name = {n.name: n.slot for n in m.nodes}
    assert st[0] == S
    assert st[by_name["approach"]] == S
    assert st[by_name["free_motion"]] == N  # left this tick: only the current state is marked
    assert st[by_name["free_motion->pour:near_cup"]] == S
    assert st[by_name["free_motion->pour:tilted"]] == F
    assert st[by_name["free_motion->approach:near_cup"]] == S
    assert st[by_name["free_motion->approach:upright"]] == S
    assert st[by_name["project_to_cup"]] == S
    assert st[by_name["move_freely"]] == N
    assert st[by_name["approach->tip:close"]] == N  # not the current state's transitions
    assert len(st) == len(m.nodes)


def test_machine_structure_errors():
    s = State("a", [])
    with pytest.raises(MachineError, match="unknown state"):
        StateMachine("m", [s], [Transition("a", "b")])
    with pytest.raises(MachineError, match="used twice"):
        StateMachine("m", [s, State("a", [])], [])
    with pytest.raises(MachineError, match="initial"):
        StateMachine("m", [s], [], initial="zzz")
    with pytest.raises(MachineError, match="own state"):
        StateMachine("m", [s], [Transition("a", "a")])


def test_a_state_without_scans_holds(world):
    m = StateMachine("m", [State("wait", [])], []).compile(world)
    before = world.get("bottle").pose
    tick = m.tick(PUSH, 0.01)
    assert tick.active == -1 and tick.held and m.phase_names == []
    assert tick.pose == before


def test_registered_as_an_assisted_baseline(world):
    assert BASELINES.get("sct") is SCTController
    ctrl = load_controller("sct")
    assert ctrl.name == "sct" and ctrl.interface == "assisted"
    policy = ctrl.bind(world)
    assert policy.phase_names == ["free_motion", "approach", "tip", "pour"]


# --- translation of trees ----------------------------------------------------------------------

def _random_state(rng: random.Random, world: World) -> None:
    place(world, rng.choice([rng.uniform(0.0, 0.8), rng.choice([FAR_M, CLOSE_M, 0.2, 0.5])]),
          rng.choice([rng.uniform(0.0, 120.0), rng.choice([TILT_DEG, 30.0])]))


@pytest.mark.parametrize("name", ["pour.xml", "pour_paper.xml"])
def test_complete_translation_matches_the_tree_on_every_tick(name, pour_path, world):
    """Whatever the world does between ticks (random jumps, thresholds hit exactly)."""
    tree = read_tree(pour_path.parent / name)
    compiled = tree.compile(world)
    machine = tree_to_fsm(tree, "complete").compile(world)
    rng = random.Random(7)
    for _ in range(400):
        _random_state(rng, world)
        u = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1))
        a = compiled.tick(u, 0.01)
        b = machine.tick(u, 0.01)
        assert compiled.phase_name(a.active) == machine.phase_name(b.active)
        assert a.pose == b.pose


def test_translation_has_a_hold_state_where_the_tree_has_holes(pour_paper_path, pour_path):
    paper = tree_to_fsm(read_tree(pour_paper_path))
    assert HOLD_STATE in [s.name for s in paper.states]
    assert paper.state(HOLD_STATE).hold
    assert HOLD_STATE not in [s.name for s in tree_to_fsm(read_tree(pour_path)).states]


def test_neighbour_translation_matches_the_tree_while_moving_continuously(pour_path, world):
    tree = read_tree(pour_path)
    compiled = tree.compile(world)
    machine = pour_sct().compile(world)
    rng = random.Random(3)
    d, tilt = 0.7, 0.0
    place(world, d, tilt)
    machine.tick((0.0, 0.0, 0.0), 0.01)
    for _ in range(3000):
        d = min(0.8, max(0.0, d + rng.uniform(-0.004, 0.0035)))
        tilt = min(100.0, max(0.0, tilt + rng.uniform(-0.6, 0.6)))
        place(world, d, tilt)
        a = compiled.tick(PUSH, 0.01)
        b = machine.tick(PUSH, 0.01)
        assert compiled.phase_name(a.active) == machine.phase_name(b.active)


# --- authoring sizes ---------------------------------------------------------------------------

def _two_phase() -> PhastTree:
    far = Distance("far", a="bottle", b="cup", op="gt", value=0.5)
    return PhastTree("two", [
        Phase("free", [far], [Direct("move", object="bottle")]),
        Phase("line", [], [ProjectToLine("to_cup", object="bottle", target="cup")]),
    ])


def test_authoring_sizes_of_a_small_tree_by_hand():
    tree = _two_phase()
    size = tree_size(tree)
    assert (size.phases, size.conditions, size.scans, size.total) == (2, 1, 2, 5)
    m = tree_to_fsm(tree, "complete")
    ms = fsm_size(m)
    # free -> line when d <= 0.5, line -> free when d > 0.5: 2 states, 2 transitions, 2 guards
    assert (ms.states, ms.transitions, ms.guards, ms.scans, ms.total) == (2, 2, 2, 2, 6)
    guards = {t.name: [(g.op, g.value) for g in t.guards] for t in m.transitions}
    assert guards == {"free->line": [("le", 0.5)], "line->free": [("gt", 0.5)]}


def test_authoring_sizes_of_pour(pour_path):
    tree = read_tree(pour_path)
    assert tree_size(tree).total == 4 + 3 + 4
    s = fsm_size(pour_sct())
    assert (s.states, s.transitions, s.guards) == (4, 10, 14)
    assert s.total == 28


def test_adding_a_phase_costs_the_tree_only_the_new_nodes(pour_path):
    tree = read_tree(pour_path)
    hover = with_phase(tree, hover_phase(), before="tip")
    e = edit_cost(tree_elements(tree), tree_elements(hover))
    assert (e.added, e.removed) == (3, 0)  # a phase, its condition, its SCAN
    m = edit_cost(fsm_elements(pour_sct()), fsm_elements(pour_hover_sct()))
    # approach <-> tip give way to approach <-> hover <-> tip; pour -> tip is re-guarded
    assert m.removed == 5
    assert m.added > e.added


def test_growth_with_phases(pour_path):
    tree = read_tree(pour_path)
    rows = []
    for bands in range(4):
        t = banded_tree(tree, bands)
        complete = tree_to_fsm(t, "complete")
        adjacent = tree_to_fsm(t, "adjacent")
        rows.append((len(t.phases), tree_size(t).total, len(complete.transitions),
                     len(adjacent.transitions)))
    for n, _, complete, _ in rows:
        assert complete == n * (n - 1)  # the tree-equivalent machine connects every pair
    # each phase adds three nodes to the tree; each band adds two neighbours (both ways) and
    # the pour state as a neighbour, and separates one pair that touched before: +4
    assert [r[1] for r in rows] == [11, 14, 17, 20]
    assert [b[3] - a[3] for a, b in itertools.pairwise(rows)] == [4, 4, 4]


@pytest.mark.slow
def test_every_baseline_runs_with_phast_run_in_a_fresh_process():
    """No baseline depends on a module someone else imported first."""
    import json
    import subprocess
    import sys

    for name in BASELINES:
        r = subprocess.run([sys.executable, "-m", "phast", "run", name, "--operator",
                            "joystick", "--duration", "2", "--json"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["controller"] == name
