"""The pouring tasks' hooks (phast.tasks.pour.step, phast.tasks.pour.plan, pour_choice's
step) compiled, as the batch kernels run them, against the same functions in Python on the
same records: the step and its metrics, what the operator sees and what its plan decides, bit
for bit, on the default scene, a cluttered one and the study's randomised scenes."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from importlib import resources
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

import phast.kernels  # noqa: F401  (the arithmetic compiles)
from phast.arith.assist import lift_over
from phast.arith.operator import OPERATOR_STATE
from phast.arith.tasks import task_decide, task_perceive, task_step
from phast.geometry import Pose, quat_from_axis_angle
from phast.kernels.records import pose_at
from phast.scene import Scene, load_scene, scene_from_dict
from phast.sim.liquid import pour_onset_deg
from phast.tasks.base import DataBank, Task
from phast.tasks.pour.records import O_FLOW, OBS_FIELDS
from phast.tasks.pour.scenes import random_pour_scene
from phast.tasks.registry import task_class

SCENE = load_scene()


def _scene_with(objects: dict[str, dict[str, object]]) -> Scene:
    data = tomllib.loads(resources.files("phast.data").joinpath("default_scene.toml")
                         .read_text(encoding="utf-8"))
    data["objects"] = objects
    return scene_from_dict(data, source="<test>")


CLUTTERED = _scene_with({
    # between the bottle's start and the cup, a rotated box, a jar and a ball
    "crate": {"shape": "box", "size_m": [0.06, 0.08, 0.14], "position_m": [0.45, 0.08],
              "rpy_deg": [0.0, 0.0, 30.0]},
    "jar": {"shape": "cylinder", "radius_m": 0.03, "height_m": 0.12,
            "position_m": [0.36, -0.18]},
    "ball": {"shape": "sphere", "radius_m": 0.03, "position_m": [0.70, -0.05, 0.03]},
})
"""The default scene with three obstacles of three shapes around the cup."""
RANDOM = {f"random {i}": random_pour_scene(SCENE, 7, i) for i in (0, 9, 32, 71)}
"""Randomised scenes (pouring into the cup meant): three cups (two in the way); one cup and
an obstacle; two cups and an obstacle (twice)."""
SCENES = {"default": SCENE, "cluttered": CLUTTERED, **RANDOM}


class Rows:
    """A task (``scene``'s, started with ``seed``, its plan with ``settings``) and its
    records as batch rows, with the tables in a batch's data."""

    def __init__(self, scene: Scene, seed: int = 0,
                 settings: dict[str, float] | None = None) -> None:
        self.world = scene.build_world()
        self.task: Task = task_class(scene)(scene, self.world)
        self.task.start(seed)
        self.task.operator_plan(settings or {})
        t = type(self.task)
        self.tp, self.ts = t.PARAMS.zeros(1), t.STATE.zeros(1)
        t.PARAMS.put(self.task.params, self.tp[0])
        t.STATE.put(self.task.state, self.ts[0])
        bank = DataBank()
        bank.offset(("something before",), lambda: [1.0, 2.0, 3.0])  # the tables move
        for name, offset in self.task.place_tables(bank).items():
            self.tp[0][name] = offset
        self.data = bank.array()

    def same_state(self) -> None:
        """The compiled state is the Python state, field for field."""
        t = type(self.task)
        back = t.STATE.new()
        t.STATE.take(self.ts[0], back)
        assert back.as_dict() == self.task.state.as_dict()


def _pose(x: float, y: float, z: float, tilt: float, azimuth: float) -> Pose:
    return Pose((x, y, z), quat_from_axis_angle((-math.sin(azimuth), math.cos(azimuth), 0.0),
                                                tilt))


def _rows(path: Sequence[Pose]) -> np.ndarray:
    return np.array([(*p.position, *p.quat) for p in path])


def around(centre: Sequence[float]) -> st.SearchStrategy[Pose]:
    """A bottle anywhere within 0.45 m of ``centre``, from just below its height to 0.3 m
    above, tilted anyhow."""
    cx, cy, cz = centre
    return st.builds(lambda dx, dy, dz, tilt, az: _pose(cx + dx, cy + dy, cz + dz, tilt, az),
                     st.floats(-0.45, 0.45), st.floats(-0.45, 0.45), st.floats(-0.05, 0.3),
                     st.floats(0.0, 3.1), st.floats(-math.pi, math.pi))


# --- the step ---------------------------------------------------------------------------

@njit(cache=False)
def _steps(tp, ts, poses, dt, data, over):  # type: ignore[no-untyped-def]
    for k in range(poses.shape[0]):
        over[k] = task_step(tp[0], ts[0], pose_at(poses[k]), dt, data)


@pytest.mark.parametrize("name", list(SCENES))
@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_the_step_compiled_is_the_step_in_python(name, data):
    r = Rows(SCENES[name], seed=data.draw(st.integers(0, 5)))
    cup = r.task.params.cup_pos
    path = data.draw(st.lists(around(cup), min_size=1, max_size=60))
    over = np.zeros(len(path), dtype=np.bool_)
    _steps(r.tp, r.ts, _rows(path), 0.01, r.data, over)
    want = []
    bottle = r.world.get(r.world.controlled)
    for pose in path:
        bottle.pose = pose
        want.append(r.task.step(0.01))
    assert over.tolist() == want
    r.same_state()


def test_pouring_into_another_cup_ends_the_trial():
    r = Rows(RANDOM["random 0"], seed=1)  # three cups
    task = r.task
    other = task.liquid.others[0]
    x0, y0 = other.rim_centre[0], other.rim_centre[1]
    bottle = r.world.get(r.world.controlled)
    for dx in np.linspace(-0.15, 0.15, 13):
        for dy in np.linspace(-0.15, 0.15, 13):
            probe = Rows(RANDOM["random 0"], seed=1)
            pose = _pose(x0 + dx, y0 + dy, 0.25, 1.9, math.atan2(-dy, -dx))
            probe.world.get(probe.world.controlled).pose = pose
            probe.task.step(0.01)
            if probe.task.state.other_ml[0] > 0.0:
                bottle.pose = pose
                over = [task.step(0.01) for _ in range(3000)]
                assert over[-1] and over.index(True) < 2999
                m = task.metrics()
                assert m["wrong_cup_ml"] >= task.target_ml and m["right_cup"] == 0
                assert task.outcome(12.34) == (False, "poured into the wrong cup")
                return
    raise AssertionError("no pose pours into the other cup")


# --- what the operator sees and wants ---------------------------------------------------

@njit(cache=False)
def _perceive(tp, ts, pose, ring):  # type: ignore[no-untyped-def]
    task_perceive(tp[0], ts[0], pose_at(pose), ring, 0)


@njit(cache=False)
def _decide(tp, ts, s, ring, now, data):  # type: ignore[no-untyped-def]
    return task_decide(tp[0], ts[0], s[0], ring, 0, now, data)


plan_settings = st.fixed_dictionaries({
    "seen_offset_x_m": st.floats(-0.03, 0.03), "seen_offset_y_m": st.floats(-0.03, 0.03),
    "seen_offset_z_m": st.floats(-0.02, 0.02), "fill_error": st.floats(-0.3, 0.3),
    "onset_error_deg": st.floats(-8.0, 8.0), "lift_margin_m": st.floats(0.0, 0.08),
    "stance_margin_m": st.floats(0.0, 0.03)})


def _seen(pose: Pose, in_bottle: float, poured: float, spilled: float, flow: float,
          into_cup: bool, landing: tuple[float, float] | None) -> list[float]:
    w, x, y, z = pose.quat
    return [*pose.position, 2.0 * (x * z + w * y), 2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y), in_bottle, poured, spilled, 0.01, flow,
            float(into_cup), float(landing is not None), *(landing or (0.0, 0.0))]


