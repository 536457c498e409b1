"""What a task is: a scene's objects put to work, a success rule, metrics, and what a simulated
operator wants (docs/design.md §7).

A :class:`Task` subclass is made once per trial from the scene and the trial's world (after
the robot has connected, :meth:`Task.start` is called once); the runtime loop then calls
:meth:`Task.step` once per tick, after the robot moved, and knows nothing else of it. What the
task owns — a liquid, a path's progress, an obstacle's clearance — advances there; ``step``
returns ``True`` when the task is over (done or impossible). At the end the loop asks
:meth:`Task.outcome` (success, and the reason in words) and :meth:`Task.metrics`.

Around the loop the task answers for its objects:

* declarations: ``METRICS`` (what it measures; which go into ``trials.csv``, where) and
  ``SERIES`` (the per-tick values traces record, :meth:`Task.sample`), ``CHANNEL`` and
  ``STATE_SCHEMA`` for recordings (:meth:`Task.state`);
* the simulated operator (docs/design.md §8): :meth:`Task.perceive` is what a person sees of
  the task now, :meth:`Task.operator_plan` what it wants — a policy turning what it saw into an
  :class:`Intent`;
* views: :meth:`Task.views` (figures, as data), :meth:`Task.markers` (spheres drawn into
  rendered frames), :meth:`Task.moment` (a state worth a frame), :meth:`Task.describe` and
  :meth:`Task.report_rows` (words for people), and over many trials :meth:`Task.aggregate`
  (summary figures) and :meth:`Task.targets` (the study's targets).

Nothing here is on the hot path but :meth:`Task.step`, which formats no strings and allocates
nothing it does not keep.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, NamedTuple, Protocol

from phast.geometry import Vec3
from phast.robots.base import Marker
from phast.scene.model import Cylinder, Scene
from phast.tasks.views import TaskViews
from phast.world import World


class TaskError(ValueError):
    """A scene that a task cannot be set in (a missing object, a wrong shape, a bad setting)."""


class Intent(NamedTuple):
    """What a simulated operator wants the controlled object to do now (world frame, SI).

    ``v`` is a linear velocity (m/s); ``tilt`` a rate at which to tip the object's top towards
    ``toward`` (rad/s; the horizontal unit vector to the task's target); ``lean`` a small
    correcting rotation (rad/s, a world-frame rotation vector).
    """

    v: Vec3
    tilt: float
    lean: Vec3
    toward: Vec3


STILL = Intent((0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
"""No motion wanted."""


class OperatorPlan(Protocol):
    """A simulated operator's goal-seeking policy, in world terms (it never sees the tree)."""

    def decide(self, seen: Any, now_s: float) -> tuple[Intent, float]:
        """The intent for what was ``seen`` (a :meth:`Task.perceive` value) at ``now_s``, and
        how long (s) a move-and-wait operator would hold it."""
        ...


@dataclass(frozen=True)
class Metric:
    """One number a task reports at the end of a trial.

    ``place`` says where it stands among the loop's own metrics in ``phast run --json`` and
    ``trials.csv``: ``"outcome"`` right after success and time, ``"detail"`` after the input's
    and the loop's. ``column``: whether it is a column of ``trials.csv``.
    """

    name: str
    description: str
    unit: str = ""
    place: Literal["outcome", "detail"] = "detail"
    column: bool = True
    kind: Literal["float", "int"] = "float"


@dataclass(frozen=True)
class Series:
    """A per-tick value a task offers to traces and live views (:meth:`Task.sample`).

    ``feature`` names the condition feature it measures (``distance``, ``tilt``), if any;
    ``live`` marks values shown by live views, formatted with ``fmt``.
    """

    name: str
    label: str
    unit: str
    feature: str = ""
    live: bool = False
    fmt: str = ".2f"


class Task:
    """A task in one trial (see the module docstring for the lifecycle).

    Subclasses implement :meth:`step`, :meth:`outcome`, :meth:`metrics`, :meth:`sample`,
    :meth:`perceive` and :meth:`operator_plan`, and declare ``NAME``, ``TITLE``, ``METRICS``
    and ``SERIES``; the rest is optional.
    """

    NAME: ClassVar[str] = ""
    TITLE: ClassVar[str] = ""
    METRICS: ClassVar[tuple[Metric, ...]] = ()
    SERIES: ClassVar[tuple[Series, ...]] = ()
    CHANNEL: ClassVar[str] = ""
    STATE_SCHEMA: ClassVar[dict[str, Any]] = {}

    def __init__(self, scene: Scene, world: World) -> None:
        self.scene = scene
        self.world = world

    # --- the trial ---------------------------------------------------------------------
    def start(self, seed: int = 0) -> None:
        """Called once the robot is connected, before the first tick. ``seed`` is the trial's:
        what a task draws per trial (the goal an operator means) it draws from it, so that
        every controller meets the same draw."""

    def step(self, dt: float) -> bool:
        """Advance what the task owns by ``dt`` seconds (the robot has moved); ``True`` ends
        the trial."""
        raise NotImplementedError

    def outcome(self, time_s: float) -> tuple[bool, str]:
        """Success and the reason, for a trial that :meth:`step` ended at ``time_s``."""
        raise NotImplementedError

    def metrics(self) -> dict[str, Any]:
        """The values of ``METRICS``, by name, in their declared order."""
        raise NotImplementedError

    def sample(self) -> tuple[float, ...]:
        """The values of ``SERIES`` now, in their declared order."""
        raise NotImplementedError

    def state(self) -> dict[str, Any]:
        """What recordings write on ``CHANNEL`` each tick (plain data)."""
        return {}

    # --- the simulated operator --------------------------------------------------------
    def perceive(self) -> Any:
        """What an operator sees of the task now (kept and looked at later when it is late)."""
        raise NotImplementedError

    def operator_plan(self, settings: Mapping[str, float] | None = None) -> OperatorPlan:
        """What an operator wants; ``settings`` are the plan's parameters for one participant."""
        raise NotImplementedError

    # --- views -------------------------------------------------------------------------
    def markers(self) -> Sequence[Marker]:
        """Spheres drawn into a rendered frame now (a stream of liquid)."""
        return ()

    def moment(self) -> str | None:
        """A state worth a frame of its own, in words, while it holds (``None``: nothing)."""
        return None

    @classmethod
    def describe(cls, values: Mapping[str, Any]) -> str:
        """One line for people from metrics or a recorded state."""
        return ""

    @classmethod
    def report_rows(cls, metrics: Mapping[str, Any]) -> list[tuple[str, str]]:
        """Rows (label, text) of a trial report's table."""
        return []

    @classmethod
    def check_scene(cls, scene: Scene) -> None:
        """Raise :class:`TaskError` if the task cannot be set in ``scene``."""

    @classmethod
    def views(cls, scene: Scene) -> TaskViews:
        """The figures that show this task."""
        return TaskViews(figures=(), path_goal="", typical=())

    @classmethod
    def aggregate(cls, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """Summary figures of the task's metrics over the rows of one controller × operator."""
        return {}

    @classmethod
    def targets(cls, summary: Sequence[Mapping[str, Any]]) -> list[tuple[str, bool | None]]:
        """The study's targets for this task: (statement with the figure, met?)."""
        return []

    @classmethod
    def columns(cls, place: str) -> tuple[Metric, ...]:
        """The metrics that are columns of ``trials.csv`` at ``place``."""
        return tuple(m for m in cls.METRICS if m.column and m.place == place)


def object_table(name: str) -> str:
    """The scene file's table of the object ``name``: ``[bottle]``, ``[cup]`` or
    ``[objects.NAME]`` (to name the key of a problem)."""
    return f"[{name}]" if name in ("bottle", "cup") else f"[objects.{name}]"


def pour_problems(scene: Scene, cups: Sequence[str]) -> list[str]:
    """Why the held bottle cannot fill the cups ``cups`` to the scene's ``target_ml``: an empty
    bottle, a target over what it holds or over what a cup holds."""
    if scene.grasped is None or "target_ml" not in scene.task_settings:
        return []
    bottle = scene.object(scene.grasped)
    target = float(scene.task_settings["target_ml"])
    problems = []
    if bottle.fill_ml <= 0.0:
        problems.append(f"{object_table(bottle.name)} fill_ml is 0: the bottle holds nothing to "
                        "pour")
    elif target > bottle.fill_ml:
        problems.append(f"target_ml {target:g} is more than the bottle holds "
                        f"({object_table(bottle.name)} fill_ml = {bottle.fill_ml:g})")
    for name in cups:
        shape = scene.object(name).shape
        if isinstance(shape, Cylinder) and target > shape.capacity_ml:
            problems.append(f"target_ml {target:g} is more than {name!r} holds "
                            f"({shape.capacity_ml:.0f} ml, {object_table(name)})")
    return problems
