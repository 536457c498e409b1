"""A scripted hand on SDL's virtual gamepad: it pours, as a person with a gamepad would.

:class:`StickScript` is an observer: after every tick it looks at the task as a simulated
operator does (the task's ``perceive()`` and ``operator_plan()``), turns the intent into the
three axes of an assisted interface (pushing towards the cup tips the bottle), and moves the
virtual gamepad's sticks so that the gamepad's default mapping reads those axes: the left stick
forward/back and left/right, the right stick up/down, each deflected past the deadzone by what
the radial deadzone takes away. The next tick's read of the gamepad sees it.
"""

from __future__ import annotations

import math

from phast.arith.operator import OPERATOR_STATE, interface_axes
from phast.devices.virtual import VirtualGamepad
from phast.inputs.operators import operator_constants
from phast.inputs.presets import PRESETS
from phast.runtime.observer import Observer, RunningTrial

DEADZONE = 0.10


def raw_for(value: float, deadzone: float = DEADZONE) -> float:
    """The stick deflection a deadzone maps to ``value`` (the inverse of its rescaling)."""
    if value == 0.0:
        return 0.0
    return math.copysign(deadzone + abs(value) * (1.0 - deadzone), value)


class StickScript(Observer):
    """Moves ``pad`` to pour (see the module docstring); presses ``start`` (stop) when done."""

    def __init__(self, pad: VirtualGamepad, *, press_stop_when_done: bool = False) -> None:
        self.pad = pad
        self.press_stop_when_done = press_stop_when_done
        self.interface = operator_constants(PRESETS.get("ideal"), "assisted", 0.01)
        self.operator = OPERATOR_STATE.new()
        self.moves = 0

    def on_start(self, trial: RunningTrial) -> None:
        trial.task.operator_plan()
        self.on_tick(trial)

    def on_tick(self, trial: RunningTrial) -> None:
        trial.task.decide(trial.task.perceive(), trial.t, self.operator)
        _, ux, uy, uz = interface_axes(self.operator, self.interface, trial.t, False,
                                       (1.0, 0.0, 0.0, 0.0), 0.0, False)
        n = math.hypot(ux, uy)
        k = raw_for(n) / n if n > 0.0 else 0.0
        pad = self.pad
        pad.set_axis("lefty", -ux * k)   # forward is SDL's −y
        pad.set_axis("leftx", -uy * k)   # left is SDL's −x
        pad.set_axis("righty", -raw_for(uz))
        self.moves += 1