@pytest.mark.parametrize("name", list(SCENES))
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_the_plan_compiled_decides_as_in_python(name, data):
    r = Rows(SCENES[name], settings=data.draw(plan_settings))
    cx, cy, _ = r.task.params.cup_pos
    landing = st.one_of(st.none(), st.tuples(st.floats(cx - 0.1, cx + 0.1),
                                             st.floats(cy - 0.1, cy + 0.1)))
    seen = data.draw(st.lists(st.builds(
        _seen, around(r.task.params.cup_pos), st.floats(0.0, 800.0), st.floats(0.0, 200.0),
        st.floats(0.0, 20.0), st.sampled_from([0.0, 0.0, 0.0, 30.0, 80.0, 150.0]),
        st.booleans(), landing), min_size=1, max_size=30))
    s = OPERATOR_STATE.zeros(1)
    py = OPERATOR_STATE.new()
    ring = np.zeros((1, OBS_FIELDS))
    now = 0.0
    for row in seen:
        now += 0.02
        ring[0] = row
        hold = _decide(r.tp, r.ts, s, ring, now, r.data)
        assert hold == r.task.decide(row, now, py)
        back = OPERATOR_STATE.new()
        OPERATOR_STATE.take(s[0], back)
        assert back.as_dict() == py.as_dict()
        r.same_state()


