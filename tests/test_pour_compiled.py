"""The pouring task compiled for the batch kernels against the pouring task itself: the liquid,
the task's step and metrics, what the operator sees and what its plan decides."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from phast.geometry import Pose, quat_from_axis_angle
from phast.kernels.liquid import liquid_step, onset_deg
from phast.kernels.records import STATE
from phast.kernels.task import DataBank, task_decide, task_perceive, task_step
from phast.scene import Scene, load_scene, scene_from_dict
from phast.sim.liquid import pour_onset_deg
from phast.tasks.pour import Observation, PouringPlan, PourTask
from phast.tasks.pour_choice import PourChoiceTask
from phast.tasks.pour_compiled import OBS_FIELDS, PARAMS, POUR_COMPILED
from phast.tasks.pour_compiled import STATE as POUR_STATE
from phast.tasks.pour_scenes import random_pour_scene
from phast.tasks.registry import COMPILED_TASKS, task_class

SCENE = load_scene()


class Pour:
    """A pouring task (the default scene's, else ``scene``'s, started with seed 0) and its
    compiled records (``settings``: the plan's)."""

    def __init__(self, settings: dict[str, float] | None = None,
                 scene: Scene | None = None) -> None:
        scene = scene or SCENE
        self.world = scene.build_world()
        self.task = task_class(scene)(scene, self.world)
        self.task.start()
        self.bank = DataBank()
        self.tp = np.zeros(1, PARAMS)
        self.ts = np.zeros(1, POUR_STATE)
        POUR_COMPILED.fill(self.tp[0], self.ts[0], self.task, settings or {}, self.bank)
        self.data = self.bank.array()
        self.plan = self.task.operator_plan(settings or {})


def _pose(x: float, y: float, z: float, tilt: float, azimuth: float) -> Pose:
    return Pose((x, y, z), quat_from_axis_angle((-math.sin(azimuth), math.cos(azimuth), 0.0),
                                                tilt))


poses = st.tuples(st.floats(0.3, 0.7), st.floats(-0.4, 0.1), st.floats(0.1, 0.35),
                  st.floats(0.0, 3.1), st.floats(-math.pi, math.pi))


def test_it_is_the_registered_compiled_form_of_pouring():
    assert COMPILED_TASKS.get("pour") is POUR_COMPILED
    assert POUR_COMPILED.TASK is PourTask


# --- the liquid and the task's step -----------------------------------------------------------

@njit(cache=False)
def _liquid(tp, ts, poses, dts, data, out):
    for k in range(poses.shape[0]):
        liquid_step(tp[0], ts[0], poses, k, dts[k], data)
        s = ts[0]
        out[k, 0] = s.in_bottle_ml
        out[k, 1] = s.poured_ml
        out[k, 2] = s.spilled_ml
        out[k, 3] = s.head_m
        out[k, 4] = s.tilt_deg
        out[k, 5] = s.flow_ml_s
        out[k, 6] = s.into_cup
        out[k, 7] = s.landing[0] if s.has_landing else math.nan
        out[k, 8] = s.left_ml


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(poses, st.sampled_from([0.0, 0.01, 0.02])), min_size=1, max_size=60))
@pytest.mark.slow
def test_liquid_pours_and_spills_like_the_liquid_model(steps):
    p = Pour()
    model = p.task.liquid
    arr = np.array([(*_pose(*q).position, *_pose(*q).quat) for q, _ in steps])
    got = np.zeros((len(steps), 9))
    _liquid(p.tp, p.ts, arr, np.array([dt for _, dt in steps]), p.data, got)
    for k, (q, dt) in enumerate(steps):
        model.step(_pose(*q), dt)
        want = (model.in_bottle_ml, model.poured_ml, model.spilled_ml, model.head_m,
                model.tilt_deg, model.flow_ml_s, float(model.into_cup),
                math.nan if model.landing is None else model.landing[0], model.left_ml)
        assert tuple(got[k]) == pytest.approx(want, rel=0, abs=0, nan_ok=True)


