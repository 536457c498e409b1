"""Controllers compiled into the batch kernels' tables, and what cannot be compiled."""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from phast.baselines.blend import AutoController, BlendController
from phast.baselines.direct import DirectController
from phast.baselines.fsm import State, StateMachine, Transition
from phast.baselines.registry import load_controller
from phast.baselines.sct import SCTController, pour_sct
from phast.controller import TreeController
from phast.eval.batch.assist import assist_unsupported
from phast.eval.batch.program import (
    BatchUnsupported,
    Layout,
    compile_controller,
    compile_machine,
    compile_tree,
)
from phast.kernels.assist import AUTO, BLEND
from phast.kernels.policy import (
    B_CANDIDATES,
    B_N,
    B_OUTPUT,
    C_A,
    C_B,
    C_KIND,
    C_OP,
    C_SLOT,
    CLEARANCE,
    CONFIDENCE,
    DIRECT,
    DISTANCE,
    FOLLOW_PATH,
    GT,
    HOLD_UPRIGHT,
    KEEP_OUT,
    LE,
    MACHINE,
    PROGRESS,
    PROJECT_TO_LINE,
    ROTATE_ABOUT,
    S_HINT,
    S_KIND,
    S_SLOT,
    S_TARGET,
    TILT,
    TREE,
)
from phast.kernels.records import MAX_GOALS
from phast.palette.base import Condition
from phast.palette.conditions import Distance, Tilt
from phast.palette.goals import InferGoal
from phast.palette.obstacles import KeepOut
from phast.palette.scans import Direct, ProjectToLine, RotateAbout
from phast.scene import load_scene, scene_from_dict
from phast.tree import Phase, PhastTree

ACTIVITIES = Path(__file__).resolve().parents[1] / "activities"


LAYOUT = Layout.of(load_scene().build_world())


def test_layout_of_the_default_world():
    assert LAYOUT.objects == ("ee", "bottle", "cup")
    assert LAYOUT.controlled == "bottle"
    assert LAYOUT.keypoints[1] == ("base", "centre", "neck")
    assert LAYOUT.keypoint("bottle", "neck") == 2


def test_pour_paper_tables():
    prog = compile_controller(load_controller(ACTIVITIES / "pour_paper.xml"), LAYOUT)
    a = prog.arrays
    assert prog.phase_names == ("translate", "rotate_base", "rotate_neck")
    assert a.mode == TREE
    # phases own [conditions) and [SCANs) ranges, in file order
    assert a.groups[:, :4].tolist() == [[0, 2, 0, 1], [2, 4, 1, 2], [4, 5, 2, 3]]
    # conditions of the distance bottle–cup and of the bottle's tilt, evaluated as reached
    assert a.cond_i[:, C_KIND].tolist() == [DISTANCE, DISTANCE, TILT, DISTANCE, TILT]
    assert a.cond_i[0, C_A] == 1 and a.cond_i[0, C_B] == 2
    assert a.cond_i[0, C_OP] == LE and a.cond_v[0] == 0.5
    assert a.cond_i[2, C_OP] == GT and a.cond_v[2] == 30.0
    assert a.scan_i[:, 0].tolist() == [PROJECT_TO_LINE, ROTATE_ABOUT, ROTATE_ABOUT]
    assert a.scan_i[1, 3] == LAYOUT.keypoint("bottle", "base")
    assert a.scan_i[2, 3] == LAYOUT.keypoint("bottle", "neck")
    assert a.scan_f[1, 0] == pytest.approx(math.radians(30.0))
    assert a.scan_f[1, 1] == pytest.approx(math.radians(150.0))


def test_direct_is_one_unconditional_phase():
    prog = compile_controller(DirectController(), LAYOUT)
    assert prog.phase_names == ("direct",)
    assert prog.arrays.groups[0, :4].tolist() == [0, 0, 0, 1]
    assert prog.arrays.scan_i[0, 0] == DIRECT
    assert prog.arrays.scan_f[0, :2].tolist() == [0.10, math.radians(30.0)]