@settings(max_examples=40, deadline=None)
@given(around((0.6, -0.2, 0.1)), st.floats(0.0, 0.02))
def test_the_operator_sees_what_the_task_shows(pose, dt):
    r = Rows(SCENE)
    r.world.get("bottle").pose = pose
    r.task.step(dt)
    type(r.task).STATE.put(r.task.state, r.ts[0])
    ring = np.zeros((1, OBS_FIELDS))
    _perceive(r.tp, r.ts, np.array([*pose.position, *pose.quat]), ring)
    assert tuple(ring[0]) == r.task.perceive()
    assert ring[0, O_FLOW] == r.task.state.flow_ml_s


# --- the plan's parts ---------------------------------------------------------------------

def test_the_operator_sees_the_onset_of_the_bottle_it_judges():
    r = Rows(SCENE)
    task = r.task
    for ml in (-5.0, 0.0, 1.0, 149.9, 400.0, 750.0, 846.0, 2000.0):
        from phast.arith.liquid import onset_deg

        assert onset_deg(task.data, task.params.onset_at, ml, task.params.plan_capacity_ml) == \
            pour_onset_deg(task.shape, ml)


def test_obstacles_are_stored_once_per_set_with_their_count():
    r = Rows(CLUTTERED)
    p = r.task.params
    assert p.n_obstacles == 3
    rows = np.asarray(r.data[int(r.tp[0]["obstacles_at"]):][:12]).reshape(3, 4)
    assert rows.tolist() == [list(b) for b in r.task._obstacle_boxes()]
    bank = DataBank()
    first = r.task.place_tables(bank)
    assert r.task.place_tables(bank) == first  # the same set is stored once
    assert Rows(SCENE).task.params.n_obstacles == 0
    assert Rows(RANDOM["random 0"]).task.params.n_obstacles == 2  # the cups not meant


def test_the_plan_lifts_straight_up_then_over_and_not_where_the_way_is_clear():
    boxes = [0.45, 0.08, 0.05, 0.14]  # (x, y, radius, top) of a crate
    g = (0.62, -0.08, 0.11)
    def lift(c: Any) -> str:
        lifted, dx, dy, _ = lift_over(boxes, 0, 1, *c, *g, 0.1, 0.07, 0.04)
        return "none" if not lifted else ("up" if (dx, dy) == (0.0, 0.0) else "forward")
    assert lift((0.40, 0.14, 0.16)) == "up"  # close behind it and low
    assert lift((0.40, 0.14, 0.31)) == "forward"  # high enough: on, above it
    assert lift((0.80, -0.2, 0.2)) == "none"  # coming from the far side