def test_onset_table_lookup():
    p = Pour()
    shape = p.task.shape
    for ml in (-5.0, 0.0, 1.0, 149.9, 400.0, 750.0, 846.0, 2000.0):
        assert onset_deg(p.data, int(p.tp[0]["onset_at"]), ml, shape.capacity_ml) == \
            pour_onset_deg(shape, ml)


@njit(cache=False)
def _steps(tp, ts, poses, dt, data, over):
    for k in range(poses.shape[0]):
        over[k] = task_step(tp[0], ts[0], poses, k, dt, data)


@settings(max_examples=60, deadline=None)
@given(st.lists(poses, min_size=1, max_size=80))
@pytest.mark.slow
def test_task_step_and_metrics_like_the_pouring_task(path):
    p = Pour()
    ref = Pour()
    bottle = ref.world.get("bottle")
    arr = np.array([(*_pose(*q).position, *_pose(*q).quat) for q in path])
    over = np.zeros(len(path), dtype=np.bool_)
    _steps(p.tp, p.ts, arr, 0.01, p.data, over)
    want_over = []
    for q in path:
        bottle.pose = _pose(*q)
        want_over.append(ref.task.step(0.01))
    assert over.tolist() == want_over
    outcome, metrics = POUR_COMPILED.result(p.task, p.tp[0], p.ts[0], True, 12.34)
    assert metrics == ref.task.metrics()
    assert outcome == ref.task.outcome(12.34)


# --- what the operator sees and wants ---------------------------------------------------------

@njit(cache=False)
def _perceive(tp, ts, obj, ring):
    task_perceive(tp[0], ts[0], obj, 1, ring, 0)


def _observation(row: np.ndarray) -> Observation:
    landing = (float(row[13]), float(row[14])) if row[12] else None
    return Observation(tuple(row[0:3]), tuple(row[3:6]), float(row[6]), float(row[7]),
                       float(row[8]), float(row[9]), float(row[10]), bool(row[11]), landing)


@settings(max_examples=40, deadline=None)
@given(poses)
@pytest.mark.slow
def test_the_operator_sees_what_the_task_shows(q):
    p = Pour()
    pose = _pose(*q)
    p.world.get("bottle").pose = pose
    p.task.liquid.step(pose, 0.01)
    p.ts[0]["flow_ml_s"] = p.task.liquid.flow_ml_s
    for key in ("in_bottle_ml", "poured_ml", "spilled_ml", "head_m"):
        p.ts[0][key] = getattr(p.task.liquid, key)
    p.ts[0]["into_cup"] = p.task.liquid.into_cup
    p.ts[0]["has_landing"] = p.task.liquid.landing is not None
    if p.task.liquid.landing is not None:
        p.ts[0]["landing"] = p.task.liquid.landing
    obj = np.zeros((3, 7))
    obj[1] = (*pose.position, *pose.quat)
    ring = np.zeros((1, OBS_FIELDS))
    _perceive(p.tp, p.ts, obj, ring)
    assert _observation(ring[0]) == p.task.perceive()


@njit(cache=False)
def _decide(tp, ts, s, ring, r, now, data, out):
    hold = task_decide(tp[0], ts[0], s[0], ring, r, now, data)
    g = s[0]
    for j in range(3):
        out[j] = g.i_v[j]
        out[4 + j] = g.i_lean[j]
        out[7 + j] = g.i_toward[j]
    out[3] = g.i_tilt
    return hold


observations = st.tuples(
    poses, st.floats(0.0, 800.0), st.floats(0.0, 200.0), st.floats(0.0, 20.0),
    st.sampled_from([0.0, 0.0, 30.0, 80.0, 150.0]), st.booleans(),
    st.one_of(st.none(), st.tuples(st.floats(0.4, 0.7), st.floats(-0.4, -0.1))))


