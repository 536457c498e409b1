"""Simulated operators: presets, noise processes, devices, determinism (phast.inputs)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from phast.arith import jitable
from phast.arith.operator import OPERATOR_STATE, interface_axes, interface_sample, noise_tick
from phast.arith.records import RecordType, field
from phast.arith.tasks import implement_hooks, intend
from phast.catalog import UnknownName
from phast.inputs.base import TrialView
from phast.inputs.noise import TrialNoise, intervals, stream
from phast.inputs.operators import SimulatedOperator, operator_constants
from phast.inputs.presets import OperatorPreset
from phast.inputs.registry import PRESETS
from phast.scene import load_scene
from phast.tasks.pour import PourTask

DT = 0.01


def view(interface: str = "assisted", n: int = 600) -> TrialView:
    scene = load_scene()
    world = scene.build_world()
    task = PourTask(scene, world)
    task.start()
    return TrialView(world, task, DT, n, interface)


def samples(op: SimulatedOperator, v: TrialView, seed: int) -> list:
    op.start(v, seed)
    return [op.read(k * DT) for k in range(v.n_ticks)]


def test_presets_are_the_documented_ones():
    assert list(PRESETS) == ["ideal", "joystick", "tremor", "bci", "space"]
    for name in PRESETS:
        assert len(PRESETS.get(name).description) > 40  # numbers and sources are stated
    assert PRESETS.get("space").loop_delay_s == pytest.approx(2.8)
    space = PRESETS.get("space")
    assert space.uplink_s + space.downlink_s == pytest.approx(2.6)
    lo, hi = PRESETS.get("tremor").tremor_band_hz
    assert (lo, hi) == (8.0, 12.0)
    assert PRESETS.get("bci").decoder_cutoff_hz == 2.0
    with pytest.raises(UnknownName, match=r"unknown operator preset 'telepathy'.*bci"):
        PRESETS.get("telepathy")


def test_same_seed_same_input_and_other_seed_other_input():
    a = samples(SimulatedOperator("joystick"), view(), 7)
    b = samples(SimulatedOperator("joystick"), view(), 7)
    c = samples(SimulatedOperator("joystick"), view(), 8)
    assert a == b
    assert a != c


def test_ideal_operator_is_noise_free_and_pushes_towards_the_cup():
    out = samples(SimulatedOperator("ideal"), view(n=5), 0)
    (t, u), = out[0]
    assert t == 0.0 and len(u) == 3
    scene = load_scene()
    cup = scene.object("cup").pose.position
    b = scene.object("bottle").pose.position
    h = np.array([cup[0] - b[0], cup[1] - b[1]])
    assert np.dot(np.array(u[:2]), h / np.linalg.norm(h)) > 0.9


def test_noise_does_not_depend_on_the_controller():
    # The same preset and seed give the same noise whichever device the controller needs.
    a = SimulatedOperator("bci")
    a.start(view("assisted"), 3)
    b = SimulatedOperator("bci")
    b.start(view("modal"), 3)
    assert a._noise.drops == b._noise.drops
    bufs = [[np.zeros((100, 3)) for _ in range(4)] for _ in range(2)]
    a._noise.fill(0, 100, *bufs[0])
    b._noise.fill(0, 100, *bufs[1])
    assert all(np.array_equal(x, y) for x, y in zip(*bufs, strict=True))


def _noise(preset: OperatorPreset, seed: int, n: int) -> np.ndarray:
    """``n`` ticks of a preset's noise (additive, signal-scaled, decoder), as the operator
    computes it."""
    z = TrialNoise(preset, seed, n, DT)
    bufs = [np.zeros((n, 3)) for _ in range(4)]
    z.fill(0, n, *bufs)
    op = operator_constants(preset, "assisted", DT)
    s = OPERATOR_STATE.new()
    rows = [b.tolist() for b in bufs]
    return np.array([noise_tick(s, op, k, *(r[k] for r in rows)) for k in range(n)])


def test_noise_draw_depends_only_on_its_inputs():
    p = PRESETS.get("tremor")
    assert np.array_equal(_noise(p, 5, 1000), _noise(p, 5, 1000))
    assert not np.array_equal(_noise(p, 5, 1000), _noise(p, 6, 1000))


def test_tremor_oscillates_in_its_band():
    p = OperatorPreset("tremor only", "tremor", tremor_amplitude=0.2, tremor_band_hz=(8.0, 12.0))
    x = _noise(p, 0, 4000)[:, 0:3]
    spectrum = np.abs(np.fft.rfft(x[:, 0] + x[:, 1] + x[:, 2]))
    freqs = np.fft.rfftfreq(4000, DT)
    peak = freqs[np.argmax(spectrum[1:]) + 1]
    assert 8.0 <= peak <= 12.0
    assert np.max(np.linalg.norm(x, axis=1)) <= 0.2 * 1.3 + 1e-9


def test_ar1_has_its_correlation_time_and_deviation():
    p = OperatorPreset("decoder", "AR(1)", decoder_sigma=0.35, decoder_tau_s=0.3)
    x = _noise(p, 1, 100_000)[:, 6]
    assert np.std(x) == pytest.approx(0.35, rel=0.05)
    lag1 = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert lag1 == pytest.approx(math.exp(-DT / 0.3), abs=0.01)


def test_lowpass_noise_has_its_deviation():
    p = OperatorPreset("hand", "low-pass white", motor_sigma=0.03, motor_cutoff_hz=5.0)
    x = _noise(p, 2, 100_000)[:, 0]
    assert np.std(x[1000:]) == pytest.approx(0.03, rel=0.05)


def test_dropouts_happen_at_their_rate():
    drops = intervals(stream(3, 5), 100_000, DT, 0.2, (0.2, 1.0))  # 1000 s
    assert 150 <= len(drops) <= 250
    # mean duration 0.6 s, mean gap 5 s: about 11 % of the time
    assert 0.07 <= sum(b - a for a, b in drops) / 100_000 <= 0.15


def test_bci_drops_out_and_space_arrives_late():
    bci = samples(SimulatedOperator("bci"), view(n=3000), 4)
    assert any(s == [] for s in bci)  # drop-outs deliver nothing
    space = samples(SimulatedOperator("space"), view(n=400), 0)
    first = next(k for k, s in enumerate(space) if s)
    assert first == round(1.3 / DT)  # the uplink's delay
    assert all(s[0][0] == pytest.approx(k * DT) for k, s in enumerate(space) if s)


def _axes(interface: str, s, t: float, v=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0),
          push=(0.0, 0.0, 0.0)):  # type: ignore[no-untyped-def]
    op = operator_constants(PRESETS.get("ideal"), interface, DT)
    intend(s, *v, *w, *push)
    moving, x, y, z = interface_axes(s, op, t, False, (1.0, 0.0, 0.0, 0.0), 0.5, False)
    if not moving:
        return None
    out = [0.0] * 8
    interface_sample(out, True, s, op, x, y, z)
    return tuple(out[2:2 + int(out[1])])


def test_assisted_interface_turns_tilt_into_a_push_towards_the_cup():
    s = OPERATOR_STATE.new()
    tilt = math.radians(15.0)
    assert _axes("assisted", s, 0.0, push=(0.0, tilt, 0.0)) == pytest.approx((0.0, 0.5, 0.0))
    axes = _axes("assisted", s, 0.0, v=(0.2, 0.0, 0.0))
    assert math.hypot(*axes) == pytest.approx(1.0)  # saturated at full deflection


def test_modal_interface_switches_and_counts():
    s = OPERATOR_STATE.new()
    tilt = math.radians(15.0)
    tip = {"w": (0.0, tilt, 0.0)}  # tilt towards +x is a rotation about ẑ × x̂ = +y
    assert _axes("modal", s, 0.0, v=(0.05, 0.0, 0.0)) == \
        pytest.approx((0.5, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert _axes("modal", s, 1.0, **tip) is None  # switching: no motion input
    assert s.mode_switches == 1
    assert _axes("modal", s, 1.2, **tip) is None
    assert _axes("modal", s, 1.6, **tip) == pytest.approx((0.0, 0.0, 0.0, 0.0, 0.5, 0.0))
    assert _axes("modal", s, 2.0) == (0.0,) * 6  # no demand: no switch
    assert s.mode_switches == 1


def test_modal_operator_sends_six_components():
    out = samples(SimulatedOperator("joystick"), view("modal", n=50), 0)
    assert all(len(s[0][1]) == 6 for s in out if s)


def test_the_operator_cannot_see_the_controller():
    # What an operator is given at the start holds the world, not the controller.
    fields = set(vars(view()))
    assert fields == {"world", "task", "dt", "n_ticks", "interface"}


def test_the_operator_acts_on_what_the_task_lets_it_see():
    # Perception and plan come from the task: the operator's observations are the task's
    # rows, what it saw its reaction time ago (0.2 s: 20 ticks, a ring of 21).
    v = view(n=100)
    op = SimulatedOperator("joystick")
    op.start(v, 0)
    for k in range(50):
        op.read(k * DT)
    assert len(op._obs) == 21 and all(len(row) == v.task.OBS_FIELDS for row in op._obs)
    assert op._obs[49 % 21] == list(v.task.perceive())


def test_a_participant_brings_its_plan_settings():
    careful = OperatorPreset("careful", "the ideal operator with a wider stance margin",
                             plan=(("stance_margin_m", 0.03),))
    op = SimulatedOperator(careful)
    v = view(n=5)
    op.start(v, 0)
    height = v.task.shape.height_m
    assert v.task.params.stance_back_m == pytest.approx(0.5 * height + 0.03)
    with pytest.raises(ValueError, match="no setting 'stance'"):
        SimulatedOperator(OperatorPreset("x", "y", plan=(("stance", 1.0),))).start(view(n=5), 0)


PLAN_PARAMS = RecordType("TwoStepParams", [field("two_step_params")])
PLAN_STATE = RecordType("TwoStepState", [field("two_step_state")])


@jitable
def _no_step(tp, ts, pose, dt, data):  # type: ignore[no-untyped-def]
    return False


@jitable
def _no_look(tp, ts, pose, ring, r):  # type: ignore[no-untyped-def]
    pass


@jitable
def _two_steps(tp, ts, s, ring, r, now, data):  # type: ignore[no-untyped-def]
    """Translate for the first half second, then tip: a mode switch in between."""
    if now < 0.5:
        intend(s, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    else:
        intend(s, 0.0, 0.0, 0.0, 0.0, math.radians(15.0), 0.0, math.radians(15.0), 0.0, 0.0)
    return 0.1


implement_hooks(PLAN_STATE, _no_step, _no_look, _two_steps)


class _TwoSteps:
    OBS_FIELDS = 1

    def __init__(self) -> None:
        self.params, self.state, self.data = PLAN_PARAMS.new(), PLAN_STATE.new(), [0.0]

    def operator_plan(self, settings) -> None:  # type: ignore[no-untyped-def]
        pass


def _two_step_view(n: int) -> TrialView:
    v = view("modal", n=n)
    return TrialView(v.world, _TwoSteps(), DT, n, "modal")  # type: ignore[arg-type]


def test_the_decoder_starts_afresh_after_a_mode_switch():
    """With decoding, what was decoded for translation must not leak into the rotation axes:
    the low-pass restarts at zero in the new mode. Noise-free decoding isolates the filter."""
    clean = OperatorPreset("clean decoder", "2 Hz decoder low-pass, no noise",
                           decoder_cutoff_hz=2.0)
    op = SimulatedOperator(clean)
    op.start(_two_step_view(200), 0)
    out = [op.read(k * DT) for k in range(200)]
    values = [s[0][1] for s in out if s]
    first_rotation = next(vals for vals in values if any(vals[3:6]))
    alpha = 1.0 - math.exp(-2.0 * math.pi * 2.0 * DT)
    # The first rotation sample is one filter step from zero towards 0.5 about +y, not the
    # translation's ~1.0 carried over.
    assert first_rotation[4] == pytest.approx(alpha * 0.5, rel=1e-6)
    assert first_rotation[3] == pytest.approx(0.0, abs=1e-12)


def test_the_operator_logs_its_intended_effort_and_switch_time():
    op = SimulatedOperator("bci")
    op.start(_two_step_view(200), 0)
    for k in range(200):
        op.read(k * DT)
    counts = op.counts()
    # meant: 1.0 of full deflection for the translation ticks, 0.5 for the rotation ones,
    # nothing during the 0.5 s switch; the decoder's noise is not in it.
    assert counts["mode_switch_s"] == pytest.approx(0.5)
    translating = sum(1 for k in range(200) if k * DT < 0.5)
    rotating = 200 - translating - 50
    assert counts["intent_effort"] == pytest.approx((translating * 1.0 + rotating * 0.5) * DT,
                                                    abs=0.02)
