"""What an input source is: something the runtime polls once per tick for new samples.

Sources are simulated operators (:mod:`phast.inputs.operators`), recorded input
(:mod:`phast.inputs.replay`) and devices. A source is started once per trial with a
:class:`TrialView` (what it may look at) and then polled with the tick's time; it returns the
samples that arrived since the last poll, each ``(t_s, values)`` (see
:mod:`phast.runtime.input_stage`, which validates them).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from phast.tasks.base import Task
from phast.world import World

Sample = tuple[float, Sequence[float]]
"""``(t_s, values)``: when the sample was produced (s from the trial's start) and its 3 or 6
components, normalised to [-1, 1], world frame (linear, then angular)."""

HOLD: tuple[float, ...] = ()
"""The values of a sample that says *hold now*: a source that knows its input must not move
the robot at this moment (a device unplugged, a faulted reading, a dead-man switch let go)
sends ``(t, HOLD)``; the input stage holds at once, without counting a rejected input."""


class InputError(RuntimeError):
    """An input device that cannot go on (disconnected, crashed); ends a trial cleanly."""


class InputEnded(InputError):
    """The person at the input ended the trial on purpose (a stop button, Ctrl-C); the message
    is the reason, in words."""


class SourceError(ValueError):
    """An input source that cannot be made: an unknown name or kind, a missing file or device."""


@dataclass(frozen=True)
class TrialView:
    """What an input source may see of a running trial.

    A simulated operator looks at the world and at the task (as a person looks at the table:
    the bottle, the cup, the stream — through :meth:`~phast.tasks.base.Task.perceive`), never
    at the controller. ``interface`` names the input interface the controller expects
    (``"assisted"`` or ``"modal"``, see :mod:`phast.controller`).
    """

    world: World
    task: Task
    dt: float
    n_ticks: int
    interface: str = "assisted"


class InputSource(Protocol):
    """Polled once per tick by the runtime.

    ``name`` labels the source in results; ``mode_switches`` counts the mode switches of a
    modal interface so far (0 for sources without one).
    """

    name: str
    @property
    def mode_switches(self) -> int: ...

    def start(self, view: TrialView, seed: int) -> None:
        """Prepare for a trial (reset state, draw the trial's noise from ``seed``)."""

    def read(self, t: float) -> Sequence[Sample]:
        """Samples that arrived since the last call, oldest first (may be empty)."""
