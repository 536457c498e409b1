"""Scene files with objects, obstacles, paths and goals (phast.scene.file)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from phast.scene import Cuboid, Cylinder, SceneError, Sphere, load_scene, scene_beside
from phast.scene.file import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]

BASE = {
    "time_limit_s": 30.0, "grasped": "cup",
    "table": {"center_m": [0.5, 0.0], "size_m": [1.0, 1.0], "top_z_m": 0.0},
    "objects": {
        "cup": {"shape": "cylinder", "open": True, "radius_m": 0.04, "height_m": 0.1,
                "position_m": [0.4, 0.3, 0.2], "fill_ml": 400.0},
        "vase": {"shape": "cylinder", "radius_m": 0.05, "height_m": 0.25,
                 "position_m": [0.5, 0.0]},
        "tray": {"shape": "box", "size_m": [0.3, 0.2, 0.02], "position_m": [0.5, -0.3],
                 "rpy_deg": [0, 0, 30]},
        "ball": {"shape": "sphere", "radius_m": 0.05, "position_m": [0.7, 0.2],
                 "obstacle": False},
    },
    "paths": {"route": {"waypoints_m": [[0.4, 0.3, 0.2], [0.6, 0.0, 0.2], [0.5, -0.3, 0.2]]}},
    "goals": ["tray"],
}


def test_objects_stand_on_the_table_with_their_shapes_and_keypoints():
    scene = scene_from_dict(BASE, "s.toml")
    cup = scene.object("cup")
    assert cup.shape == Cylinder(0.04, 0.1, -0.1, 0.04) and cup.contents_ml == 400.0
    assert cup.keypoints["bottom"] == (0.0, 0.0, -0.1)
    vase = scene.object("vase")
    assert vase.pose.position == (0.5, 0.0, 0.125) and vase.obstacle
    tray = scene.object("tray")
    assert isinstance(tray.shape, Cuboid) and tray.pose.position[2] == pytest.approx(0.01)
    assert tray.pose.quat[3] == pytest.approx(math.sin(math.radians(15)))
    ball = scene.object("ball")
    assert isinstance(ball.shape, Sphere) and not ball.obstacle
    assert [o.name for o in scene.obstacles()] == ["vase", "tray"]
    assert scene.goals == ("tray",) and scene.path("route").waypoints[0] == (0.4, 0.3, 0.2)
    world = scene.build_world()
    assert world.get("vase").shape == vase.shape and "route" in world.paths
    assert world.controlled == "cup"


@pytest.mark.parametrize(("change", "message"), [
    ({"objects": {**BASE["objects"], "vase": {"shape": "cone", "position_m": [0, 0]}}},
     "[objects.vase] shape must be one of cylinder, box, sphere, got 'cone'"),
    ({"objects": {**BASE["objects"], "vase": {"shape": "cylinder", "position_m": [0, 0],
                                              "radius_m": 0.05}}},
     "[objects.vase] height_m is missing"),
    ({"objects": {**BASE["objects"], "tray": {"shape": "box", "size_m": [0.3, -1, 0.02],
                                              "position_m": [0, 0]}}},
     "[objects.tray] size_m is -1"),
    ({"objects": {**BASE["objects"], "ball": {"shape": "sphere", "radius_m": 0.05,
                                              "position_m": [0, 0], "colour": "red"}}},
     "[objects.ball] unknown key 'colour'"),
    ({"paths": {"route": {"waypoints_m": [[0, 0, 0]]}}},
     "[paths.route] waypoints_m must be a list of at least two"),
    ({"paths": {"route": {"waypoints_m": [[0, 0, 0], [0, 0]]}}},
     "[paths.route] waypoints_m[1] must be a list of 3 numbers"),
    ({"goals": ["plate"]}, "goals names 'plate', which is no object"),
    ({"grasped": "spoon"}, "grasped names 'spoon', which is no object"),
])
def test_every_problem_names_the_file_and_the_key(change, message):
    with pytest.raises(SceneError) as err:
        scene_from_dict({**BASE, **change}, "kitchen.toml")
    assert str(err.value).startswith("kitchen.toml: ")
    assert message in str(err.value)


def test_problems_are_reported_together():
    bad = {**BASE, "goals": ["plate"], "paths": {"route": {"waypoints_m": 3}},
           "objects": {**BASE["objects"], "vase": {"shape": "cylinder", "position_m": [0, 0]}}}
    with pytest.raises(SceneError) as err:
        scene_from_dict(bad, "k.toml")
    text = str(err.value)
    assert "radius_m is missing" in text and "waypoints_m must be a list" in text


def test_a_tree_has_its_scene_beside_it():
    assert scene_beside(ROOT / "activities" / "serve.xml") == ROOT / "activities" / "serve.toml"
    assert scene_beside(ROOT / "activities" / "pour.xml") is None
    serve = load_scene(ROOT / "activities" / "serve.toml")
    assert serve.task == "serve" and serve.grasped == "cup" and serve.paths[0].name == "route"
    choice = load_scene(ROOT / "activities" / "pour_choice.toml")
    assert choice.goals == ("cup_a", "cup_b", "cup_c")


def test_the_default_scene_is_unchanged_in_meaning():
    scene = load_scene()
    assert [o.name for o in scene.objects] == ["bottle", "cup"]
    assert dict(scene.task_settings) == {"target_ml": 150.0, "max_spill_fraction": 0.05,
                                         "discharge_coefficient": 0.6}
    assert scene.paths == () and scene.goals == ()
