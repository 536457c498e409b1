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
    DIRECT,
    DISTANCE,
    GT,
    LE,
    MACHINE,
    PROJECT_TO_LINE,
    ROTATE_ABOUT,
    TILT,
    TREE,
)
from phast.kernels.records import MAX_GOALS
from phast.palette.base import Condition
from phast.palette.conditions import Distance, Tilt
from phast.palette.obstacles import KeepOut
from phast.palette.scans import Direct, ProjectToLine, RotateAbout
from phast.palette.upright import HoldUpright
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
    # two features (distance bottle–cup, the bottle's tilt), each computed once per tick
    assert a.feat_i.tolist() == [[DISTANCE, 1, 2], [TILT, 1, -1]]
    assert a.cond_i[:, 0].tolist() == [0, 0, 1, 0, 1]
    assert a.cond_i[0, 1] == LE and a.cond_v[0] == 0.5
    assert a.cond_i[2, 1] == GT and a.cond_v[2] == 30.0
    assert a.scan_i[:, 0].tolist() == [PROJECT_TO_LINE, ROTATE_ABOUT, ROTATE_ABOUT]
    assert a.scan_i[1, 3] == LAYOUT.keypoint("bottle", "base")
    assert a.scan_i[2, 3] == LAYOUT.keypoint("bottle", "neck")
    assert a.scan_f[1, 1] == pytest.approx(math.radians(30.0))
    assert a.scan_f[1, 2] == pytest.approx(math.radians(150.0))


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
                           KeepOut("k", object="bottle", obstacle="cup", margin=0.005)])),
     r"\(KeepOut\) is not one of the nodes the kernels run"),
    (_tree(Phase("p", [], [HoldUpright("h", object="bottle", max_tilt=5.0)])),
     r"\(HoldUpright\) is not one of the nodes the kernels run"),
    (_tree(Phase("p", [Distance("c", a="bottle", b="{goal}", op="lt", value=1)],
                 [Direct("d", object="bottle")])), "blackboard entry {goal}"),
    (object(), "has no batch program"),
])
def test_what_the_kernels_cannot_run_is_refused_with_the_reason(controller, message):
    with pytest.raises(BatchUnsupported, match=message):
        compile_controller(controller, LAYOUT)


def test_empty_tables_have_the_kernels_shapes():
    prog = compile_tree(PhastTree("T", [Phase("p", [], [Direct("d", object="bottle")])]),
                        LAYOUT)
    a = prog.arrays
    assert a.cond_i.shape == (0, 2) and a.cond_i.dtype == np.int64
    assert a.feat_i.shape == (0, 3)
    assert a.trans.shape == (0, 3)
    assert a.scan_f.shape == (1, 3) and a.scan_f.flags.c_contiguous
