"""The simulated operator's reading (:func:`phast.arith.operator.operator_read`) compiled, as
the kernels run it, against the reference :class:`~phast.inputs.operators.SimulatedOperator`
(the same function in Python, with its own cursors, chunks of noise and Python records), tick
for tick, bit for bit.

Both drive the same scripted task (an intent per observed tick, so the observation delay and
the decision period show) while the controlled object turns under them (the hand-frame
interfaces read its orientation), for the built-in presets and virtual participants drawn
from the shipped distributions (and one with every participant effect exaggerated), through
every input interface. Compared per tick: the sample that reaches the input stage (or none),
the interface's mode, its switch counts and time, the intended effort and the decoder's
low-pass.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numba import njit

from phast.arith import jitable
from phast.arith.operator import (
    OPERATOR,
    SAMPLE_FIELDS,
    interval_cursor,
    next_switch,
    noise_tick,
    operator_read,
)
from phast.arith.records import I8, RecordType, field
from phast.arith.tasks import implement_hooks, intend
from phast.baselines.direct import DirectController
from phast.eval.batch.engine import start_state
from phast.eval.batch.person import person_arrays
from phast.eval.batch.program import Layout, compile_controller
from phast.eval.batch.scenes import fill_objects, fill_trial
from phast.geometry import Pose, quat_from_axis_angle, quat_mul
from phast.inputs.base import TrialView
from phast.inputs.interfaces import INTERFACES, operator_switches
from phast.inputs.noise import TrialNoise
from phast.inputs.operators import SimulatedOperator, operator_constants
from phast.inputs.participants import draw_participant
from phast.inputs.person import draw_trial_person
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.kernels.records import STATE_TYPE, TRIAL, pose_at
from phast.scene import load_scene

SCENE = load_scene()
DT = 0.01
N_TICKS = 1500
SCRIPT_FIELDS = 10
"""A scripted intent: v (3), w (3), push (3), hold (s)."""

# The scripted task's records. Their field names carry a digest of this file, so that the
# kernels compiled (and cached on disk) for them are compiled afresh when the hooks change.
_TAG = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:12]
SCRIPT_PARAMS = RecordType("ScriptParams", [field(f"script_params_{_TAG}", I8)])
SCRIPT_STATE = RecordType("ScriptState", [field(f"script_seen_{_TAG}", I8),
                                          field("perceived", I8)])


@jitable
def _step(tp: Any, ts: Any, pose: Any, dt: float, data: Any) -> bool:
    return False


@jitable
def _perceive(tp: Any, ts: Any, pose: Any, ring: Any, r: int) -> None:
    ring[r][0] = ts.perceived  # what is seen: the tick it was seen at
    ts.perceived += 1


@jitable
def _decide(tp: Any, ts: Any, s: Any, ring: Any, r: int, now: float, data: Any) -> float:
    at = int(ring[r][0]) * SCRIPT_FIELDS
    intend(s, data[at], data[at + 1], data[at + 2], data[at + 3], data[at + 4], data[at + 5],
           data[at + 6], data[at + 7], data[at + 8])
    return data[at + 9]


implement_hooks(SCRIPT_STATE, _step, _perceive, _decide)


class ScriptedTask:
    """The reference side of the script: its records, the script as its data."""

    OBS_FIELDS = 1

    def __init__(self, script: np.ndarray) -> None:
        self.params = SCRIPT_PARAMS.new()
        self.state = SCRIPT_STATE.new()
        self.data = script.ravel().tolist()

    def operator_plan(self, settings: dict[str, float]) -> None:
        pass


def script(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Intents that hold for a while, now mostly translation, now mostly rotation, sometimes
    nothing; and the controlled object's orientation per tick, turning."""
    rows = np.zeros((n, SCRIPT_FIELDS))
    k = 0
    while k < n:
        length = int(rng.integers(5, 80))
        kind = rng.integers(0, 4)
        v = rng.uniform(-0.12, 0.12, 3) * (1.0 if kind in (0, 2) else 0.05)
        tilt = rng.uniform(-1.5, 1.5) * (1.0 if kind in (1, 2) else 0.02)
        lean = rng.uniform(-0.4, 0.4, 3) * (1.0 if kind == 1 else 0.05)
        if kind == 3:
            v, tilt, lean = v * 0.0, 0.0, lean * 0.0
        heading = rng.uniform(-math.pi, math.pi)
        h = (math.cos(heading), math.sin(heading))
        w = (-h[1] * tilt + lean[0], h[0] * tilt + lean[1], lean[2])
        rows[k:k + length] = [*v, *w, tilt * h[0], tilt * h[1], 0.0, rng.uniform(0.0, 0.6)]
        k += length
    quats = np.zeros((n, 4))
    q = (1.0, 0.0, 0.0, 0.0)
    axis = np.array([0.3, -0.5, 0.8])
    for k in range(n):
        if k % 40 == 0:
            axis = rng.standard_normal(3)
            axis /= np.linalg.norm(axis)
        q = quat_mul(quat_from_axis_angle(tuple(axis), 0.01), q)
        quats[k] = q
    return rows, quats


