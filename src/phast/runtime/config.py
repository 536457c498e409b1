"""What defines a trial: :class:`TrialConfig`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from phast.inputs.base import InputSource
from phast.inputs.presets import OperatorPreset
from phast.scene import Scene, load_scene

if TYPE_CHECKING:
    from phast.controller import Controller
    from phast.robots.base import Simulation


@dataclass(frozen=True)
class TrialConfig:
    """Everything that defines a trial. ``duration_s`` defaults to the scene's time limit.

    ``operator`` is a preset's name (``ideal``, ``joystick``, ``tremor``, ``bci``,
    ``space``, or one a user registered), an :class:`~phast.inputs.presets.OperatorPreset`, an
    input spec (``replay:FILE.csv``) or any :class:`~phast.inputs.base.InputSource`.
    ``robot`` overrides the robot made from ``sim``. ``time_ticks`` measures each tick's cost
    (``TrialResult.tick_us``).
    """

    controller: Controller
    scene: Scene = field(default_factory=load_scene)
    operator: str | OperatorPreset | InputSource = "ideal"
    seed: int = 0
    rate_hz: float = 100.0
    duration_s: float | None = None
    sim: str = "kinematic"
    realtime: bool = False
    robot: Simulation | None = None
    time_ticks: bool = True

    @property
    def dt(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def operator_name(self) -> str:
        op = self.operator
        if isinstance(op, str):
            return op
        return op.name
