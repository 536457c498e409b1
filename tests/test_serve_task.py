"""Serving (phast.tasks.serve): success, collisions, spill, the operator's plan."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from phast.arith.operator import OPERATOR_STATE
from phast.baselines.registry import load_controller
from phast.geometry import Pose, quat_from_axis_angle
from phast.runtime.trial import TrialConfig, run_trial
from phast.scene import load_scene
from phast.tasks import TaskError, task_class
from phast.tasks.serve import ServeTask, path_markers

ROOT = Path(__file__).resolve().parents[1]
SCENE = load_scene(ROOT / "activities" / "serve.toml")
TREE = ROOT / "activities" / "serve.xml"


def task() -> ServeTask:
    world = SCENE.build_world()
    t = task_class(SCENE)(SCENE, world)
    assert isinstance(t, ServeTask)
    t.start(0)
    return t


@pytest.mark.slow
def test_the_tree_and_direct_teleoperation_serve_with_the_joystick():
    for controller in (load_controller(TREE), load_controller("direct")):
        r = run_trial(TrialConfig(controller, SCENE, "joystick", seed=1))
        assert r.success, (controller.name, r.reason)
        assert r.metrics["place_error_m"] <= 0.02 and r.metrics["collision"] == 0
        assert r.metrics["min_clearance_m"] > 0.0


def test_hitting_the_vase_ends_the_trial_as_a_failure():
    t = task()
    vase = t.world.get("vase").pose.position
    t.world.set_ee_pose(t.world.ee_command_for(Pose((vase[0] - 0.06, vase[1], 0.2),
                                                    t.world.controlled_pose().quat)))
    assert t.step(0.01) is True
    assert t.outcome(1.0) == (False, "the cup hit the vase")
    assert t.metrics()["collision"] == 1 and t.metrics()["min_clearance_m"] < 0


def test_tilting_the_full_cup_spills():
    t = task()
    p = t.world.controlled_pose().position
    t.world.set_ee_pose(t.world.ee_command_for(
        Pose(p, quat_from_axis_angle((1.0, 0.0, 0.0), math.radians(30)))))
    for _ in range(20):
        t.step(0.01)
    assert t.metrics()["spilled_ml"] > 0.0
    end = t.path.end
    t.world.set_ee_pose(t.world.ee_command_for(Pose(end, (1.0, 0.0, 0.0, 0.0))))
    assert t.step(0.01) is True
    ok, why = t.outcome(5.0)
    assert not ok and "too much spilled" in why


def test_the_plan_follows_the_path_and_slows_at_its_end():
    t = task()
    operator = OPERATOR_STATE.new()
    t.decide(t.perceive(), 0.0, operator)
    tangent = SCENE.paths[0].closest(SCENE.paths[0].start).tangent
    v = list(operator.intent_v)
    assert sum(a * b for a, b in zip(v, tangent, strict=True)) > 0.5 * math.hypot(*v)
    near_end = list(t.perceive())
    near_end[:3] = SCENE.paths[0].at(SCENE.paths[0].length_m - 0.01)[0]
    t.decide(near_end, 1.0, operator)
    assert math.hypot(*operator.intent_v) < 0.5 * math.hypot(*v)
    with pytest.raises(TaskError, match="no setting 'hurry'"):
        t.operator_plan({"hurry": 1.0})


def test_a_participants_perception_errors_the_serving_plan_has_no_use_for_are_left_out():
    """A drawn participant's judged fill and onset errors are the pouring plan's; the serving
    plan takes what it has of them (nothing), and the participant's trial runs."""
    from phast.inputs.participants import draw_participants
    from phast.inputs.person import person_settings, plan_settings
    from phast.inputs.presets import PRESETS

    person = draw_participants(PRESETS.get("bci"), 1, seed=3)[0]
    drawn = dict(person_settings(person, 1))
    assert {"fill_error", "onset_error_deg"} <= set(drawn)
    settings = plan_settings(person, 1, ServeTask.PLAN_SETTINGS)
    assert settings == dict(person.plan)  # none of them is the serving plan's
    t = ServeTask(SCENE, SCENE.build_world())
    t.start()
    t.operator_plan(settings)
    tree = ROOT / "activities" / "serve.xml"
    r = run_trial(TrialConfig(load_controller(tree), SCENE, person, seed=1, duration_s=2.0))
    assert r.ticks > 0 and not r.reason.startswith("controller error")


def test_a_scene_without_a_path_or_a_cup_is_refused():
    with pytest.raises(TaskError, match="needs a path"):
        ServeTask.check_scene(dataclasses.replace(SCENE, paths=()))
    default = load_scene()
    with pytest.raises(TaskError, match="is not a cup"):
        ServeTask.check_scene(dataclasses.replace(default, task="serve",
                                                  paths=SCENE.paths, goals=("cup",)))


def test_the_path_is_drawn_as_markers():
    markers = path_markers(SCENE.paths[0])
    assert len(markers) > 10
    assert markers[0][0] == pytest.approx(SCENE.paths[0].start)
    assert markers[-1][0] == pytest.approx(SCENE.paths[0].end)