@njit(cache=False)
def _run(state, oper, tp, ts, obs, send, quats, obj, c, motor, signal, decoder, tremor,
         drops, n_drops, person, data, dt, out):
    s = state[0]
    op = oper[0]
    sample = np.zeros(SAMPLE_FIELDS)
    nd = n_drops[0]
    nl = person.n_lapses[0]
    for k in range(quats.shape[0]):
        for j in range(4):
            obj[c, 3 + j] = quats[k, j]
        t = k * dt
        noise = noise_tick(s, op, k, motor[k], signal[k], decoder[k], tremor[k])
        s.drop_next, dropped = interval_cursor(drops[0], nd, s.drop_next, k)
        s.lapse_next, lapsed = interval_cursor(person.lapses[0], nl, s.lapse_next, k)
        spurious = False
        j = s.spurious_next
        if j < person.n_spurious[0] and t >= person.spurious_s[0, j]:
            s.spurious_next = j + 1
            spurious = True
        d_switch, fails = next_switch(s, op, person.switch_s[0], person.switch_fail[0])
        operator_read(s, op, tp[0], ts[0], k, t, pose_at(obj[c]), obs, send, noise, dropped,
                      lapsed, spurious, d_switch, fails, data, sample)
        for j in range(SAMPLE_FIELDS):
            out[k, j] = sample[j]
        out[k, 8] = s.mode
        out[k, 9] = s.mode_switches
        out[k, 10] = s.switch_s
        out[k, 11] = s.spurious_switches
        out[k, 12] = s.auto_switches
        out[k, 13] = s.intent_effort
        out[k, 14] = s.lp[0]
        out[k, 15] = s.lp[1]
        out[k, 16] = s.lp[2]


def kernel_ticks(preset: OperatorPreset, interface: str, seed: int, rows: np.ndarray,
                 quats: np.ndarray) -> np.ndarray:
    """Per tick: the sample (present, dims, 6), mode, switches, switch time, unmeant and
    automatic switches, intended effort, low-pass (3), from the kernel."""
    world = SCENE.build_world()
    layout = Layout.of(world)
    trial = np.zeros(1, TRIAL)
    oper = OPERATOR.zeros(1)
    state = STATE_TYPE.zeros(1)
    obj = np.zeros((len(layout.objects), 7))
    radius = np.zeros(len(layout.objects))
    kps = np.zeros((len(layout.objects), max(1, layout.max_keypoints), 3))
    fill_trial(trial[0], SCENE, world, layout, 1.0 / DT, None)
    fill_objects(obj, radius, kps, world, layout)
    OPERATOR.put(operator_constants(preset, interface, DT), oper[0])
    start_state(state[0], trial[0], obj, compile_controller(DirectController(), layout))
    n = len(quats)
    noise = TrialNoise(preset, seed, n + 1, DT)
    bufs = [np.zeros((n, 3)) for _ in range(4)]
    noise.fill(0, n, *bufs)
    drops = np.zeros((1, max(1, len(noise.drops)), 2), dtype=np.int64)
    if noise.drops:
        drops[0, :len(noise.drops)] = noise.drops
    n_drops = np.array([len(noise.drops)], dtype=np.int64)
    person = person_arrays([draw_trial_person(preset, seed, n + 1, DT,
                                              operator_switches(interface))])
    obs = np.zeros((int(oper[0]["see"]) + 1, 1))
    send = np.zeros((int(oper[0]["send"]) + 1, SAMPLE_FIELDS))
    out = np.zeros((n, 17))
    _run(state, oper, SCRIPT_PARAMS.zeros(1), SCRIPT_STATE.zeros(1), obs, send, quats,
         obj, layout.index(layout.controlled), *bufs, drops, n_drops, person,
         np.ascontiguousarray(rows.ravel()), DT, out)
    return out


