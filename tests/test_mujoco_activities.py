"""The activities beyond pouring in the MuJoCo simulation: obstacles, several cups, a carried
cup, the path drawn in rendered frames, and the demo with the serving tree."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from phast.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.mujoco


def test_the_serving_scene_has_its_obstacles_and_the_carried_cup():
    from phast.sim.mujoco_scene import build_scene_model

    scene = load_scene(ROOT / "activities" / "serve.toml")
    sm = build_scene_model(scene)
    m = sm.model
    for name in ("vase", "melon", "tray"):
        assert m.body(name).id > 0
    assert m.geom("vase_cylinder").size[0] == pytest.approx(0.05)
    assert m.geom("melon_ball").size[0] == pytest.approx(0.07)
    assert m.geom("tray_box").size[:3] == pytest.approx([0.15, 0.11, 0.01])
    assert m.geom("held_water").size[0] == pytest.approx(0.039)
    assert sm.cup_body == -1  # the scene's cup is the carried one, not a static cup


def test_the_choice_scene_has_three_cups():
    from phast.sim.mujoco_scene import build_scene_model

    sm = build_scene_model(load_scene(ROOT / "activities" / "pour_choice.toml"))
    for name in ("cup_a", "cup_b", "cup_c"):
        assert sm.model.body(name).id > 0


def test_the_path_is_drawn_in_a_rendered_frame():
    from phast.sim.mujoco_robot import MujocoRobot
    from phast.tasks.serve import path_markers

    scene = load_scene(ROOT / "activities" / "serve.toml")
    robot = MujocoRobot(scene)
    robot.connect(scene.build_world())
    try:
        plain = robot.render(320, 240)
        dotted = robot.render(320, 240, markers=path_markers(scene.paths[0]))
    finally:
        robot.close()
    green = (dotted[..., 1].astype(int) - dotted[..., 0].astype(int) > 60)
    assert green.sum() > green.size * 1e-4
    assert not np.array_equal(plain, dotted)


@pytest.mark.slow
def test_the_arm_pours_into_the_cup_meant():
    from phast.baselines.registry import load_controller
    from phast.runtime.trial import TrialConfig, run_trial

    scene = load_scene(ROOT / "activities" / "pour_choice.toml")
    r = run_trial(TrialConfig(load_controller(ROOT / "activities" / "pour_choice.xml"), scene,
                              "joystick", seed=7, sim="mujoco"))
    assert r.success, r.reason
    assert r.metrics["goal"] == "cup_b" and r.metrics["collision"] == 0


@pytest.mark.slow
def test_the_demo_serves_and_its_report_shows_the_path_and_the_obstacle(tmp_path):
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    out = tmp_path / "demo"
    proc = subprocess.run([sys.executable, "-m", "phast", "demo", "--fast", "--tree",
                           "activities/serve.xml", "--out", str(out)], capture_output=True,
                          text=True, timeout=900, env=env, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["sim"] == "mujoco" and metrics["task"] == "serve" and metrics["success"]
    assert metrics["collision"] == 0
    assert (out / "path.png").stat().st_size > 1000
    page = (out / "report.html").read_text()
    assert "closest to an obstacle" in page
    assert "path.png" in page
    assert sorted(out.glob("frame_*.png"))
