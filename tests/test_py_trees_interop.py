"""py_trees interop: py_trees 2.6's XML parser reads our files, and py_trees ticks like we do.

The differential tests tick four implementations of the same tree on random world states and
inputs: our :class:`~phast.tree.CompiledTree`, its py_trees export (:func:`to_py_trees`), the
py_trees tree that py_trees' own XML parser builds from the file :func:`phast.dump_tree`
wrote, and the reference engine :mod:`phast.bt` (:meth:`CompiledTree.to_reference`). Every
node's status and the commanded pose must agree.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import py_trees
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from py_trees.composites import Selector
from py_trees.composites import Sequence as PtSequence
from py_trees.parsers.behaviour_tree_xml import parse_behaviour_tree_xml
from py_trees.ports import PortsMixin

from phast import geometry as g
from phast.bt import Status, reset, trace
from phast.formats.btcpp import dump_tree, read_tree
from phast.formats.py_trees import (
    PyTreesTree,
    load_py_trees,
    py_trees_node_registry,
    py_trees_status,
    to_py_trees,
)
from phast.palette import NodeError
from phast.scene import load_scene
from phast.tree import CompiledTree

ACTIVITIES = Path(__file__).resolve().parents[1] / "activities"
TREES = ["pour_paper.xml", "pour.xml"]
DT = 0.01
TOL = 1e-12


def written(tree_file: str, directory: Path) -> Path:
    """The shipped tree read by PHAST and written back by ``dump_tree``."""
    path = directory / tree_file
    path.write_text(dump_tree(read_tree(ACTIVITIES / tree_file)), encoding="utf-8")
    return path


# --- the parser loads files we wrote -------------------------------------------------------


@pytest.mark.parametrize("tree_file", TREES)
def test_py_trees_parser_loads_dumped_tree_with_same_structure(tree_file, tmp_path, world):
    tree = read_tree(ACTIVITIES / tree_file)
    path = written(tree_file, tmp_path)
    registry = py_trees_node_registry(world)
    root = parse_behaviour_tree_xml(str(path), node_registry=registry)

    assert isinstance(root, Selector)
    assert root.name == tree.root_name
    assert [p.name.rsplit(".", 1)[-1] for p in root.children] == [p.name for p in tree.phases]
    for phase, seq in zip(tree.phases, root.children, strict=True):
        assert isinstance(seq, PtSequence)
        expected = [*phase.conditions, *phase.scans]
        assert len(seq.children) == len(expected)
        for node, leaf in zip(expected, seq.children, strict=True):
            assert isinstance(leaf, PortsMixin)
            assert leaf.name.rsplit(".", 1)[-1] == node.name
            assert leaf.behaviour_class_name == node.ID
            assert type(leaf).__name__ == node.ID
            # Ports arrive with the values and types PHAST's reader gave them.
            assert leaf.node is not None and leaf.node.params == node.params

    wrapped = registry.tree(root)
    assert wrapped.names() == tree.node_names()
    assert wrapped.leaf_ids() == [[n.ID for n in (*p.conditions, *p.scans)] for p in tree.phases]


def test_palette_ports_are_py_trees_input_ports(world):
    registry = py_trees_node_registry(world)
    rotate = registry["RotateAbout"].func
    ports = rotate.input_ports()
    assert set(ports) == {"object", "point", "target", "rate", "max_tilt"}
    assert ports["object"].required and ports["object"].data_type is str
    assert not ports["rate"].required and ports["rate"].default_value == 30.0
    assert ports["rate"].data_type is float
    assert rotate.output_ports() == {}
    # The classes are not added to py_trees' global registry of tags.
    assert "RotateAbout" not in py_trees.ports.get_ports_registry()


def test_parser_reports_bad_port_values_and_undeclared_ports(tmp_path, world):
    text = dump_tree(read_tree(ACTIVITIES / "pour_paper.xml"), fresh=True)
    out_of_range = tmp_path / "range.xml"
    out_of_range.write_text(text.replace('op="le" value="0.5"', 'op="le" value="-1"'))
    assert 'value="-1"' in out_of_range.read_text()
    with pytest.raises(NodeError, match="outside the allowed range"):
        load_py_trees(out_of_range, world)

    undeclared = tmp_path / "undeclared.xml"
    undeclared.write_text(text.replace('name="near_cup"', 'name="near_cup" colour="red"'))
    with pytest.raises(Exception, match="colour"):
        load_py_trees(undeclared, world)

    bad_op = tmp_path / "op.xml"
    bad_op.write_text(text.replace('op="le"', 'op="leq"'))
    with pytest.raises(NodeError, match="expected one of"):
        load_py_trees(bad_op, world)


def test_port_wired_to_blackboard_key_is_read_on_first_tick(tmp_path, world):
    text = dump_tree(read_tree(ACTIVITIES / "pour_paper.xml"), fresh=True)
    path = tmp_path / "wired.xml"
    path.write_text(text.replace('op="le" value="0.5"', 'op="le" value="{near_m}"'))
    tree = load_py_trees(path, world)
    leaf = tree.phases[0].children[0]
    assert leaf.node is None  # nothing on the blackboard yet
    py_trees.blackboard.Blackboard.set("/near_m", 0.01)
    try:
        tree.tick((0.0, 0.0, 0.0), DT)
        assert leaf.node is not None and leaf.node.params["value"] == 0.01
        # The bottle starts ~0.7 m from the cup: 'near_cup' with 1 cm fails.
        assert tree.statuses()[2] == int(Status.FAILURE)
    finally:
        py_trees.blackboard.Blackboard.unset("/near_m")


def test_export_of_plain_callables(world):
    calls = []
    compiled = CompiledTree(
        [("no", [lambda: False], [lambda p, u, dt: calls.append("no") or p]),
         ("yes", [lambda: True], [lambda p, u, dt: g.Pose((1.0, 2.0, 3.0), p.quat),
                                  lambda p, u, dt: g.Pose(g.add(p.position, (u[0], 0.0, 0.0)),
                                                          p.quat)])],
        world,
    )
    exported = to_py_trees(compiled)
    pose = exported.tick((0.5, 0.0, 0.0), DT)
    assert pose.position == (1.5, 2.0, 3.0)
    assert exported.active == 1 and calls == []
    assert exported.names() == [n.name for n in compiled.nodes]
    assert exported.statuses() == compiled.tick((0.5, 0.0, 0.0), DT).statuses


def test_statuses_of_skipped_nodes_do_not_leak_from_earlier_ticks(world, pour_paper_path):
    compiled = read_tree(pour_paper_path).compile(world)
    exported = to_py_trees(compiled)
    place(world, distance_m=0.15, tilt_deg=45.0, yaw_deg=0.0)
    exported.tick((1.0, 0.0, 0.0), DT)
    assert exported.active == 1
    place(world, distance_m=0.35, tilt_deg=0.0, yaw_deg=0.0)
    exported.tick((1.0, 0.0, 0.0), DT)
    assert exported.active == 0
    # py_trees alone would leave rotate_base's nodes at SUCCESS from the first tick.
    assert exported.statuses() == compiled.tick((1.0, 0.0, 0.0), DT).statuses


def test_py_trees_status_mapping():
    assert py_trees_status(py_trees.common.Status.INVALID) == int(Status.NOT_TICKED)
    assert py_trees_status(py_trees.common.Status.SUCCESS) == int(Status.SUCCESS)
    assert py_trees_status(py_trees.common.Status.FAILURE) == int(Status.FAILURE)
    assert py_trees_status(py_trees.common.Status.RUNNING) == int(Status.RUNNING)


# --- differential tests --------------------------------------------------------------------


def place(world, distance_m, tilt_deg, yaw_deg, lean_deg=0.0, dz=0.0, tilt_dir_deg=None):
    """Put the bottle ``distance_m`` from the cup, in direction ``yaw_deg`` around it.

    ``lean_deg`` raises (positive) or lowers the direction out of the horizontal; the bottle is
    then tilted by ``tilt_deg`` about a horizontal axis chosen by ``tilt_dir_deg`` (default:
    towards the cup) and turned about its own up axis by ``yaw_deg``.
    """
    cup = world.pose_of("cup").position
    yaw, lean = math.radians(yaw_deg), math.radians(lean_deg)
    d = (math.cos(lean) * math.cos(yaw), math.cos(lean) * math.sin(yaw), math.sin(lean))
    pos = (cup[0] + distance_m * d[0], cup[1] + distance_m * d[1], cup[2] + distance_m * d[2] + dz)
    # Tilting towards the cup: about z × (cup − bottle) horizontally.
    direction = yaw + math.pi if tilt_dir_deg is None else math.radians(tilt_dir_deg)
    axis = (-math.sin(direction), math.cos(direction), 0.0)
    q_tilt = g.quat_from_axis_angle(axis, math.radians(tilt_deg))
    q_spin = g.quat_from_axis_angle((0.0, 0.0, 1.0), yaw)
    bottle = g.Pose(pos, g.quat_normalize(g.quat_mul(q_tilt, q_spin)))
    world.set_ee_pose(world.ee_command_for(bottle))
    return bottle


class Harness:
    """One world and four implementations of the same tree bound to it."""

    def __init__(self, tree_file: str, directory: Path) -> None:
        self.world = load_scene().build_world()
        self.compiled = read_tree(ACTIVITIES / tree_file).compile(self.world)
        self.exported = to_py_trees(self.compiled)
        self.parsed: PyTreesTree = load_py_trees(written(tree_file, directory), self.world)
        self.seen: set[int] = set()

    def check(self, u: tuple[float, float, float]) -> None:
        start = self.world.pose_of("bottle")
        ours = self.compiled.tick(u, DT)
        self.seen.add(ours.active)

        ref_root, ref_pose = self.compiled.to_reference(u, DT)
        reset(ref_root)
        ref_status = ref_root.tick()
        assert [int(s) for s in trace(ref_root)] == ours.statuses
        assert ref_status == (Status.FAILURE if ours.held else Status.SUCCESS)
        close(ref_pose(), ours.pose)

        for other in (self.exported, self.parsed):
            pose = other.tick(u, DT)
            assert other.statuses() == ours.statuses
            assert other.active == ours.active
            assert other.root.status == (
                py_trees.common.Status.FAILURE if ours.held else py_trees.common.Status.SUCCESS
            )
            close(pose, ours.pose)
            close(other.command, ours.command)

        if ours.held:
            assert ours.pose == start
        # Ticking never moves the world: the command is for the robot to carry out.
        assert self.world.pose_of("bottle") == start


def close(a: g.Pose, b: g.Pose) -> None:
    for x, y in zip((*a.position, *a.quat), (*b.position, *b.quat), strict=True):
        assert abs(x - y) <= TOL, (a, b)


unit = st.floats(-1.0, 1.0, allow_nan=False)
states = st.fixed_dictionaries(
    {
        "distance_m": st.floats(0.0, 1.0, allow_nan=False),
        "tilt_deg": st.floats(0.0, 180.0, allow_nan=False),
        "yaw_deg": st.floats(-180.0, 180.0, allow_nan=False),
        "lean_deg": st.floats(-60.0, 60.0, allow_nan=False),
        "tilt_dir_deg": st.none() | st.floats(-180.0, 180.0, allow_nan=False),
    }
)
inputs = st.tuples(unit, unit, unit)

# One state per phase of each tree (and the paper tree's hole), always run.
PHASE_EXAMPLES = [
    ({"distance_m": 0.35, "tilt_deg": 5.0, "yaw_deg": 120.0}, (1.0, -0.3, 0.2)),  # approach
    ({"distance_m": 0.25, "tilt_deg": 3.0, "yaw_deg": 120.0}, (1.0, -0.3, 0.2)),  # pour.xml's
    ({"distance_m": 0.15, "tilt_deg": 45.0, "yaw_deg": 120.0}, (-0.5, 0.8, 0.0)),  # pour
    ({"distance_m": 0.12, "tilt_deg": 10.0, "yaw_deg": 30.0}, (-1.0, 0.0, 0.0)),  # tip
    ({"distance_m": 0.8, "tilt_deg": 10.0, "yaw_deg": 90.0}, (0.2, 0.4, -0.6)),  # far, upright
    ({"distance_m": 0.8, "tilt_deg": 70.0, "yaw_deg": 90.0}, (0.2, 0.4, -0.6)),  # far, tilted
    ({"distance_m": 0.0, "tilt_deg": 40.0, "yaw_deg": 0.0}, (1.0, 1.0, 1.0)),  # on the cup
]


@pytest.mark.parametrize("tree_file", TREES)
def test_differential_random_states(tree_file, tmp_path):
    h = Harness(tree_file, tmp_path)

    @settings(max_examples=150, deadline=None, database=None)
    @given(state=states, u=inputs)
    def check(state, u):
        place(h.world, **state)
        h.check(u)

    for state, u in PHASE_EXAMPLES:
        check = example(state=state, u=u)(check)
    check()
    # The fixed examples reach every phase, and the paper tree's hole (no phase active).
    expected = set(range(len(h.compiled.phase_names)))
    if tree_file == "pour_paper.xml":
        expected.add(-1)
    assert expected <= h.seen


@pytest.mark.parametrize("tree_file", TREES)
def test_differential_closed_loop(tree_file, tmp_path):
    """Commands carried out tick after tick: the implementations stay in step on a trajectory."""
    h = Harness(tree_file, tmp_path)

    @settings(max_examples=15, deadline=None, database=None)
    @given(state=states, us=st.lists(inputs, min_size=5, max_size=40))
    def check(state, us):
        place(h.world, **state)
        for u in us:
            h.check(u)
            h.world.set_ee_pose(h.compiled.tick(u, DT).command)

    check()


# --- the benchmark's engines (py_trees and BehaviorTree.CPP on the same leaves) ------------


def run_benchmark(*args: str) -> subprocess.CompletedProcess[str]:
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "tick.py"
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True,
                          timeout=120, check=False)


def test_benchmark_json_has_every_engine_and_tree():
    out = run_benchmark("--json", "--ticks", "40", "--py-trees-ticks", "10", "--warmup", "5")
    assert out.returncode == 0, out.stderr
    results = json.loads(out.stdout)  # exactly one JSON object, nothing else
    assert set(results) == {f"{i}:{t}" for i in ("phast", "py_trees", "behaviortreepy")
                            for t in ("bare", "pour")}
    for key, r in results.items():
        assert set(r) == {"median_us", "p99_us", "ticks"}
        assert r["ticks"] == (10 if key.startswith("py_trees") else 40)
        assert 0 < r["median_us"] <= r["p99_us"]


@pytest.mark.slow
def test_benchmark_selects_engines_and_trees():
    out = run_benchmark("--json", "--impl", "phast,behaviortreepy", "--tree", "pour",
                        "--ticks", "20", "--warmup", "0")
    assert out.returncode == 0, out.stderr
    assert set(json.loads(out.stdout)) == {"phast:pour", "behaviortreepy:pour"}
    bad = run_benchmark("--impl", "nope")
    assert bad.returncode == 2 and "nope" in bad.stderr


def test_the_exported_tree_renders_with_graphviz(tmp_path, world):
    """py_trees' ``render_dot_tree`` draws the exported tree (it runs Graphviz's ``dot``,
    installed by ``.ci/run``): one box per node, phases and leaves by name."""
    import shutil

    from py_trees.display import render_dot_tree

    assert shutil.which("dot"), "Graphviz's dot is needed: apt-get install graphviz"
    tree = to_py_trees(read_tree(ACTIVITIES / "pour.xml").compile(world))
    files = render_dot_tree(tree.root, name="pour", target_directory=str(tmp_path))
    assert set(files) == {"dot", "png", "svg"}
    svg = Path(files["svg"]).read_text(encoding="utf-8")
    for name in ("pour_activity", "free_motion", "approach", "tip_about_centre"):
        assert name in svg
    assert Path(files["png"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_py_trees_tree_infers_the_goal_like_the_compiled_tree():
    """Goal inference sees every tick's input in py_trees too (the binding runs the
    blackboard's watchers), and both engines command the same poses."""
    from pathlib import Path

    from phast.formats.btcpp import load_tree as _load
    from phast.formats.py_trees import to_py_trees as _to
    from phast.scene import load_scene as _scene

    root = Path(__file__).resolve().parents[1] / "activities"
    scene = _scene(root / "pour_choice.toml")
    tree = _load(root / "pour_choice.xml").tree
    assert tree is not None
    ours = tree.compile(scene.build_world())
    theirs = _to(tree.compile(scene.build_world()))
    u = (0.4, -0.9, -0.1)
    for _ in range(300):
        a = ours.tick(u, 0.01).pose
        b = theirs.tick(u, 0.01)
        assert a == b
    assert ours.board.snapshot() == theirs.binding.board.snapshot() == {"goal": "cup_a"}
