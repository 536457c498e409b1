"""The study's baselines: registered, run by name, through the same stages and robot."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from phast.baselines.blend import AutoController, BlendController, GoalBelief, cup_candidates
from phast.baselines.direct import DirectController, HandFramePolicy
from phast.baselines.registry import BASELINES, make_baseline
from phast.cli import app
from phast.geometry import quat_from_axis_angle
from phast.runtime.config import TrialConfig
from phast.runtime.trial import run_trial
from phast.scene import load_scene
from phast.tasks.pour.scenes import random_pour_scene, scene_summary

STUDY = ("direct", "direct6", "autoswitch", "blend", "auto")


def test_the_study_baselines_are_registered_with_their_interfaces():
    assert set(STUDY) | {"sct"} <= set(BASELINES.names())
    assert {n: make_baseline(n).interface for n in STUDY} == {
        "direct": "modal-hand", "direct6": "six", "autoswitch": "modal-auto", "blend": "six",
        "auto": "six"}


@pytest.mark.parametrize("name", STUDY)
def test_phast_run_runs_every_baseline_with_collision_metrics(name):
    result = CliRunner().invoke(app, ["run", name, "--operator", "joystick", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["controller"] == name and data["success"] is True
    assert data["collision"] == 0 and data["min_clearance_m"] > 0.0


def test_hand_frame_rotation_is_turned_into_the_world_frame():
    scene = load_scene()
    world = scene.build_world()
    bottle = world.get(world.controlled)
    q = quat_from_axis_angle((0.0, 0.0, 1.0), math.pi / 2)  # yawed 90° to the left
    world.set_ee_pose(world.ee_command_for(bottle.pose._replace(quat=q)))
    policy = DirectController().bind(world)
    assert isinstance(policy, HandFramePolicy)
    before = world.get(world.controlled).pose
    tick = policy.tick((0.0, 0.0, 0.0, 1.0, 0.0, 0.0), 0.1)  # about the hand's own x axis
    # the hand's x is the world's y after the yaw: the bottle tips about world y
    from phast.geometry import quat_conj, quat_mul, quat_to_rotvec

    rv = quat_to_rotvec(quat_mul(tick.pose.quat, quat_conj(before.quat)))
    assert abs(rv[0]) < 1e-9 and rv[1] > 0.0


def _three_cup_scene():
    base = load_scene()
    for i in range(60):
        scene = random_pour_scene(base, 0, i)
        if scene_summary(scene)["goals"] == 3:
            return scene
    raise AssertionError("no three-cup scene")


def test_goal_inference_of_blend_and_auto_finds_the_cup_meant():
    scene = _three_cup_scene()
    meant = scene_summary(scene)["meant"]
    world = scene.build_world()
    cups = cup_candidates(world)
    assert sorted(c.name for c in cups) == sorted(scene.goals)
    belief = GoalBelief(world.get(world.controlled), cups)
    p = world.get(world.controlled).pose.position
    g = world.get(meant).pose.position
    d = math.dist(p, g)
    u = tuple((g[k] - p[k]) / d for k in range(3))
    for _ in range(300):
        belief.update(u, 0.01)
    assert cups[belief.best].name == meant and belief.confidence > 0.8
    for controller in (BlendController(), AutoController()):
        r = run_trial(TrialConfig(controller, scene=scene, operator="ideal", seed=3))
        assert r.metrics["goal"] == meant
        assert r.metrics["right_cup"] == 1 and r.metrics["collision"] == 0