def test_shared_autonomy_is_its_direct_tree_in_its_own_mode():
    blend = compile_controller(BlendController(alpha_max=0.5, p0=0.3), LAYOUT)
    auto = compile_controller(AutoController(candidates=("cup",), gate=0.1), LAYOUT)
    direct = compile_controller(DirectController(), LAYOUT)
    assert (blend.arrays.mode, auto.arrays.mode) == (BLEND, AUTO)
    for prog in (blend, auto):
        assert prog.phase_names == ("direct",)
        assert prog.arrays.groups.tolist() == direct.arrays.groups.tolist()
        assert prog.arrays.scan_i.tolist() == direct.arrays.scan_i.tolist()
    assert blend.assist is not None and auto.assist is not None
    assert (blend.assist.candidates, blend.assist.avoid) == ((), True)
    assert blend.assist.constants[:2] == (0.5, 0.3)
    assert auto.assist.candidates == ("cup",)
    assert auto.assist.constants[2:5] == (0.8, 0.1, 0.3)
    assert blend.assist.constants[5:] == auto.assist.constants[5:] == (6.0, 6.0)
    assert direct.assist is None


@pytest.mark.parametrize(("controller", "message"), [
    (BlendController(candidates=("cup", "mug")), "candidate goal 'mug'"),
    (AutoController(candidates=("cup",) * (MAX_GOALS + 1)), f"at most {MAX_GOALS}"),
    (BlendController(p0=1.0), "p0 = 1"),
])
def test_shared_autonomy_the_kernels_cannot_run_is_refused(controller, message):
    with pytest.raises(BatchUnsupported, match=message):
        compile_controller(controller, LAYOUT)


def test_a_scene_with_more_cups_than_the_kernels_weigh_is_refused():
    data = tomllib.loads(resources.files("phast.data").joinpath("default_scene.toml")
                         .read_text("utf-8"))
    data["objects"] = {f"cup_{k}": {"shape": "cylinder", "open": True, "radius_m": 0.03,
                                    "height_m": 0.08, "position_m": [0.85, -0.5 + 0.12 * k]}
                       for k in range(MAX_GOALS)}
    world = scene_from_dict(data, "many cups").build_world()
    prog = compile_controller(BlendController(), Layout.of(world))
    assert "at most" in (assist_unsupported(prog, world) or "")  # the cup and eight more
    named = compile_controller(BlendController(candidates=("cup_0", "cup_1")), Layout.of(world))
    assert assist_unsupported(named, world) is None


def test_sct_machine_tables():
    prog = compile_controller(SCTController(), LAYOUT)
    a = prog.arrays
    machine = pour_sct()
    assert a.mode == MACHINE and a.initial == 0
    assert prog.phase_names == tuple(s.name for s in machine.states)
    assert len(a.trans) == len(machine.transitions)
    # the transitions out of each state, in the machine's order, with their targets
    names = [s.name for s in machine.states]
    for g, state in enumerate(machine.states):
        out = machine.outgoing(state.name)
        first, end = a.groups[g, 5], a.groups[g, 6]
        assert [names[t] for t in a.trans[first:end, 0]] == [t.target for t in out]
        for t, tr in zip(range(first, end), out, strict=True):
            assert a.trans[t, 2] - a.trans[t, 1] == len(tr.guards)


def test_hold_states_report_no_phase():
    m = StateMachine("M", [State("wait", []), State("go", [Direct("d", object="bottle")])],
                     [Transition("wait", "go", [Tilt("t", object="bottle", op="gt", value=1)])])
    prog = compile_machine(m, LAYOUT)
    assert prog.phase_names == ("go",)
    assert prog.arrays.groups[:, 4].tolist() == [-1, 0]


class _Custom(Condition):
    ID = "Custom"

    def compile(self, world):
        return lambda: True


class _SlowerLine(ProjectToLine):
    """A subclass may change behaviour: not the built-in node."""


def _tree(*phases: Phase) -> TreeController:
    return TreeController(PhastTree("T", list(phases)))


