"""Serving: carry a full cup along a path around an obstacle to a tray (docs/design.md §7).

One concept per module, as pouring's: the task (:mod:`~phast.tasks.serve.task`), its records
(:mod:`~phast.tasks.serve.records`), its step (:mod:`~phast.tasks.serve.step`), the operator's
perception and plan (:mod:`~phast.tasks.serve.plan`), its views
(:mod:`~phast.tasks.serve.views`).
"""

from phast.tasks.serve.task import ServeTask
from phast.tasks.serve.views import PATH_RGBA, path_markers

__all__ = ["PATH_RGBA", "ServeTask", "path_markers"]
