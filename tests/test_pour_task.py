"""The pouring task: its scene, its success rule, its metrics, what its operator sees."""

from __future__ import annotations

import dataclasses
import math

import pytest

from phast import geometry as g
from phast.arith.operator import OPERATOR_STATE
from phast.scene import load_scene
from phast.tasks import TASKS, TaskError, task_class
from phast.tasks.pour import PourTask
from phast.tasks.pour.records import O_AXIS, O_IN_BOTTLE, OBS_FIELDS


def _task(cup_obstacle: bool = True, **settings):
    scene = load_scene()
    if not cup_obstacle:
        scene = dataclasses.replace(scene, objects=tuple(
            dataclasses.replace(o, obstacle=False) if o.name == "cup" else o
            for o in scene.objects))
    if settings:
        scene = dataclasses.replace(scene, task_settings={**scene.task_settings, **settings})
    world = scene.build_world()
    task = PourTask(scene, world)
    task.start()
    return scene, world, task


def _tip_over_the_cup(world, tilt_deg: float) -> None:
    """Put the bottle beside the cup, tipped towards it."""
    cup = world.pose_of("cup").position
    q = g.quat_from_axis_angle((0.0, 1.0, 0.0), math.radians(tilt_deg))
    world.set_ee_pose(world.ee_command_for(g.Pose((cup[0] - 0.12, cup[1], cup[2] + 0.05), q)))


def test_the_scene_names_the_task():
    scene = load_scene()
    assert scene.task == "pour" and task_class(scene) is PourTask and TASKS.get("pour") is PourTask
    with pytest.raises(TaskError, match="unknown task 'juggle'"):
        task_class(dataclasses.replace(scene, task="juggle"))


def test_a_scene_without_a_cup_or_a_bottle_is_refused():
    scene = load_scene()
    no_cup = dataclasses.replace(scene, objects=tuple(o for o in scene.objects if o.name != "cup"))
    with pytest.raises(TaskError, match="'cup' to pour into"):
        PourTask.check_scene(no_cup)
    with pytest.raises(TaskError, match="lack target_ml"):
        PourTask.check_scene(dataclasses.replace(scene, task_settings={}))
    with pytest.raises(TaskError, match="no object is grasped"):
        PourTask.check_scene(dataclasses.replace(scene, grasped=None))


def test_pouring_into_the_cup_succeeds_and_ends_the_trial():
    # Tipped to 100° at this stance the body grazes the rim (the next test): with the cup not
    # an obstacle, this is the liquid's rule alone.
    scene, world, task = _task(target_ml=20.0, cup_obstacle=False)
    _tip_over_the_cup(world, 100.0)
    over = False
    for _ in range(200):
        over = task.step(0.01)
        if over:
            break
    assert over
    success, reason = task.outcome(5.0)
    assert success and reason == "target reached"
    m = task.metrics()
    assert list(m) == [x.name for x in PourTask.METRICS]
    assert m["poured_ml"] >= 20.0 and m["spill_pct"] <= 5.0 and m["max_tilt_deg"] > 90.0
    assert task.outcome(scene.time_limit_s + 1.0) == (False, "target reached after the time limit")
    assert m["collision"] == 0


def test_a_bottle_that_enters_the_cup_fails_even_if_the_target_is_reached():
    """Tipped to 100° at this stance, the bottle's body goes through the cup's rim: a
    collision, which ends the trial and fails it whatever was poured."""
    _scene, world, task = _task(target_ml=1.0)
    _tip_over_the_cup(world, 100.0)
    assert task.step(0.01)
    assert task.outcome(1.0) == (False, "the bottle hit the cup")
    m = task.metrics()
    assert m["collision"] == 1 and m["min_clearance_m"] < 0.0


def test_a_bottle_pushed_into_the_table_is_a_collision():
    _scene, world, task = _task()
    p = world.pose_of("bottle").position
    world.set_ee_pose(world.ee_command_for(g.Pose((p[0], p[1], 0.09), g.IDENTITY_QUAT)))
    assert task.step(0.01)
    assert task.outcome(1.0) == (False, "the bottle hit the table")
    assert task.metrics()["min_clearance_m"] == pytest.approx(0.09 - 0.11, abs=1e-4)


