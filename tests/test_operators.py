"""Simulated operators: presets, noise processes, devices, determinism (phast.inputs)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from phast.catalog import UnknownName
from phast.inputs.base import TrialView
from phast.inputs.interfaces import AssistedInterface, ModalInterface
from phast.inputs.noise import ar1, dropouts, lowpass_white, tremor
from phast.inputs.operators import SimulatedOperator, draw_noise
from phast.inputs.presets import OperatorPreset
from phast.inputs.registry import PRESETS
from phast.scene import load_scene
from phast.tasks import STILL, Intent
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
    for x, y in zip(vars(a.noise).values(), vars(b.noise).values(), strict=True):
        assert np.array_equal(x, y)


def test_noise_draw_depends_only_on_its_inputs():
    p = PRESETS.get("tremor")
    d1 = draw_noise(p, 5, 1000, DT)
    d2 = draw_noise(p, 5, 1000, DT)
    assert np.array_equal(d1.additive, d2.additive)
    assert not np.array_equal(d1.additive, draw_noise(p, 6, 1000, DT).additive)


def test_tremor_oscillates_in_its_band():
    rng = np.random.default_rng(0)
    x = tremor(rng, 4000, DT, 0.2, (8.0, 12.0))
    spectrum = np.abs(np.fft.rfft(x[:, 0] + x[:, 1] + x[:, 2]))
    freqs = np.fft.rfftfreq(4000, DT)
    peak = freqs[np.argmax(spectrum[1:]) + 1]
    assert 8.0 <= peak <= 12.0
    assert np.max(np.linalg.norm(x, axis=1)) <= 0.2 * 1.3 + 1e-9


def test_ar1_has_its_correlation_time_and_deviation():
    rng = np.random.default_rng(1)
    x = ar1(rng, 200_000, DT, 0.35, 0.3, dims=1)[:, 0]
    assert np.std(x) == pytest.approx(0.35, rel=0.05)
    lag1 = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert lag1 == pytest.approx(math.exp(-DT / 0.3), abs=0.01)


def test_lowpass_noise_has_its_deviation():
    rng = np.random.default_rng(2)
    x = lowpass_white(rng, 200_000, DT, 0.03, 5.0, dims=1)[:, 0]
    assert np.std(x[1000:]) == pytest.approx(0.03, rel=0.05)


def test_dropouts_happen_at_their_rate():
    rng = np.random.default_rng(3)
    mask = dropouts(rng, 100_000, DT, 0.2, (0.2, 1.0))  # 1000 s
    onsets = np.count_nonzero(mask[1:] & ~mask[:-1])
    assert 150 <= onsets <= 250
    # mean duration 0.6 s, mean gap 5 s: about 11 % of the time
    assert 0.07 <= mask.mean() <= 0.15


def test_bci_drops_out_and_space_arrives_late():
    bci = samples(SimulatedOperator("bci"), view(n=3000), 4)
    assert any(s == [] for s in bci)  # drop-outs deliver nothing
    space = samples(SimulatedOperator("space"), view(n=400), 0)
    first = next(k for k, s in enumerate(space) if s)
    assert first == round(1.3 / DT)  # the uplink's delay
    assert all(s[0][0] == pytest.approx(k * DT) for k, s in enumerate(space) if s)


def test_assisted_interface_turns_tilt_into_a_push_towards_the_cup():
    dev = AssistedInterface()
    axes = dev.axes(Intent((0.0, 0.0, 0.0), math.radians(15.0), (0, 0, 0), (0.0, 1.0, 0.0)), 0.0)
    assert axes == pytest.approx((0.0, 0.5, 0.0))
    axes = dev.axes(Intent((0.2, 0.0, 0.0), 0.0, (0, 0, 0), (1.0, 0.0, 0.0)), 0.0)
    assert math.hypot(*axes) == pytest.approx(1.0)  # saturated at full deflection


def test_modal_interface_switches_and_counts():
    dev = ModalInterface(switch_time_s=0.5)
    move = Intent((0.05, 0.0, 0.0), 0.0, (0, 0, 0), (1.0, 0.0, 0.0))
    tip = Intent((0.0, 0.0, 0.0), math.radians(15.0), (0, 0, 0), (1.0, 0.0, 0.0))
    axes = dev.axes(move, 0.0)
    assert dev.sample(axes) == pytest.approx((0.5, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert dev.axes(tip, 1.0) is None  # switching: no motion input
    assert dev.mode_switches == 1
    assert dev.axes(tip, 1.2) is None
    axes = dev.axes(tip, 1.6)
    # Tilt towards +x is a rotation about ẑ × x̂ = +y.
    assert dev.sample(axes) == pytest.approx((0.0, 0.0, 0.0, 0.0, 0.5, 0.0))
    assert dev.axes(STILL, 2.0) == (0.0, 0.0, 0.0)  # no demand: no switch
    assert dev.mode_switches == 1


def test_modal_operator_sends_six_components():
    out = samples(SimulatedOperator("joystick"), view("modal", n=50), 0)
    assert all(len(s[0][1]) == 6 for s in out if s)


def test_the_operator_cannot_see_the_controller():
    # What an operator is given at the start holds the world, not the controller.
    fields = set(vars(view()))
    assert fields == {"world", "task", "dt", "n_ticks", "interface"}


def test_the_operator_acts_on_what_the_task_lets_it_see():
    # Perception and plan come from the task: what the operator saw its reaction time ago.
    v = view(n=100)
    seen: list = []
    perceive = v.task.perceive

    def spy():
        seen.append(perceive())
        return seen[-1]

    v.task.perceive = spy  # type: ignore[method-assign]
    op = SimulatedOperator("joystick")
    op.start(v, 0)
    for k in range(50):
        op.read(k * DT)
    assert len(seen) == 50


def test_a_participant_brings_its_plan_settings():
    careful = OperatorPreset("careful", "the ideal operator with a wider stance margin",
                             plan=(("stance_margin_m", 0.03),))
    op = SimulatedOperator(careful)
    op.start(view(n=5), 0)
    assert op.plan is not None and op.plan.stance_margin_m == 0.03
    with pytest.raises(ValueError, match="no setting 'stance'"):
        SimulatedOperator(OperatorPreset("x", "y", plan=(("stance", 1.0),))).start(view(n=5), 0)


class _Plan:
    """Translate for the first half second, then tip: a mode switch in between."""

    def decide(self, seen, now_s):
        if now_s < 0.5:
            return Intent((0.1, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), 0.1
        return Intent((0.0, 0.0, 0.0), math.radians(15.0), (0.0, 0.0, 0.0),
                      (1.0, 0.0, 0.0)), 0.1


def test_the_decoder_starts_afresh_after_a_mode_switch():
    """With decoding, what was decoded for translation must not leak into the rotation axes:
    the low-pass restarts at zero in the new mode. Noise-free decoding isolates the filter."""
    clean = OperatorPreset("clean decoder", "2 Hz decoder low-pass, no noise",
                           decoder_cutoff_hz=2.0)
    op = SimulatedOperator(clean)
    v = view("modal", n=200)
    op.start(v, 0)
    op.plan = _Plan()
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
    v = view("modal", n=200)
    op.start(v, 0)
    op.plan = _Plan()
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
