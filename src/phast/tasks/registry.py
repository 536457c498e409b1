"""The tasks by name (the ``task`` key of a scene file).

Each entry is a :class:`~phast.tasks.base.Task` subclass. Built in, named lazily: ``pour``
(:mod:`phast.tasks.pour`), ``serve`` (:mod:`phast.tasks.serve`) and ``pour_choice``
(:mod:`phast.tasks.pour_choice`). Add your own with ``TASKS.add("serve", ServeTask)`` or
``TASKS.add("serve", "mypackage.serve:ServeTask")``. A task whose records name hooks
(:mod:`phast.arith.tasks`) runs on the batch evaluator too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from phast.catalog import Catalog, EntryUnavailable, UnknownName
from phast.tasks.base import TaskError

if TYPE_CHECKING:
    from phast.scene.model import Scene
    from phast.tasks.base import Task

TASKS: Catalog[type[Task]] = Catalog("task", {
    "pour": "phast.tasks.pour:PourTask",
    "serve": "phast.tasks.serve:ServeTask",
    "pour_choice": "phast.tasks.pour_choice:PourChoiceTask",
})
"""Task name → task class."""

def task_class(scene: Scene) -> type[Task]:
    """The task ``scene`` names, checked against the scene; raises :class:`TaskError`."""
    try:
        cls = TASKS.get(scene.task)
    except (UnknownName, EntryUnavailable) as exc:
        raise TaskError(f"{scene.source or scene.name}: {exc}") from None
    cls.check_scene(scene)
    return cls
