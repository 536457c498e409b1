"""Trees written for three cups, fitted to scenes with fewer."""

from __future__ import annotations

from pathlib import Path

from phast.eval.fitting import FittedTree, fit_tree
from phast.formats.btcpp import load_tree
from phast.runtime.config import TrialConfig
from phast.runtime.trial import run_trial
from phast.scene import load_scene
from phast.tasks.pour.scenes import random_pour_scene, scene_summary

ROOT = Path(__file__).resolve().parents[1]


def _one_cup_scene():
    base = load_scene()
    for i in range(50):
        scene = random_pour_scene(base, 0, i)
        s = scene_summary(scene)
        if s["goals"] == 1 and not s["obstacle"]:
            return scene
    raise AssertionError("no one-cup scene")


def test_nodes_about_absent_objects_are_left_out():
    tree = load_tree(ROOT / "activities" / "pour_any.xml").tree
    world = _one_cup_scene().build_world()
    fitted = fit_tree(tree, world)
    names = {n.name for p in fitted.phases for n in (*p.conditions, *p.scans)}
    assert "clear_of_cup_a_1" in names and "clear_of_cup_b_1" not in names
    assert "clear_of_obstacle_1" not in names  # a KeepOut from an absent obstacle
    assert "clear_of_the_obstacle" not in names  # 'more than 8 cm clear' of it holds
    assert [p.name for p in fitted.phases] == [p.name for p in tree.phases]
    infer = next(c for p in fitted.phases for c in p.conditions if c.ID == "InferGoal")
    assert infer.candidates() == ("cup_a",)
    fitted.compile(world)  # every name it still uses is there


def test_a_fitted_tree_pours_in_a_one_cup_scene():
    tree = load_tree(ROOT / "activities" / "pour_any.xml").tree
    scene = _one_cup_scene()
    r = run_trial(TrialConfig(FittedTree(tree, "pour_any"), scene=scene, operator="ideal"))
    assert r.metrics["collision"] == 0
    assert r.phase_time_s["approach"] + r.phase_time_s["tip"] + r.phase_time_s["pour"] > 0.0


def test_a_tree_for_other_scenes_is_refused_by_the_study(tmp_path):
    from typer.testing import CliRunner

    from phast.cli import app

    result = CliRunner().invoke(app, [
        "eval", "--scenes", "random:2", "--trials", "1", "--operators", "ideal",
        "--trees", str(ROOT / "activities" / "pour.xml"), "--baselines", "",
        "--out", str(tmp_path / "out"), "--no-figures"])
    assert result.exit_code == 1
    assert "does not name 'cup_a'" in result.output
    assert not (tmp_path / "out" / "trials.csv").exists()
