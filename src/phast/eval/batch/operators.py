"""A trial's simulated operator as the kernels' :data:`~phast.kernels.records.OPERATOR`
record: the preset's delays, noise and fatigue and the controller's input interface (modal
or not, hand frame, automatic switching, six axes), taken from the reference's own
objects (:class:`~phast.inputs.operators.SimulatedOperator`,
:func:`~phast.inputs.interfaces.make_interface`). One record per trial, so every trial may
have its own operator (virtual participants). The operator's plan is the task's (its
compiled form fills it, with the preset's plan settings).
"""

from __future__ import annotations

from phast.eval.batch.noise import noise_constants
from phast.eval.batch.person import SWITCH_DRAWS
from phast.inputs.interfaces import ModalInterface, SixAxisInterface, make_interface
from phast.inputs.noise import first_order_alpha
from phast.inputs.operators import SimulatedOperator
from phast.inputs.presets import OperatorPreset
from phast.kernels.records import Record


def fill_operator(rec: Record, preset: OperatorPreset, interface: str, dt: float) -> None:
    """Write the operator record of one trial (what ``SimulatedOperator.start`` sets up)."""
    p = preset
    op = SimulatedOperator(p)
    rec["see"] = max(0, round((p.reaction_s + p.downlink_s) / dt))
    rec["send"] = max(0, round(p.uplink_s / dt))
    rec["every"] = max(1, round(op.decision_period_s / dt))
    rec["move_wait"] = p.loop_delay_s >= 0.5
    rec["loop_delay_s"] = p.loop_delay_s
    for key, value in noise_constants(p, dt).items():
        rec[key] = value
    rec["decoding"] = p.decoder_sigma > 0.0 or p.decoder_cutoff_hz > 0.0
    rec["decoder_alpha"] = first_order_alpha(p.decoder_cutoff_hz, dt)
    rec["fatigue"] = p.fatigue_per_min / 60.0
    rec["dt"] = dt
    device = make_interface(interface, lambda: (1.0, 0.0, 0.0, 0.0))
    rec["modal"] = isinstance(device, ModalInterface)
    rec["six"] = isinstance(device, SixAxisInterface)
    rec["k_v"] = device.k_v
    rec["k_w"] = device.k_w
    if isinstance(device, ModalInterface):
        rec["hand"] = device.orientation is not None
        rec["auto"] = device.auto
        rec["switch_time_s"] = device.switch_time_s
        rec["dominance"] = device.dominance
        rec["min_demand"] = device.min_demand
        rec["switch_draws"] = 0 if device.auto else SWITCH_DRAWS


def operator_switches(interface: str) -> bool:
    """Whether the operator of ``interface`` switches modes itself (a modal interface whose
    mode the system does not switch): its trials need the participant's switch draws."""
    device = make_interface(interface, lambda: (1.0, 0.0, 0.0, 0.0))
    return isinstance(device, ModalInterface) and not device.auto