@pytest.mark.parametrize(("controller", "message"), [
    (_tree(Phase("p", [_Custom("c")], [Direct("d", object="bottle")])), "not a built-in node"),
    (_tree(Phase("p", [], [_SlowerLine("s", object="bottle", target="cup")])),
     "not a built-in node"),
    (_tree(Phase("p", [Distance("c", a="bottle", b="mug", op="lt", value=1)],
                 [Direct("d", object="bottle")])), "'mug'"),
    (_tree(Phase("p", [], [Direct("d", object="cup")])), "not on the controlled object"),
    (_tree(Phase("p", [], [RotateAbout("r", object="bottle", point="cap", target="cup")])),
     "keypoint 'cap'"),
    (_tree(Phase("p", [], [Direct("d", object="bottle"),
                           KeepOut("k", object="bottle", obstacle="mug", margin=0.005)])),
     "'mug'"),
    (_tree(Phase("p", [InferGoal("g", object="bottle", candidates=",".join(f"c{k}" for k in range(9)),
                                 output="{goal}")], [Direct("d", object="bottle")])),
     "weighs 9 candidates"),
    (object(), "has no batch program"),
])
def test_what_the_kernels_cannot_run_is_refused_with_the_reason(controller, message):
    with pytest.raises(BatchUnsupported, match=message):
        compile_controller(controller, LAYOUT)


def test_empty_tables_have_the_kernels_shapes():
    prog = compile_tree(PhastTree("T", [Phase("p", [], [Direct("d", object="bottle")])]),
                        LAYOUT)
    a = prog.arrays
    assert a.cond_i.shape == (0, 6) and a.cond_i.dtype == np.int64
    assert a.beliefs_i.shape == (0, 2 + MAX_GOALS)
    assert a.trans.shape == (0, 3)
    assert a.scan_f.shape == (1, 3) and a.scan_f.flags.c_contiguous


def test_every_node_of_the_shipped_trees_has_its_row():
    """Goal inference writes an entry the other nodes read; clearances get a pair slot each;
    paths a slot and a hint per node."""
    scene = load_scene(ACTIVITIES / "pour_any.toml")
    layout = Layout.of(scene.build_world())
    prog = compile_controller(load_controller(ACTIVITIES / "pour_any.xml"), layout)
    a = prog.arrays
    assert prog.needs.keys == ("goal",)
    goal = -1  # blackboard entry 0
    kinds = a.cond_i[:, C_KIND].tolist()
    assert kinds.count(CONFIDENCE) == 2 and kinds.count(CLEARANCE) == 1
    assert a.beliefs_i.shape[0] == 2 and prog.needs.beliefs == 2
    cups = [layout.index(c) for c in ("cup_a", "cup_b", "cup_c")]
    assert a.beliefs_i[0, B_OUTPUT] == 0 and a.beliefs_i[0, B_N] == 3
    assert a.beliefs_i[0, B_CANDIDATES:B_CANDIDATES + 3].tolist() == cups
    assert goal in a.cond_i[:, C_B].tolist()  # Distance(bottle, {goal})
    keep = a.scan_i[a.scan_i[:, S_KIND] == KEEP_OUT]
    assert len(keep) == 20 and keep[:, S_SLOT].tolist() == list(range(1, 21))
    assert len(prog.needs.pairs) == 21  # the Clearance's, then each KeepOut's
    assert a.scan_i[a.scan_i[:, S_KIND] == PROJECT_TO_LINE][0, S_TARGET] == goal
    serve_scene = load_scene(ACTIVITIES / "serve.toml")
    serve = compile_controller(load_controller(ACTIVITIES / "serve.xml"),
                               Layout.of(serve_scene.build_world()))
    b = serve.arrays
    assert b.cond_i[0, C_KIND] == PROGRESS
    follow = b.scan_i[b.scan_i[:, S_KIND] == FOLLOW_PATH]
    assert follow[:, S_HINT].tolist() == [1, 2] and serve.needs.hints == 3
    assert serve.needs.paths == (serve_scene.paths[0].name,)
    assert (b.scan_i[:, S_KIND] == HOLD_UPRIGHT).sum() == 2
    assert b.cond_i[0, C_SLOT] == 0
