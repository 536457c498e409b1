"""Input interfaces: how a simulated operator's intent becomes the components of a sample.

An operator's :class:`~phast.tasks.base.Intent` is what it wants the controlled object to do,
in the world frame: a linear velocity ``v`` (m/s), an angular velocity ``w`` (rad/s, a
rotation vector) and ``push``, how a 3-axis assisted interface expresses that rotation (for
pouring: a push along the horizontal direction to the cup at the tilt rate, so that pushing
towards the target tips towards it). An interface turns it into its three axes (normalised
to [-1, 1]; full deflection is what the operator expects to give the SCANs' nominal speeds,
:data:`~phast.palette.scans.NOMINAL_SPEED_M_S` and
:data:`~phast.palette.scans.NOMINAL_RATE_DEG_S`), and then into the sample the runtime
receives. (Real input devices are a separate matter: they produce samples themselves.)

:class:`AssistedInterface` (a 3-axis joystick for assisted controllers)
    The operator pushes where it wants the object to go, and, as such interfaces are taught
    (docs/design.md §5), pushes *towards the target* to pour and pulls back to stop:
    ``axes = v / v_full + push / ω_full``; what ``push`` does not say cannot be expressed.

:class:`ModalInterface` (a 3-axis joystick with a mode button: direct teleoperation; the
``modal`` interface, ``modal-hand`` with rotation in the hand's frame like the JACO's, and
``modal-auto``, whose mode the system switches: Herlant, Holladay & Srinivasa, HRI 2016)
    The axes command either translation (``v / v_full``) or rotation (``w / ω_full``),
    never both; the sample has 6 components,
    the inactive half zero. The operator switches mode when the other mode's demand clearly
    dominates (by 1.5×, and at least 0.1 of full deflection). A switch takes
    :data:`SWITCH_TIME_S` with no motion input (the hand leaves the stick for the button);
    switches are counted. Mode switching is a large part of the effort of such interfaces:
    Herlant, Holladay and Srinivasa (HRI 2016) measured about 17 % of task time spent on it
    with the Kinova JACO joystick. A virtual participant's switches take a lognormal time,
    sometimes do not take (``wrong_mode_p``: the operator switches again) and sometimes
    happen unmeant (:meth:`ModalInterface.spurious`); the draws come from the operator
    (:meth:`ModalInterface.set_draws`). With ``modal-hand`` the rotation axes are about the
    controlled object's own axes (the operator turns its world-frame wish into them). With
    ``modal-auto`` the system switches at the moment the operator would want it, at once,
    never wrongly (an optimistic model of automatic mode switching: a perfect predictor);
    those switches are not the operator's and are not counted.

:class:`SixAxisInterface` (``six``: simultaneous 6-D velocity, the standard of intracortical
BCIs, Collinger et al., Lancet 2013)
    Translation ``v / v_full`` and rotation ``w / ω_full`` at once, each saturated to unit
    length; no modes. The three noisy axes an operator model produces are the larger of the
    two commands; the other half is sent with the same error.

The interfaces' arithmetic is :mod:`phast.arith.operator` (:func:`~phast.arith.operator.interface_axes`,
:func:`~phast.arith.operator.interface_sample`); here are their constants.
"""

from __future__ import annotations

import math

from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S

SWITCH_TIME_S = 0.5
"""Time a mode switch takes, without motion input."""
DOMINANCE = 1.5
"""How much the other mode's demand must exceed the current one's for the operator to switch."""
MIN_DEMAND = 0.1
"""The least demand (fraction of full deflection) worth a switch."""

INTERFACES = ("assisted", "modal", "modal-hand", "modal-auto", "six")
"""The input interfaces a controller may ask for (:attr:`phast.controller.Controller.interface`)."""


def interface_constants(interface: str) -> dict[str, float | int]:
    """The operator record's interface fields (:data:`phast.arith.operator.OPERATOR`) for a
    controller's ``interface``: modal, hand frame, automatic switching, six axes, the gains
    (1 / nominal speed, 1 / nominal rate) and the modal interface's switching."""
    if interface not in INTERFACES:
        raise ValueError(f"unknown input interface {interface!r} ({', '.join(INTERFACES)})")
    modal = interface.startswith("modal")
    return {"modal": int(modal), "hand": int(interface in ("modal-hand", "modal-auto")),
            "auto": int(interface == "modal-auto"), "six": int(interface == "six"),
            "k_v": 1.0 / NOMINAL_SPEED_M_S, "k_w": 1.0 / math.radians(NOMINAL_RATE_DEG_S),
            "switch_time_s": SWITCH_TIME_S if modal else 0.0,
            "dominance": DOMINANCE if modal else 0.0, "min_demand": MIN_DEMAND if modal else 0.0}


def operator_switches(interface: str) -> bool:
    """Whether the operator of ``interface`` switches modes itself (a modal interface whose
    mode the system does not switch): its trials need the participant's switch draws."""
    return interface in ("modal", "modal-hand")
