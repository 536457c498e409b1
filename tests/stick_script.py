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

from phast.devices.virtual import VirtualGamepad
from phast.inputs.interfaces import AssistedInterface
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
        self.interface = AssistedInterface()
        self.plan = None
        self.moves = 0

    def on_start(self, trial: RunningTrial) -> None:
        self.plan = trial.task.operator_plan()
        self.on_tick(trial)

    def on_tick(self, trial: RunningTrial) -> None:
        assert self.plan is not None
        intent, _ = self.plan.decide(trial.task.perceive(), trial.t)
        ux, uy, uz = self.interface.axes(intent, trial.t) or (0.0, 0.0, 0.0)
        n = math.hypot(ux, uy)
        k = raw_for(n) / n if n > 0.0 else 0.0
        pad = self.pad
        pad.set_axis("lefty", -ux * k)   # forward is SDL's −y
        pad.set_axis("leftx", -uy * k)   # left is SDL's −x
        pad.set_axis("righty", -raw_for(uz))
        self.moves += 1
