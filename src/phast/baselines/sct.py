"""The Shared Control Template baseline: pouring written as an explicit finite-state machine.

The activity is the one of ``activities/pour.xml`` — the same four phases, the same palette
SCANs with the same parameters, the same thresholds — written the way a Shared Control
Template (Quere et al., ICRA 2020) writes it: states with an input mapping and active
constraints, and guarded transitions between neighbouring states. The machine remembers its
state between ticks and only checks the transitions leaving it; the PHAST tree re-decides from
its first phase on every tick. Because nodes and thresholds are shared, any difference in
outcome comes from that structure.

States (input mapping / active constraints)::

    free_motion  3-axis input → translation            / orientation kept
    approach     input along bottle→cup → translation  / on the line to the cup, upright
    tip          push towards the cup → tilt           / centre fixed, tilt axis from the cup
    pour         push towards the cup → tilt           / centre fixed, tilt axis from the cup

Transitions (between neighbouring regions of the (distance, tilt) plane, both directions,
with the thresholds of ``pour.xml``: 0.30 m, 0.15 m, 5°)::

    free_motion → pour         distance ≤ 0.30 m and tilt > 5°
    free_motion → approach     distance ≤ 0.30 m and tilt ≤ 5°
    approach → free_motion     distance > 0.30 m
    approach → pour            tilt > 5°
    approach → tip             distance < 0.15 m
    tip → pour                 tilt > 5°
    tip → approach             distance ≥ 0.15 m
    pour → free_motion         distance > 0.30 m
    pour → approach            distance ≥ 0.15 m and tilt ≤ 5°
    pour → tip                 distance < 0.15 m and tilt ≤ 5°

:func:`pour_hover_sct` is the same machine with one more state (``hover``, a slow final
approach), to measure what adding a phase costs (:mod:`phast.baselines.authoring`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from phast.baselines.fsm import CompiledStateMachine, State, StateMachine, Transition
from phast.controller import Interface
from phast.palette.conditions import Distance, Tilt
from phast.palette.scans import NOMINAL_SPEED_M_S, Direct, ProjectToLine, RotateAbout
from phast.world import World

#: Thresholds of ``activities/pour.xml`` (tests check them against the file).
FAR_M = 0.30  # beyond: free motion
CLOSE_M = 0.15  # below (upright): tipping
TILT_DEG = 5.0  # above (within FAR_M): pouring
#: The extra phase of :func:`pour_hover_sct`: between HOVER_M and CLOSE_M, creep slowly.
HOVER_M = 0.10
HOVER_SPEED = 0.03


class _Nodes:
    """Palette nodes for one bottle and one cup, named like the nodes of ``pour.xml``."""

    def __init__(self, bottle: str, cup: str) -> None:
        self.bottle = bottle
        self.cup = cup

    def distance(self, name: str, op: str, value: float) -> Distance:
        return Distance(name, a=self.bottle, b=self.cup, op=op, value=value)

    def tilt(self, name: str, op: str, value: float) -> Tilt:
        return Tilt(name, object=self.bottle, op=op, value=value)

    def free_motion(self) -> State:
        return State("free_motion", [Direct("move_freely", object=self.bottle,
                                                      speed=NOMINAL_SPEED_M_S)],
                     mapping="3-axis input to translation, world frame",
                     constraints=("orientation kept",))

    def approach(self) -> State:
        return State("approach", [ProjectToLine("project_to_cup", object=self.bottle,
                                                target=self.cup)],
                     mapping="input component along bottle→cup to translation",
                     constraints=("position on the line bottle→cup", "orientation kept"))

    def tip(self) -> State:
        return State("tip", [RotateAbout("tip_about_centre", object=self.bottle,
                                         point="centre", target=self.cup)],
                     mapping="push towards the cup to tilt, pull back to untilt",
                     constraints=("centre fixed", "tilt axis r = L1 × L2 from the cup's rim"))

    def pour(self) -> State:
        return State("pour", [RotateAbout("pour_about_centre", object=self.bottle,
                                          point="centre", target=self.cup)],
                     mapping="push towards the cup to tilt, pull back to untilt",
                     constraints=("centre fixed", "tilt axis r = L1 × L2 from the cup's rim"))


def pour_sct(bottle: str = "bottle", cup: str = "cup") -> StateMachine:
    """The pouring activity of ``activities/pour.xml`` as a Shared Control Template."""
    n = _Nodes(bottle, cup)
    d, tilt = n.distance, n.tilt
    return StateMachine(
        "PourSCT",
        [n.free_motion(), n.approach(), n.tip(), n.pour()],
        [
            Transition("free_motion", "pour", [d("near_cup", "le", FAR_M),
                                               tilt("tilted", "gt", TILT_DEG)]),
            Transition("free_motion", "approach", [d("near_cup", "le", FAR_M),
                                                   tilt("upright", "le", TILT_DEG)]),
            Transition("approach", "free_motion", [d("far_from_cup", "gt", FAR_M)]),
            Transition("approach", "pour", [tilt("tilted", "gt", TILT_DEG)]),
            Transition("approach", "tip", [d("close", "lt", CLOSE_M)]),
            Transition("tip", "pour", [tilt("tilted", "gt", TILT_DEG)]),
            Transition("tip", "approach", [d("not_close", "ge", CLOSE_M)]),
            Transition("pour", "free_motion", [d("far_from_cup", "gt", FAR_M)]),
            Transition("pour", "approach", [d("not_close", "ge", CLOSE_M),
                                            tilt("upright", "le", TILT_DEG)]),
            Transition("pour", "tip", [d("close", "lt", CLOSE_M),
                                       tilt("upright", "le", TILT_DEG)]),
        ],
        initial="free_motion",
    )


def pour_hover_sct(bottle: str = "bottle", cup: str = "cup") -> StateMachine:
    """:func:`pour_sct` with a ``hover`` state: upright and between ``HOVER_M`` and
    ``CLOSE_M`` from the cup, move slowly along the line; tipping starts below ``HOVER_M``.

    Compared with :func:`pour_sct`, approach ↔ tip gives way to approach ↔ hover ↔ tip, pour
    gets a transition to hover, and pour → tip changes its distance guard.
    """
    n = _Nodes(bottle, cup)
    d, tilt = n.distance, n.tilt
    hover = State("hover", [ProjectToLine("creep_to_cup", object=bottle, target=cup,
                                          speed=HOVER_SPEED)],
                  mapping="input component along bottle→cup to slow translation",
                  constraints=("position on the line bottle→cup", "orientation kept"))
    return StateMachine(
        "PourHoverSCT",
        [n.free_motion(), n.approach(), hover, n.tip(), n.pour()],
        [
            Transition("free_motion", "pour", [d("near_cup", "le", FAR_M),
                                               tilt("tilted", "gt", TILT_DEG)]),
            Transition("free_motion", "approach", [d("near_cup", "le", FAR_M),
                                                   tilt("upright", "le", TILT_DEG)]),
            Transition("approach", "free_motion", [d("far_from_cup", "gt", FAR_M)]),
            Transition("approach", "pour", [tilt("tilted", "gt", TILT_DEG)]),
            Transition("approach", "hover", [d("close", "lt", CLOSE_M)]),
            Transition("hover", "pour", [tilt("tilted", "gt", TILT_DEG)]),
            Transition("hover", "approach", [d("not_close", "ge", CLOSE_M)]),
            Transition("hover", "tip", [d("at_rim", "lt", HOVER_M)]),
            Transition("tip", "pour", [tilt("tilted", "gt", TILT_DEG)]),
            Transition("tip", "hover", [d("off_rim", "ge", HOVER_M)]),
            Transition("pour", "free_motion", [d("far_from_cup", "gt", FAR_M)]),
            Transition("pour", "approach", [d("not_close", "ge", CLOSE_M),
                                            tilt("upright", "le", TILT_DEG)]),
            Transition("pour", "hover", [d("close", "lt", CLOSE_M), d("off_rim", "ge", HOVER_M),
                                         tilt("upright", "le", TILT_DEG)]),
            Transition("pour", "tip", [d("at_rim", "lt", HOVER_M),
                                       tilt("upright", "le", TILT_DEG)]),
        ],
        initial="free_motion",
    )


@dataclass(frozen=True)
class SCTController:
    """The Shared Control Template baseline as a controller (``phast eval --baselines sct``).

    Driven like a PHAST tree through a 3-axis assisted device. Binding builds the machine for
    the world's controlled object and the cup, and starts it in ``free_motion``.
    """

    name: str = "sct"
    cup: str = "cup"
    interface: Interface = field(default="assisted")

    def machine(self, controlled: str) -> StateMachine:
        return pour_sct(bottle=controlled, cup=self.cup)

    def bind(self, world: World) -> CompiledStateMachine:
        return self.machine(world.controlled).compile(world)

