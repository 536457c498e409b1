"""Pouring into the cup meant (phast.tasks.pour_choice): the draw, the wrong cup, success."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from phast.baselines.registry import load_controller
from phast.geometry import Pose, quat_from_axis_angle
from phast.runtime.trial import TrialConfig, run_trial
from phast.scene import load_scene
from phast.tasks import task_class
from phast.tasks.pour_choice import PourChoiceTask, draw_goal

ROOT = Path(__file__).resolve().parents[1]
SCENE = load_scene(ROOT / "activities" / "pour_choice.toml")
TREE = ROOT / "activities" / "pour_choice.xml"


def test_the_goal_is_drawn_from_the_seed_alone():
    draws = [draw_goal(seed, 3) for seed in range(60)]
    assert draws == [draw_goal(seed, 3) for seed in range(60)]
    assert set(draws) == {0, 1, 2}


@pytest.mark.slow
def test_the_tree_infers_the_cup_meant_and_pours_there():
    for seed in (0, 1, 2, 3, 4, 5):
        r = run_trial(TrialConfig(load_controller(TREE), SCENE, "joystick", seed=seed))
        assert r.success, (seed, r.reason)
        assert r.metrics["goal"] == SCENE.goals[draw_goal(seed, 3)]
        assert r.metrics["right_cup"] == 1 and r.metrics["wrong_cup_ml"] == 0.0


def test_direct_teleoperation_pours_into_the_cup_meant():
    r = run_trial(TrialConfig(load_controller("direct"), SCENE, "joystick", seed=2))
    assert r.success and r.metrics["goal"] == SCENE.goals[draw_goal(2, 3)]
    assert r.mode_switches > 0


def test_pouring_into_another_cup_is_a_failure():
    world = SCENE.build_world()
    task = task_class(SCENE)(SCENE, world)
    assert isinstance(task, PourChoiceTask)
    task.start(0)
    meant = task.target
    other = next(g for g in SCENE.goals if g != meant)
    cup = world.pose_of(other).position
    q = quat_from_axis_angle((0.0, 1.0, 0.0), math.radians(95))
    world.set_ee_pose(world.ee_command_for(Pose((cup[0] - 0.11, cup[1], cup[2] + 0.06), q)))
    over = False
    for _ in range(3000):
        if task.step(0.01):
            over = True
            break
    assert over
    assert task.outcome(10.0) == (False, "poured into the wrong cup")
    m = task.metrics()
    assert m["wrong_cup_ml"] >= 150.0 and m["poured_ml"] == 0.0 and m["right_cup"] == 0
