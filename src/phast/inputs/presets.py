"""Operator presets: the noise and delay of kinds of operators and input devices, by name.

A preset names a realistic level (docs/design.md §8); its numbers and their sources are in
its description and in :class:`OperatorPreset`. :data:`PRESETS` holds them — the built-in
ones (:data:`BUILTIN_PRESETS`) and whatever users add: ``PRESETS.add("mine",
OperatorPreset("mine", "...", reaction_s=0.4))``. A virtual participant is an
:class:`OperatorPreset` of its own, with the task's plan settings (``plan``) that make it who
it is.
"""

from __future__ import annotations

from dataclasses import dataclass

from phast.catalog import Catalog


@dataclass(frozen=True)
class OperatorPreset:
    """Noise and delay of one kind of operator and device. Fractions are of full deflection.

    ``reaction_s``
        visuomotor delay from seeing to moving (about 0.15-0.25 s for tracking tasks).
    ``downlink_s`` / ``uplink_s``
        transmission delays of remote operation: the operator sees the world late, and its
        input reaches the robot late.
    ``motor_sigma``, ``motor_cutoff_hz``
        additive hand noise, white noise through a first-order low-pass (a hand's bandwidth).
    ``signal_noise``
        signal-dependent noise: a Gaussian with standard deviation proportional to the
        commanded deflection (Harris and Wolpert, Nature 1998).
    ``tremor_amplitude``, ``tremor_band_hz``
        a tremor oscillation (frequency drawn per trial in the band).
    ``decoder_sigma``, ``decoder_tau_s``, ``decoder_cutoff_hz``
        brain-computer-interface decoding: AR(1) noise added to the decoded intent, then the
        decoder's low-pass.
    ``dropout_rate_hz``, ``dropout_s``
        moments when the decoder delivers nothing (no samples; the runtime's watchdog
        holds the robot once the last sample is too old).
    ``plan``
        settings of the task's plan for this operator, ``(name, value)`` pairs (e.g. the
        pouring plan's ``("stance_margin_m", 0.02)``); empty: the plan's defaults.

    What makes a virtual participant (docs/design.md §8; all off in the built-in presets but
    the mode switch's fixed 0.5 s; drawn per trial from the seed where random):

    ``perception_sigma_m``
        (lateral, depth) standard deviations (m) of the error in the seen position of the
        target, drawn once per trial; depth is along the line of sight (world x).
    ``fill_sigma``, ``onset_sigma_deg``
        relative error of the judged fill of a container and error (deg) of the judged tilt
        at which it pours, drawn once per trial (tasks whose plans judge them: pouring).
    ``switch_time_s``
        (median, sigma of ln) of a mode switch's duration, lognormal per switch.
    ``wrong_mode_p``
        probability that a mode switch does not take (the operator has to switch again).
    ``spurious_switch_hz``
        rate (Poisson) of mode switches the operator did not mean.
    ``lapse_rate_hz``, ``lapse_s``
        rate (Poisson) of attention lapses, with no input meant, and their (median, sigma of
        ln) duration.
    ``fatigue_per_min``
        growth of the hand's and the decoder's noise per minute of the trial (fraction).
    """

    name: str
    description: str
    reaction_s: float = 0.0
    downlink_s: float = 0.0
    uplink_s: float = 0.0
    motor_sigma: float = 0.0
    motor_cutoff_hz: float = 5.0
    signal_noise: float = 0.0
    tremor_amplitude: float = 0.0
    tremor_band_hz: tuple[float, float] = (8.0, 12.0)
    decoder_sigma: float = 0.0
    decoder_tau_s: float = 0.3
    decoder_cutoff_hz: float = 0.0
    dropout_rate_hz: float = 0.0
    dropout_s: tuple[float, float] = (0.2, 1.0)
    plan: tuple[tuple[str, float], ...] = ()
    perception_sigma_m: tuple[float, float] = (0.0, 0.0)
    fill_sigma: float = 0.0
    onset_sigma_deg: float = 0.0
    switch_time_s: tuple[float, float] = (0.5, 0.0)
    wrong_mode_p: float = 0.0
    spurious_switch_hz: float = 0.0
    lapse_rate_hz: float = 0.0
    lapse_s: tuple[float, float] = (0.8, 0.5)
    fatigue_per_min: float = 0.0

    @property
    def loop_delay_s(self) -> float:
        """Time from a change in the world to the operator's reaction reaching the robot."""
        return self.reaction_s + self.downlink_s + self.uplink_s


BUILTIN_PRESETS: tuple[OperatorPreset, ...] = (
    OperatorPreset(
        "ideal",
        "no delay, no noise: the plan executed exactly (an upper bound, not a person)",
    ),
    OperatorPreset(
        "joystick",
        "an able-bodied person with a joystick: 0.2 s visuomotor delay; hand noise 3 % of "
        "full deflection below 5 Hz plus 5 % signal-dependent noise (Harris & Wolpert "
        "1998)",
        reaction_s=0.2, motor_sigma=0.03, motor_cutoff_hz=5.0, signal_noise=0.05,
    ),
    OperatorPreset(
        "tremor",
        "the joystick operator with a tremor of 20 % of full deflection at 8-12 Hz, the "
        "band of enhanced physiological and essential tremor (Elble & Koller, Tremor, "
        "1990); the amplitude is that of a clinically visible tremor, not of the tiny "
        "physiological one",
        reaction_s=0.2, motor_sigma=0.03, motor_cutoff_hz=5.0, signal_noise=0.05,
        tremor_amplitude=0.20, tremor_band_hz=(8.0, 12.0),
    ),
    OperatorPreset(
        "bci",
        "a brain-computer interface: 0.3 s delay; decoding noise AR(1) with standard "
        "deviation 35 % of full scale and 0.3 s correlation time, the decoder's 2 Hz "
        "low-pass; drop-outs of 0.2-1.0 s at 0.2 per second. Decoded velocity of "
        "intracortical BCIs is this noisy and smoothed at a few hertz (Hochberg et al., "
        "Nature 2012; Collinger et al., Lancet 2013)",
        reaction_s=0.3, decoder_sigma=0.35, decoder_tau_s=0.3, decoder_cutoff_hz=2.0,
        dropout_rate_hz=0.2, dropout_s=(0.2, 1.0),
    ),
    OperatorPreset(
        "space",
        "the joystick operator on Earth driving a robot on the Moon: 2.6 s round trip "
        "(1.3 s each way, the Earth-Moon light time), working by move and wait",
        reaction_s=0.2, downlink_s=1.3, uplink_s=1.3, motor_sigma=0.03,
        motor_cutoff_hz=5.0, signal_noise=0.05,
    ),
)
"""The presets that come with PHAST: ideal, joystick, tremor, bci, space."""

PRESETS: Catalog[OperatorPreset] = Catalog("operator preset", {p.name: p for p in BUILTIN_PRESETS})
"""Preset name → :class:`OperatorPreset` (``phast run --operator NAME``)."""