def reference_ticks(preset: OperatorPreset, interface: str, seed: int, rows: np.ndarray,
                    quats: np.ndarray) -> tuple[list[Any], np.ndarray]:
    """The reference's samples per tick (a list of ``(t, values)``) and the same state
    columns as :func:`kernel_ticks` (8 onwards)."""
    world = SCENE.build_world()
    controlled = world.get(world.controlled)
    op = SimulatedOperator(preset)
    n = len(quats)
    op.start(TrialView(world, ScriptedTask(rows), DT, n, interface), seed)  # type: ignore[arg-type]
    samples = []
    logged = np.zeros((n, 17))
    for k in range(n):
        controlled.pose = Pose(controlled.pose.position, tuple(quats[k]))
        samples.append(op.read(k * DT))
        s = op.state
        logged[k, 8:] = (s.mode, s.mode_switches, s.switch_s, s.spurious_switches,
                         s.auto_switches, s.intent_effort, *s.lp)
    return samples, logged


def compare(preset: OperatorPreset, interface: str, seed: int) -> np.ndarray:
    rows, quats = script(np.random.default_rng(seed), N_TICKS)
    got = kernel_ticks(preset, interface, seed, rows, quats)
    samples, want = reference_ticks(preset, interface, seed, rows, quats)
    for k, sample in enumerate(samples):
        if not sample:
            assert got[k, 0] == 0.0, f"tick {k}: the kernel sent a sample, the reference none"
            continue
        ((t, values),) = sample
        assert t == k * DT
        assert got[k, 0] == 1.0, f"tick {k}: the reference sent {values}, the kernel none"
        dims = int(got[k, 1])
        assert dims == len(values)
        assert tuple(got[k, 2:2 + dims]) == tuple(values), f"tick {k}"
    np.testing.assert_array_equal(got[:, 8:], want[:, 8:])
    return got


def participant(base: str, index: int) -> OperatorPreset:
    return draw_participant(PRESETS.get(base), index, seed=2024)


EXAGGERATED = dataclasses.replace(
    PRESETS.get("bci"), name="exaggerated", switch_time_s=(0.6, 0.5), wrong_mode_p=0.3,
    spurious_switch_hz=0.8, lapse_rate_hz=0.4, lapse_s=(0.5, 0.5), fatigue_per_min=3.0,
    uplink_s=0.05)
"""Every participant effect, often enough to show in a short trial (and an uplink delay)."""

OPERATORS = {
    **{name: (lambda name=name: PRESETS.get(name)) for name in PRESETS.names()},
    **{f"{base}-p{i}": (lambda base=base, i=i: participant(base, i))
       for base in PRESETS.names() for i in (0, 1)},
    "exaggerated": lambda: EXAGGERATED,
}


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("name", list(OPERATORS))
@pytest.mark.slow
def test_the_kernel_operator_reads_like_the_reference(name, interface):
    compare(OPERATORS[name](), interface, seed=sum(map(ord, name + interface)))


@pytest.mark.parametrize("interface", ["modal", "modal-hand", "modal-auto", "six"])
def test_the_comparison_sees_every_effect(interface):
    """The exaggerated participant really switches, fails, is interrupted, lapses, and the
    decoder's low-pass restarts: the comparison above is not of idle operators."""
    got = compare(EXAGGERATED, interface, seed=7)
    present = got[:, 0] == 1.0
    assert present.sum() > N_TICKS // 2 and (~present).sum() > 0  # drop-outs and switches
    assert got[-1, 13] > 1.0  # intended effort, full deflection × s
    if interface == "six":
        assert not got[:, 8].any() and not got[-1, 9:13].any()
        both = np.abs(got[present, 2:5]).sum(axis=1) * np.abs(got[present, 5:8]).sum(axis=1)
        assert (both > 0.0).mean() > 0.9  # translation and rotation at once
        return
    assert got[:, 8].any() and not got[:, 8].all()  # both modes
    assert got[-1, 11] > 0  # unmeant switches
    if interface == "modal-auto":
        assert got[-1, 12] > 3 and got[-1, 9] == 0 and got[-1, 10] == 0.0
        return
    assert got[-1, 9] > 3 and got[-1, 12] == 0
    assert got[-1, 10] > 0.6 * got[-1, 9] * 0.3  # the drawn durations are summed
    lp = np.abs(got[:, 14:17]).sum(axis=1)
    assert (lp[1:] == 0.0).any() and (lp > 0.0).any()  # the low-pass restarts


def test_a_failed_switch_leaves_the_mode_and_costs_its_time():
    """With every switch failing, the operator keeps switching and never changes mode, in
    both engines (only unmeant switches change it)."""
    stuck = dataclasses.replace(EXAGGERATED, wrong_mode_p=1.0, spurious_switch_hz=0.0)
    got = compare(stuck, "modal", seed=3)
    assert not got[:, 8].any()
    assert got[-1, 9] > 3 and got[-1, 10] > 0.0
