"""Tasks: what a trial is for — a scene's objects, a success rule, metrics, what a simulated
operator wants and sees (docs/design.md §7).

:mod:`phast.tasks.base` says what a task is, :mod:`phast.tasks.views` what it shows,
:mod:`phast.tasks.collisions` watches the obstacles; :mod:`phast.tasks.pour` is pouring,
:mod:`phast.tasks.serve` serving a full cup along a path, :mod:`phast.tasks.pour_choice`
pouring into the cup the operator means; :data:`TASKS` (:mod:`phast.tasks.registry`) names
them.
"""

from phast.tasks.base import STILL, DataBank, Intent, Metric, Series, Task, TaskError
from phast.tasks.registry import TASKS, task_class

__all__ = [
    "STILL",
    "TASKS",
    "DataBank",
    "Intent",
    "Metric",
    "Series",
    "Task",
    "TaskError",
    "task_class",
]
