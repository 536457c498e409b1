"""A trial's simulated operator as the kernels' :data:`~phast.eval.batch.layout.OPERATOR`
record: the preset's delays and noise, the device of the controller's interface and the
pouring plan's constants, taken from the reference's own objects
(:class:`~phast.inputs.operators.SimulatedOperator`, :func:`~phast.inputs.devices.make_device`,
:class:`~phast.inputs.operators.PouringPlan`). One record per trial, so every trial may have
its own operator (virtual participants).
"""

from __future__ import annotations

import math

from phast.eval.batch.layout import Record
from phast.eval.batch.noise import noise_constants
from phast.eval.batch.scenes import TableBank
from phast.inputs.devices import (
    NOMINAL_RATE_RAD_S,
    NOMINAL_SPEED_M_S,
    ModalDevice,
    make_device,
)
from phast.inputs.noise import first_order_alpha
from phast.inputs.operators import OperatorPreset, PouringPlan, SimulatedOperator
from phast.scene import Scene
from phast.sim.liquid import BottleShape
from phast.world import World


def fill_operator(rec: Record, preset: OperatorPreset, scene: Scene, world: World,
                  interface: str, dt: float, bank: TableBank) -> None:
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
    device = make_device(interface)
    rec["modal"] = isinstance(device, ModalDevice)
    rec["k_v"] = device.k_v
    rec["k_w"] = device.k_w
    if isinstance(device, ModalDevice):
        rec["switch_time_s"] = device.switch_time_s
        rec["dominance"] = device.dominance
        rec["min_demand"] = device.min_demand
    b = scene.bottle
    plan = PouringPlan(world.get("cup").pose.position,
                       BottleShape(b.radius_m, b.height_m, b.neck_radius_m), scene.target_ml)
    rec["cup_centre"] = plan.cup_centre
    rec["target_ml"] = plan.target_ml
    rec["stance_back_m"] = plan.stance_back_m
    rec["stance_up_m"] = plan.stance_up_m
    rec["near_m"] = plan.near_m
    rec["far_m"] = plan.far_m
    rec["slow_m"] = plan.slow_m
    rec["flow_low_ml_s"] = plan.flow_low_ml_s
    rec["flow_high_ml_s"] = plan.flow_high_ml_s
    rec["tilt_fast"] = plan.tilt_fast
    rec["tilt_slow"] = plan.tilt_slow
    rec["caution_deg"] = plan.caution_deg
    rec["margin0_deg"] = plan.margin_deg
    rec["margin_rate_deg_s"] = plan.margin_rate_deg_s
    rec["track_deg"] = plan.track_deg
    rec["lean_gain"] = plan.lean_gain
    rec["shape"] = bank.index(plan.bottle)
    rec["capacity_ml"] = plan.bottle.capacity_ml
    rec["nominal_speed"] = NOMINAL_SPEED_M_S
    rec["nominal_rate"] = NOMINAL_RATE_RAD_S
    rec["step_rad"] = math.radians(2.0)
