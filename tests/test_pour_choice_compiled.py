"""Pouring into the cup meant, compiled for the batch kernels, against the task itself: the
liquid counting the cups not meant, the wrong-cup end, the metrics; and whole trials of every
baseline × preset on the study's scenes in the kernels against the reference engine."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from phast.eval import TrialSpec, plan
from phast.eval.batch import run_batch, support
from phast.eval.sweep import resolve_baselines, resolve_operators, resolve_trees
from phast.eval.trials import BATCH
from phast.geometry import Pose, quat_from_axis_angle
from phast.inputs.participants import draw_participants, participant_name
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.kernels.liquid import liquid_step
from phast.kernels.task import DataBank, task_step
from phast.scene import Scene, load_scene, scene_from_dict
from phast.tasks.pour_choice import PourChoiceTask
from phast.tasks.pour_choice_compiled import (
    MAX_OTHERS,
    PARAMS,
    POUR_CHOICE_COMPILED,
    STATE,
)
from phast.tasks.pour_compiled import POUR_COMPILED
from phast.tasks.pour_scenes import random_pour_scene
from phast.tasks.registry import COMPILED_TASKS
from test_batch_engine import BASELINES, differences

ROOT = Path(__file__).resolve().parents[1]
POUR_ANY = load_scene(str(ROOT / "activities" / "pour_any.toml"))


class Choice:
    """A pour_choice task on ``scene`` started with ``seed`` and its compiled records."""

    def __init__(self, scene: Scene = POUR_ANY, seed: int = 0) -> None:
        self.world = scene.build_world()
        self.task = PourChoiceTask(scene, self.world)
        self.task.start(seed)
        self.bank = DataBank()
        self.tp = np.zeros(1, PARAMS)
        self.ts = np.zeros(1, STATE)
        POUR_CHOICE_COMPILED.fill(self.tp[0], self.ts[0], self.task, {}, self.bank)
        self.data = self.bank.array()


def _pose(x: float, y: float, z: float, tilt: float, azimuth: float) -> Pose:
    return Pose((x, y, z), quat_from_axis_angle((-math.sin(azimuth), math.cos(azimuth), 0.0),
                                                tilt))


def _row(pose: Pose) -> tuple[float, ...]:
    return (*pose.position, *pose.quat)


CUPS = [tuple(POUR_ANY.object(g).pose.position[:2]) for g in POUR_ANY.goals]
# A pose near one of the cups (where a stream may land in it), in any direction.
near_cup = st.builds(
    lambda k, dx, dy, z, tilt, az: (CUPS[k][0] + dx, CUPS[k][1] + dy, z, tilt, az),
    st.integers(0, len(CUPS) - 1), st.floats(-0.15, 0.15), st.floats(-0.15, 0.15),
    st.floats(0.12, 0.35), st.floats(0.8, 2.8), st.floats(-math.pi, math.pi))


def test_it_is_the_registered_compiled_form_of_pour_choice():
    assert COMPILED_TASKS.get("pour_choice") is POUR_CHOICE_COMPILED
    assert POUR_CHOICE_COMPILED.TASK is PourChoiceTask
    assert POUR_CHOICE_COMPILED.SEEDED_START is True
    assert COMPILED_TASKS.get("pour") is POUR_COMPILED  # one-cup pouring keeps its own


def test_the_cup_meant_and_the_others_are_the_tasks():
    for seed in range(12):
        c = Choice(seed=seed)
        meant = c.task.goals[c.task.goal_index]
        assert tuple(c.tp[0]["cup_rim"]) == c.world.get(meant).pose.position
        assert int(c.tp[0]["n_others"]) == len(c.task.goals) - 1 == 2
        rims = {tuple(r) for r in c.tp[0]["other_rim"][:2]}
        assert rims == {c.world.get(g).pose.position for g in c.task.goals if g != meant}
        assert float(c.tp[0]["other_capacity_ml"][0]) == c.task.liquid.others[0].capacity_ml
    assert len({Choice(seed=s).task.goal_index for s in range(12)}) == 3


@njit(cache=False)
def _liquid(tp, ts, poses, dts, data, out):  # type: ignore[no-untyped-def]
    for k in range(poses.shape[0]):
        liquid_step(tp[0], ts[0], poses, k, dts[k], data)
        s = ts[0]
        out[k, 0] = s.in_bottle_ml
        out[k, 1] = s.poured_ml
        out[k, 2] = s.spilled_ml
        out[k, 3] = s.left_ml
        out[k, 4] = s.flow_ml_s
        out[k, 5] = s.into_cup
        out[k, 6] = s.landing[0] if s.has_landing else math.nan
        out[k, 7] = s.other_ml[0]
        out[k, 8] = s.other_ml[1]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 5),
       st.lists(st.tuples(near_cup, st.sampled_from([0.0, 0.01, 0.05])), min_size=1,
                max_size=60))
def test_the_liquid_counts_the_other_cups_like_the_liquid_model(seed, steps):
    c = Choice(seed=seed)
    model = c.task.liquid
    arr = np.array([_row(_pose(*q)) for q, _ in steps])
    got = np.zeros((len(steps), 9))
    _liquid(c.tp, c.ts, arr, np.array([dt for _, dt in steps]), c.data, got)
    for k, (q, dt) in enumerate(steps):
        model.step(_pose(*q), dt)
        want = (model.in_bottle_ml, model.poured_ml, model.spilled_ml, model.left_ml,
                model.flow_ml_s, float(model.into_cup),
                math.nan if model.landing is None else model.landing[0], *model.other_ml)
        assert tuple(got[k]) == pytest.approx(want, rel=0, abs=0, nan_ok=True)


def _into_other_cup_pose(c: Choice) -> Pose:
    """A pose whose stream lands in a cup not meant (found on the reference liquid)."""
    other = c.task.liquid.others[0]
    x0, y0 = other.rim_centre[0], other.rim_centre[1]
    for dx in np.linspace(-0.15, 0.15, 13):
        for dy in np.linspace(-0.15, 0.15, 13):
            for tilt in (1.6, 1.9, 2.2):
                az = math.atan2(-dy, -dx)
                pose = _pose(x0 + dx, y0 + dy, 0.25, tilt, az)
                probe = Choice(seed=0)
                probe.task.liquid.step(pose, 0.01)
                if probe.task.liquid.other_ml[0] > 0.0:
                    return pose
    raise AssertionError("no pose pours into the other cup")


@njit(cache=False)
def _steps(tp, ts, poses, dt, data, over):  # type: ignore[no-untyped-def]
    for k in range(poses.shape[0]):
        over[k] = task_step(tp[0], ts[0], poses, k, dt, data)


def _step_alike(path: list[Pose], seed: int = 0) -> tuple[list[bool], Choice, Choice]:
    c, ref = Choice(seed=seed), Choice(seed=seed)
    bottle = ref.world.get("bottle")
    over = np.zeros(len(path), dtype=np.bool_)
    _steps(c.tp, c.ts, np.array([_row(p) for p in path]), 0.01, c.data, over)
    want = []
    for pose in path:
        bottle.pose = pose
        want.append(ref.task.step(0.01))
    assert over.tolist() == want
    outcome, metrics = POUR_CHOICE_COMPILED.result(c.task, c.tp[0], c.ts[0], True, 12.34)
    assert metrics == ref.task.metrics()
    assert outcome == ref.task.outcome(12.34)
    return want, c, ref


@pytest.mark.slow
def test_pouring_into_another_cup_ends_the_trial_as_the_task_does():
    pose = _into_other_cup_pose(Choice(seed=0))
    over, _, ref = _step_alike([pose] * 3000)
    assert over[-1] and over.index(True) < 2999  # ended when the other cup held the target
    assert max(ref.task.liquid.other_ml) >= ref.task.target_ml
    metrics = ref.task.metrics()
    assert metrics["wrong_cup_ml"] >= ref.task.target_ml and metrics["right_cup"] == 0
    assert ref.task.outcome(12.34) == (False, "poured into the wrong cup")


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 5), st.lists(near_cup, min_size=1, max_size=80))
def test_task_step_and_metrics_like_the_task(seed, path):
    _step_alike([_pose(*q) for q in path], seed)


def test_the_compiled_form_says_which_scenes_it_cannot_run():
    assert POUR_CHOICE_COMPILED.unsupported(Choice().task) is None
    # a scene with more cups than the compiled liquid counts
    many = Choice().task
    many.liquid.others = many.liquid.others * (MAX_OTHERS // 2 + 1)
    assert f"{MAX_OTHERS} cups not meant at most" in (POUR_CHOICE_COMPILED.unsupported(many)
                                                       or "")


# --- whole trials against the reference engine ---------------------------------------------

def _random_scenes() -> list[tuple[str, Scene]]:
    """Study scenes of 1, 2 and 3 cups, with and without the obstacle."""
    base = load_scene()
    found: dict[tuple[int, bool], tuple[str, Scene]] = {}
    for i in range(60):
        scene = random_pour_scene(base, 7, i)
        kind = (len(scene.goals), any(o.name == "obstacle" for o in scene.objects))
        found.setdefault(kind, (f"random-{i}", scene))
    assert {k[0] for k in found} == {1, 2, 3} and {k[1] for k in found} == {False, True}
    return [found[k] for k in sorted(found)]


def _fits(controller: object, scene: Scene) -> bool:
    try:
        controller.bind(scene.build_world())  # type: ignore[attr-defined]
    except ValueError:
        return False
    return True


@pytest.mark.slow
def test_every_baseline_and_preset_on_the_studys_scenes_matches_the_reference():
    scenes = [("pour_any", POUR_ANY), *_random_scenes()]
    specs: list[TrialSpec] = []
    for scene_id, scene in scenes:
        controllers = [(n, c) for n, c in resolve_baselines(list(BASELINES)) if _fits(c, scene)]
        assert {"direct", "direct6", "autoswitch", "blend", "auto"} <= {n for n, _ in controllers}
        for spec in plan(controllers, resolve_operators(None), 2, 17, scene=scene):
            specs.append(TrialSpec(spec.controller, spec.operator, spec.trial, spec.seed,
                                   policy=spec.policy, scene=scene, scene_id=scene_id))
    # drawn participants on two of the scenes
    for name in ("joystick", "bci"):
        for m, person in enumerate(draw_participants(PRESETS.get(name), 2, seed=3)):
            for scene_id, scene in scenes[:2]:
                for ctrl_name, ctrl in resolve_baselines(["direct", "blend"]):
                    specs.append(TrialSpec(ctrl_name, name, m, 900 + 7 * m + len(specs) % 5,
                                           policy=ctrl, scene=scene, scene_id=scene_id,
                                           participant=participant_name(name, m),
                                           preset=person))
    assert support(specs) == [None] * len(specs)
    run = run_batch(specs, chunk_ticks=300)
    assert run.engines == [BATCH] * len(specs), run.reasons
    report = differences(specs, run.rows)
    assert not report, f"{len(report)} of {len(specs)} trials differ:\n" + "\n".join(report)
    assert {r["goal_index"] for r in run.rows} == {0, 1, 2}


@pytest.mark.slow
def test_trials_that_pour_into_the_wrong_cup_match_the_reference():
    """The cup meant next to another, seen off towards it: the operator fills the other cup
    (the trial ends, failed) or misses too much; in the kernels as on the reference engine."""
    data = tomllib.loads((ROOT / "activities" / "pour_any.toml").read_text("utf-8"))
    data["objects"]["cup_b"]["position_m"] = [0.52, -0.21]  # beside cup_a, 1 cm apart
    scene = scene_from_dict(data)
    scene = dataclasses.replace(scene, task_settings={**scene.task_settings, "meant_goal": 0.0})
    people = [OperatorPreset(f"off_{k}", "sees the cup meant off towards the next one",
                             reaction_s=0.2, plan=(("seen_offset_y_m", off),))
              for k, off in enumerate((0.06, 0.09))]
    for p in people:
        PRESETS.add(p.name, p)
    try:
        specs = plan(resolve_baselines(["direct", "blend"]), [p.name for p in people], 2, 5,
                     scene=scene)
        run = run_batch(specs)
        assert run.engines == [BATCH] * len(specs), run.reasons
        report = differences(specs, run.rows)
        assert not report, "\n".join(report)
    finally:
        for p in people:
            PRESETS.remove(p.name)
    wrong = [r for r in run.rows if r["reason"] == "poured into the wrong cup"]
    assert wrong and all(r["wrong_cup_ml"] >= 150.0 and r["right_cup"] == 0 for r in wrong)
    assert all(r["goal_index"] == 0 for r in run.rows)


@pytest.mark.slow
def test_a_tree_of_built_in_nodes_on_the_studys_scenes_matches_the_reference(tmp_path):
    """The pouring tree aimed at ``cup_a`` (whichever cup the operator means) on the
    ``pour_any`` scene and on random scenes of one and three cups: a tree of built-in nodes
    on this task runs in the kernels, trial for trial as on the reference engine."""
    text = (ROOT / "activities" / "pour.xml").read_text("utf-8")
    text = text.replace('b="cup"', 'b="cup_a"').replace('target="cup"', 'target="cup_a"')
    tree = tmp_path / "pour_a.xml"
    tree.write_text(text, "utf-8")
    controllers = [(n, c) for n, c, _ in resolve_trees([str(tree)])]
    randoms = _random_scenes()
    specs: list[TrialSpec] = []
    for scene_id, scene in [("pour_any", POUR_ANY), randoms[0], randoms[-1]]:
        for spec in plan(controllers, resolve_operators(None), 3, 23, scene=scene):
            specs.append(dataclasses.replace(spec, scene_id=scene_id))
    run = run_batch(specs, chunk_ticks=300)
    assert run.engines == [BATCH] * len(specs), run.reasons
    report = differences(specs, run.rows)
    assert not report, f"{len(report)} of {len(specs)} trials differ:\n" + "\n".join(report)
    assert any(r["phase_transitions"] for r in run.rows)