def _seen(pose: Pose, in_bottle: float, poured: float, spilled: float, flow: float,
          into_cup: bool, landing: tuple[float, float] | None) -> Observation:
    w, x, y, z = pose.quat
    return Observation(pose.position,
                       (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
                       in_bottle, poured, spilled, 0.01, flow, into_cup, landing)


def _decides_alike(p: Pour, seen: Sequence[Observation]) -> list[str]:
    """Feed ``seen`` to the kernel's plan and to the pouring plan, one decision every 20 ms:
    the intent, the hold and the plan's state agree exactly after each; returns what the
    pouring plan's ``_lift`` gave each time it was asked (``"up"``, ``"forward"``, ``"none"``)."""
    plan = p.plan
    lifts: list[str] = []

    def lift(c: Sequence[float], g: Sequence[float]) -> tuple[float, float, float] | None:
        out = PouringPlan._lift(plan, c, g)
        lifts.append("none" if out is None else "up" if out[:2] == (0.0, 0.0) else "forward")
        return out

    plan._lift = lift  # type: ignore[method-assign]
    s = np.zeros(1, STATE)
    out = np.zeros(10)
    ring = np.zeros((1, OBS_FIELDS))
    ts = p.ts[0]
    now = 0.0
    for obs in seen:
        now += 0.02
        landing = obs.landing if obs.landing is not None else (0.0, 0.0)
        ring[0] = (*obs.centre, *obs.axis, obs.in_bottle_ml, obs.poured_ml, obs.spilled_ml,
                   obs.head_m, obs.flow_ml_s, float(obs.into_cup),
                   float(obs.landing is not None), *landing)
        hold = _decide(p.tp, p.ts, s, ring, 0, now, p.data, out)
        intent, want_hold = plan.decide(obs, now)
        assert hold == want_hold
        assert tuple(out) == (*intent.v, intent.tilt, *intent.lean, *intent.toward)
        assert bool(ts["in_position"]) == plan.in_position
        assert tuple(ts["offset"]) == tuple(plan.offset)
        assert float(ts["margin_deg"]) == plan.margin_deg
        assert float(ts["judged_fill_ml"]) == plan.judged_fill_ml
        assert float(ts["last_decision"]) == plan._last_decision
        assert tuple(ts["toward"]) == plan._toward
    return lifts


@pytest.mark.parametrize("settings_", [{}, {"stance_margin_m": 0.03, "tilt_slow": 0.4}])
@settings(max_examples=60, deadline=None)
@given(st.lists(observations, min_size=1, max_size=40))
@pytest.mark.slow
def test_the_plan_decides_like_the_pouring_plan(settings_, seen):
    p = Pour(settings_)
    _decides_alike(p, [_seen(_pose(*q), *rest) for q, *rest in seen])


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

_BASE = load_scene()
RANDOM = {f"random {i}": random_pour_scene(_BASE, 7, i) for i in (0, 9, 32, 71)}
"""Randomised scenes: three cups (two in the way); one cup and an obstacle; two cups and an
obstacle (twice)."""

plan_settings = st.fixed_dictionaries({
    "seen_offset_x_m": st.floats(-0.03, 0.03), "seen_offset_y_m": st.floats(-0.03, 0.03),
    "seen_offset_z_m": st.floats(-0.02, 0.02), "fill_error": st.floats(-0.3, 0.3),
    "onset_error_deg": st.floats(-8.0, 8.0), "lift_margin_m": st.floats(0.0, 0.08),
    "stance_margin_m": st.floats(0.0, 0.03)})


def _around(centre: Sequence[float]) -> st.SearchStrategy[Observation]:
    """Observations of a bottle anywhere within 0.45 m of the cup at ``centre``, from just
    below its rim to 0.3 m above it, the stream (if any) landing near it."""
    cx, cy, cz = centre
    pose = st.builds(lambda dx, dy, dz, tilt, az: _pose(cx + dx, cy + dy, cz + dz, tilt, az),
                     st.floats(-0.45, 0.45), st.floats(-0.45, 0.45), st.floats(-0.05, 0.3),
                     st.floats(0.0, 3.1), st.floats(-math.pi, math.pi))
    landing = st.one_of(st.none(), st.tuples(st.floats(cx - 0.1, cx + 0.1),
                                             st.floats(cy - 0.1, cy + 0.1)))
    return st.builds(_seen, pose, st.floats(0.0, 800.0), st.floats(0.0, 200.0),
                     st.floats(0.0, 20.0), st.sampled_from([0.0, 0.0, 0.0, 30.0, 80.0, 150.0]),
                     st.booleans(), landing)


SCENES = {"default": SCENE, "cluttered": CLUTTERED, **RANDOM}


@pytest.mark.parametrize("name", list(SCENES))
@settings(max_examples=60, deadline=None)
@given(data=st.data())
@pytest.mark.slow
def test_the_plan_sees_judges_and_lifts_like_the_pouring_plan(name, data):
    # The seen offset, the judged fill and onset, and the obstacles of the scene (the cups not
    # meant among them).
    p = Pour(data.draw(plan_settings), SCENES[name])
    cup = p.task._cup_pos
    _decides_alike(p, data.draw(st.lists(_around(cup), min_size=1, max_size=30)))


def test_obstacles_are_stored_once_per_set_with_their_count():
    p = Pour({}, CLUTTERED)
    boxes = p.plan.obstacles
    assert len(boxes) == 3 and int(p.tp[0]["n_obstacles"]) == 3
    at = int(p.tp[0]["obstacles_at"])
    assert p.data[at:at + 12].reshape(3, 4).tolist() == [list(b) for b in boxes]
    again = np.zeros(1, PARAMS)
    POUR_COMPILED.fill(again[0], np.zeros(1, POUR_STATE)[0], p.task, {}, p.bank)
    assert int(again[0]["obstacles_at"]) == at  # the same set is stored once
    assert int(Pour().tp[0]["n_obstacles"]) == 0
    three = Pour({}, RANDOM["random 0"])  # the two cups not meant stand in the way
    assert int(three.tp[0]["n_obstacles"]) == 2 == len(three.plan.obstacles)


def test_the_plan_sees_the_cup_offset_and_measures_the_miss_from_the_true_one():
    p = Pour({"seen_offset_x_m": 0.02, "seen_offset_y_m": -0.01, "seen_offset_z_m": 0.005,
              "fill_error": 0.2, "onset_error_deg": -3.0})
    cup = p.task._cup_pos
    tp = p.tp[0]
    assert tuple(tp["plan_cup"]) == (cup[0] + 0.02, cup[1] - 0.01, cup[2] + 0.005)
    assert tuple(tp["miss_cup"]) == cup
    assert (float(tp["fill_error"]), float(tp["onset_error_deg"])) == (0.2, -3.0)
    assert float(p.ts[0]["judged_fill_ml"]) < 0.0  # no look yet


def _lift_path(cup: Sequence[float]) -> list[Observation]:
    """A bottle that comes from just behind the crate low, rises, and goes on over it; that
    comes from further behind it low; that comes from the far side, where the way is clear."""
    upright = (0.0, 0.0)
    out = []
    for x, y, z in ((0.43, 0.16, 0.16), (0.43, 0.16, 0.24), (0.43, 0.16, 0.31),
                    (0.40, 0.30, 0.16), (0.40, 0.30, 0.33), (0.47, 0.02, 0.33),
                    (cup[0] - 0.02, cup[1] + 0.3, 0.2), (cup[0] + 0.23, cup[1] - 0.2, 0.2)):
        out.append(_seen(_pose(x, y, z, *upright), 700.0, 0.0, 0.0, 0.0, False, None))
    return out


def test_the_plan_lifts_over_an_obstacle_like_the_pouring_plan():
    p = Pour({"fill_error": -0.1}, CLUTTERED)
    lifts = _decides_alike(p, _lift_path(p.task._cup_pos))
    assert {"up", "forward", "none"} <= set(lifts)  # straight up, over it, and a clear way
    assert float(p.ts[0]["judged_fill_ml"]) == 700.0 * (1.0 - 0.1)


def test_the_compiled_form_pours_into_one_cup_and_says_so_otherwise():
    # One cup, its clearances and the table's are within the compiled form.
    assert POUR_COMPILED.unsupported(Pour().task) is None
    assert POUR_COMPILED.SEEDED_START is False
    scene = load_scene(str(Path(__file__).resolve().parents[1] / "activities" / "pour_choice.toml"))
    several = PourChoiceTask(scene, scene.build_world())
    several.start(3)
    assert several.liquid.others  # the cups not meant are counted apart
    assert "one cup" in (POUR_COMPILED.unsupported(several) or "")
