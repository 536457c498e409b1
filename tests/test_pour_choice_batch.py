"""Pouring into the cup meant on the batch engine: whole trials of every baseline × preset,
drawn participants, the wrong cup and a tree of built-in nodes on the study's scenes, row for
row as on the reference engine."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from phast.eval import TrialSpec, plan
from phast.eval.batch import run_batch, support
from phast.eval.sweep import resolve_baselines, resolve_operators, resolve_trees
from phast.eval.trials import BATCH
from phast.inputs.participants import draw_participants, participant_name
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.scene import Scene, load_scene, scene_from_dict
from phast.tasks.pour.scenes import random_pour_scene
from test_batch_engine import BASELINES, differences

ROOT = Path(__file__).resolve().parents[1]
POUR_ANY = load_scene(str(ROOT / "activities" / "pour_any.toml"))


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