def test_pouring_beside_the_cup_spills_and_the_sample_follows():
    _, world, task = _task()
    cup = world.pose_of("cup").position
    q = g.quat_from_axis_angle((0.0, 1.0, 0.0), math.radians(120.0))
    world.set_ee_pose(world.ee_command_for(g.Pose((cup[0] - 0.4, cup[1], cup[2] + 0.1), q)))
    for _ in range(100):
        task.step(0.01)
    m = task.metrics()
    assert m["spilled_ml"] > 0.0 and m["poured_ml"] == 0.0 and m["max_tilt_far_deg"] > 100.0
    sample = dict(zip((s.name for s in PourTask.SERIES), task.sample(), strict=True))
    assert sample["spilled_ml"] == pytest.approx(task.liquid.spilled_ml)
    assert sample["distance_m"] == pytest.approx(world.distance_m("bottle", "cup"))
    assert task.markers() and task.moment() == "liquid starts to flow"


def test_what_the_operator_sees_and_wants():
    _, world, task = _task()
    seen = task.perceive()
    assert len(seen) == OBS_FIELDS
    assert seen[:3] == world.pose_of("bottle").position
    assert seen[O_AXIS:O_AXIS + 3] == pytest.approx((0, 0, 1))
    task.operator_plan({"stance_margin_m": 0.02})
    assert task.params.stance_back_m == pytest.approx(0.5 * task.shape.height_m + 0.02)
    operator = OPERATOR_STATE.new()
    hold = task.decide(seen, 0.0, operator)
    cup, bottle = world.pose_of("cup").position, seen[:3]
    toward = (cup[0] - bottle[0], cup[1] - bottle[1])
    v = operator.intent_v
    assert v[0] * toward[0] + v[1] * toward[1] > 0.0 and hold > 0.0
    with pytest.raises(TaskError, match="no setting 'cup_centre'"):
        task.operator_plan({"cup_centre": 1.0})


def test_summary_figures_over_trials():
    rows = [{"poured_ml": 150.0, "spilled_ml": 0.0, "left_bottle_ml": 150.0},
            {"poured_ml": 100.0, "spilled_ml": 10.0, "left_bottle_ml": 110.0},
            {"poured_ml": 0.0, "spilled_ml": 0.0, "left_bottle_ml": 0.0}]
    s = PourTask.aggregate(rows)
    assert s["mean_poured_ml"] == pytest.approx(83.33, abs=0.01)
    assert s["max_spill_pct"] == pytest.approx(100 * 10 / 110, abs=1e-3)
    assert s["mean_spill_pct"] == pytest.approx(50 * 10 / 110, abs=1e-3)  # two bottles poured
    assert PourTask.aggregate([])["mean_poured_ml"] is None


def test_the_operator_judges_the_fill_once_and_then_only_watches_what_leaves():
    """The plan's expected onset comes from the fill it judged at its first look (off by its
    fill error) less what it saw pour out, never from the liquid's state later."""
    _scene, _world, task = _task()
    task.operator_plan({"fill_error": 0.1, "onset_error_deg": 3.0})
    assert task.params.fill_error == 0.1 and task.params.onset_error_deg == 3.0
    obs = task.perceive()
    operator = OPERATOR_STATE.new()
    task.decide(obs, 0.0, operator)
    assert task.state.judged_fill_ml == pytest.approx(1.1 * obs[O_IN_BOTTLE])
    # a later look at a bottle whose content changed unseen does not change the judgement
    later = list(obs)
    later[O_IN_BOTTLE] = 10.0
    task.decide(later, 0.1, operator)
    assert task.state.judged_fill_ml == pytest.approx(1.1 * obs[O_IN_BOTTLE])


def test_a_participant_sees_the_cup_where_its_perception_puts_it():
    _scene, world, task = _task()
    task.operator_plan({"seen_offset_x_m": 0.02, "seen_offset_y_m": -0.01})
    cup = world.pose_of("cup").position
    assert task.params.plan_cup == pytest.approx((cup[0] + 0.02, cup[1] - 0.01, cup[2]))
    assert task.params.miss_cup == pytest.approx(cup)  # a miss is judged against the cup itself
