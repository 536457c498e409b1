"""The randomised pouring scenes: reproducible, valid, and drawn from the documented ranges."""

from __future__ import annotations

import math
from dataclasses import asdict

import pytest

from phast.scene import load_scene
from phast.tasks import task_class
from phast.tasks.pour import PourTask
from phast.tasks.pour.scenes import (
    CUP_NAMES,
    FILL_ML,
    random_pour_scene,
    scene_summary,
)


@pytest.fixture(scope="module")
def scenes():
    base = load_scene()
    return [random_pour_scene(base, 7, i) for i in range(40)]


def _plain(scene):
    data = asdict(scene)
    data.pop("source")
    return data


def test_the_same_seed_and_index_give_the_same_scene(scenes):
    base = load_scene()
    again = [random_pour_scene(base, 7, i) for i in (0, 5, 39)]
    assert [_plain(s) for s in again] == [_plain(scenes[i]) for i in (0, 5, 39)]
    other = random_pour_scene(base, 8, 0)
    assert _plain(other) != _plain(scenes[0])


def test_every_scene_is_valid_for_its_task_and_starts_clear(scenes):
    for scene in scenes:
        assert scene.task == "pour_choice"
        cls = task_class(scene)  # the task's own validation
        world = scene.build_world()
        task = cls(scene, world)
        task.start(0)
        assert task.obstacles.min_clearance_m >= 0.02
        assert task.goals[task.goal_index] == scene_summary(scene)["meant"]


def test_the_draws_cover_the_documented_ranges(scenes):
    summaries = [scene_summary(s) for s in scenes]
    assert {s["goals"] for s in summaries} == {1, 2, 3}
    assert all(FILL_ML[0] <= s["fill_ml"] <= FILL_ML[1] for s in summaries)
    distances = [s["start_distance_m"] for s in summaries]
    assert min(distances) < 0.15 and max(distances) > 0.30  # inside the inner shells too
    assert all(0.10 <= d <= 0.75 for d in distances)
    assert any(s["obstacle"] for s in summaries)
    for scene in scenes:
        assert list(scene.goals) == list(CUP_NAMES[:len(scene.goals)])
        for g in scene.goals:
            r = scene.object(g).cylinder().radius_m
            assert 0.03 <= r <= 0.05


def test_an_obstacle_stands_on_the_straight_line_to_the_cup_meant(scenes):
    found = 0
    for scene in scenes:
        if not scene.has("obstacle"):
            continue
        found += 1
        start = scene.object("bottle").pose.position
        cup = scene.object(scene_summary(scene)["meant"]).pose.position
        o = scene.object("obstacle").pose.position
        dx, dy = cup[0] - start[0], cup[1] - start[1]
        s = ((o[0] - start[0]) * dx + (o[1] - start[1]) * dy) / (dx * dx + dy * dy)
        assert 0.35 <= s <= 0.65
        off = abs((o[0] - start[0]) * dy - (o[1] - start[1]) * dx) / math.hypot(dx, dy)
        assert off < 1e-9
    assert found


def test_pouring_draws_random_scenes_and_other_tasks_have_none():
    base = load_scene()
    assert _plain(PourTask.random_scene(base, 3, 2)) == _plain(random_pour_scene(base, 3, 2))
    from phast.tasks.base import Task, TaskError

    with pytest.raises(TaskError, match="no scene randomiser"):
        Task.random_scene(base, 0, 0)
