"""The pouring task compiled for the batch kernels against the pouring task itself: the liquid,
the task's step and metrics, what the operator sees and what its plan decides."""

from __future__ import annotations

import math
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
from phast.scene import load_scene
from phast.sim.liquid import pour_onset_deg
from phast.tasks.pour import Observation, PourTask
from phast.tasks.pour_choice import PourChoiceTask
from phast.tasks.pour_compiled import NOT_YET, OBS_FIELDS, PARAMS, POUR_COMPILED
from phast.tasks.pour_compiled import STATE as POUR_STATE
from phast.tasks.registry import COMPILED_TASKS

KERNELS_BEHIND = ("the batch kernels predate the study's pouring model (collisions, the operator's "
                  "judged fill, intended effort, hand-frame direct): until they are brought up to "
                  "it every pouring trial runs on the reference engine (tasks/pour_compiled.py)")


SCENE = load_scene()


class Pour:
    """A default-scene pouring task and its compiled records (``settings``: the plan's)."""

    def __init__(self, settings: dict[str, float] | None = None) -> None:
        self.world = SCENE.build_world()
        self.task = PourTask(SCENE, self.world)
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


@pytest.mark.xfail(strict=True, reason=KERNELS_BEHIND)
@pytest.mark.parametrize("settings_", [{}, {"stance_margin_m": 0.03, "tilt_slow": 0.4}])
@settings(max_examples=60, deadline=None)
@given(st.lists(observations, min_size=1, max_size=40))
def test_the_plan_decides_like_the_pouring_plan(settings_, seen):
    p = Pour(settings_)
    plan = p.plan
    s = np.zeros(1, STATE)
    out = np.zeros(10)
    ring = np.zeros((1, OBS_FIELDS))
    now = 0.0
    for q, in_bottle, poured, spilled, flow, into_cup, landing in seen:
        now += 0.02
        pose = _pose(*q)
        w, x, y, z = pose.quat
        obs = Observation(pose.position,
                          (2.0 * (x * z + w * y), 2.0 * (y * z - w * x),
                           1.0 - 2.0 * (x * x + y * y)),
                          in_bottle, poured, spilled, 0.01, flow, into_cup, landing)
        ring[0] = (*obs.centre, *obs.axis, in_bottle, poured, spilled, 0.01, flow,
                   float(into_cup), float(landing is not None),
                   *(landing if landing is not None else (0.0, 0.0)))
        hold = _decide(p.tp, p.ts, s, ring, 0, now, p.data, out)
        intent, want_hold = plan.decide(obs, now)
        assert hold == want_hold
        assert tuple(out) == (*intent.v, intent.tilt, *intent.lean, *intent.toward)
        assert bool(p.ts[0]["in_position"]) == plan.in_position
        assert tuple(p.ts[0]["offset"]) == tuple(plan.offset)
        assert float(p.ts[0]["margin_deg"]) == plan.margin_deg


def test_the_compiled_form_pours_into_one_cup_and_says_so_otherwise():
    # One cup, its clearances and the table's are within the compiled form.
    assert POUR_COMPILED.unsupported(Pour().task) is None
    assert POUR_COMPILED.SEEDED_START is False
    scene = load_scene(str(Path(__file__).resolve().parents[1] / "activities" / "pour_choice.toml"))
    several = PourChoiceTask(scene, scene.build_world())
    several.start(3)
    assert several.liquid.others  # the cups not meant are counted apart
    assert "one cup" in (POUR_COMPILED.unsupported(several) or "")
