"""Scene sections for closed-loop trials: robot, safety, input, liquid (phast.scene)."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import pytest

from phast.scene import InputSettings, RobotLimits, SafetyLimits, SceneError, load_scene
from phast.scene import scene_from_dict as from_dict


def default_data() -> dict:
    text = resources.files("phast.data").joinpath("default_scene.toml").read_text("utf-8")
    return tomllib.loads(text)


def test_default_scene_is_a_pouring_task():
    scene = load_scene()
    bottle, cup = scene.object("bottle"), scene.object("cup")
    assert scene.task == "pour" and scene.grasped == "bottle"
    assert 0.6 <= math.dist(bottle.pose.position, cup.pose.position) <= 0.8
    assert bottle.contents_ml > scene.task_settings["target_ml"]
    assert scene.task_settings["max_spill_fraction"] == 0.05
    assert scene.robot.max_speed_m_s >= scene.safety.max_speed_m_s > 0.1  # above SCAN speed
    lo, hi = scene.safety.workspace_min_m, scene.safety.workspace_max_m
    ee = scene.ee_start().position
    assert all(lo[i] <= ee[i] <= hi[i] for i in range(3))
    assert cup.pose.position[2] < lo[2]  # the bottle's centre stays above the rim


def test_sections_are_optional_with_defaults():
    data = default_data()
    for section in ("robot", "safety", "input", "liquid"):
        data.pop(section)
    scene = from_dict(data, "minimal.toml")
    assert scene.robot == RobotLimits()
    assert scene.safety == SafetyLimits()
    assert scene.input == InputSettings()
    assert scene.task_settings["discharge_coefficient"] == 0.6


def test_values_override_the_defaults():
    data = default_data()
    data["input"] = {"deadband": 0.1}
    data["safety"]["max_speed_m_s"] = 0.4
    scene = from_dict(data, "x.toml")
    assert scene.input.deadband == 0.1 and scene.input.timeout_s == InputSettings().timeout_s
    assert scene.safety.max_speed_m_s == 0.4


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d["robot"].update(max_speed_m_s=-1.0), "[robot] max_speed_m_s is -1.0"),
    (lambda d: d["safety"].update(workspace_min_m=[0, 0]), "must be a list of 3 numbers"),
    (lambda d: d["safety"].update(workspace_min_m=[2.0, 2.0, 2.0]), "workspace_min_m must be"),
    (lambda d: d["safety"].update(workspace_max_m=[0.1, 0.9, 0.9]), "outside the [safety]"),
    (lambda d: d["input"].update(deadband=0.9), "[input] deadband is 0.9"),
    (lambda d: d["input"].update(timeout=1.0), "unknown key 'timeout'"),
    (lambda d: d["liquid"].update(discharge_coefficient="high"), "must be a finite number"),
    (lambda d: d.update(max_spill_fraction=2.0), "max_spill_fraction is 2.0"),
    (lambda d: d.update(pump={}), "unknown table [pump]"),
    (lambda d: d.update(task=3), "task must be a string"),
])
def test_bad_values_are_reported_with_their_key(change, message):
    data = default_data()
    change(data)
    with pytest.raises(SceneError) as err:
        from_dict(data, "bad.toml")
    assert "bad.toml" in str(err.value)
    assert message in str(err.value)
