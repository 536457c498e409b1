"""Pouring: from the bottle in the gripper into the cup on the table (docs/design.md §7).

One concept per module: the task (:mod:`~phast.tasks.pour.task`: its scene, records,
outcome and metrics), its records (:mod:`~phast.tasks.pour.records`), its step
(:mod:`~phast.tasks.pour.step`), what the simulated operator sees and wants
(:mod:`~phast.tasks.pour.plan`), what it shows people (:mod:`~phast.tasks.pour.views`) and
the study's randomised scenes (:mod:`~phast.tasks.pour.scenes`).
"""

from phast.tasks.pour.task import WATER_RGBA, PourTask, bottle_problems, rim_clearance_m

__all__ = ["WATER_RGBA", "PourTask", "bottle_problems", "rim_clearance_m"]
