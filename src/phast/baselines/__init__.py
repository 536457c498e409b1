"""Baseline controllers to compare PHAST trees with, and the registry that names them.

``direct`` is plain teleoperation through a modal 3-axis interface
(:mod:`phast.baselines.direct`); ``sct`` is the pouring activity as a Shared Control Template
state machine (:mod:`phast.baselines.sct`) on the state-machine engine of
:mod:`phast.baselines.fsm`; :mod:`phast.baselines.authoring` compares the authoring sizes of
trees and machines. :data:`BASELINES` (:mod:`phast.baselines.registry`) names them all; a new
baseline is a module here and an entry there.
"""

from phast.baselines.direct import DirectController
from phast.baselines.fsm import (
    CompiledStateMachine,
    MachineError,
    State,
    StateMachine,
    Transition,
    tree_to_fsm,
)
from phast.baselines.registry import BASELINES, load_controller, make_baseline
from phast.baselines.sct import SCTController, pour_hover_sct, pour_sct

__all__ = [
    "BASELINES",
    "CompiledStateMachine",
    "DirectController",
    "MachineError",
    "SCTController",
    "State",
    "StateMachine",
    "Transition",
    "load_controller",
    "make_baseline",
    "pour_hover_sct",
    "pour_sct",
    "tree_to_fsm",
]
