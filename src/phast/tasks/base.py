"""What a task is: a scene's objects put to work, a success rule, metrics, and what a simulated
operator wants (docs/design.md §7).

A :class:`Task` subclass is made once per trial from the scene and the trial's world (after
the robot has connected, :meth:`Task.start` is called once); the runtime loop then calls
:meth:`Task.step` once per tick, after the robot moved, and knows nothing else of it. At the
end the loop asks :meth:`Task.outcome` (success, and the reason in words) and
:meth:`Task.metrics`.

A task is **its records, its hooks and its metrics**:

* records: its constants (:attr:`Task.params`, a record of its ``PARAMS`` type) and its state
  (:attr:`Task.state`, of its ``STATE`` type), made by :meth:`Task.start`; its tables (a
  liquid's surface, obstacles, paths) in a flat ``data`` array, placed by
  :meth:`Task.place_tables`;
* hooks: three functions over the records (:mod:`phast.arith.tasks`): the step, what an
  operator perceives, what its plan decides; written once, called by the reference engine in
  Python and compiled by the batch kernels (docs/design.md §17);
* metrics: ``METRICS`` and ``SERIES``, read from the records.

Everything else is for people: views (:meth:`Task.views`, figures as data), markers drawn into
frames, moments worth a frame, descriptions and report rows, aggregates and targets over many
trials. Nothing here is on the hot path but :meth:`Task.step`, which formats no strings and
allocates nothing it does not keep.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, NamedTuple

from phast.arith.records import RecordType
from phast.arith.tasks import task_decide, task_perceive, task_step
from phast.geometry import Vec3
from phast.robots.base import Marker
from phast.scene.model import Cylinder, Scene
from phast.tasks.views import TaskViews
from phast.world import World


class TaskError(ValueError):
    """A scene that a task cannot be set in (a missing object, a wrong shape, a bad setting)."""


class Intent(NamedTuple):
    """What a simulated operator wants the controlled object to do now (world frame, SI):
    a linear velocity ``v`` (m/s), an angular velocity ``w`` (rad/s, a rotation vector) and
    ``push``, the rotation as a 3-axis assisted interface expresses it (a push towards the
    target tips towards it, docs/design.md §5). The fields of an operator record's
    ``intent_v``, ``intent_w``, ``intent_push`` (:func:`phast.arith.tasks.intend`)."""

    v: Vec3
    w: Vec3
    push: Vec3


STILL = Intent((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
"""No motion wanted."""


class DataBank:
    """A flat table of numbers and the named tables in it, each once, found by its offset.

    The reference engine gives each task object one (:attr:`Task.data` is its values); the
    batch engine one for a batch, shared by its trials.
    """

    def __init__(self) -> None:
        self._offsets: dict[Hashable, int] = {}
        self._parts: list[Sequence[float]] = []
        self._size = 0

    def offset(self, key: Hashable, make: Callable[[], Any]) -> int:
        """The offset of table ``key`` (``make()`` builds it, numbers in a flat sequence or
        an array, the first time)."""
        if key not in self._offsets:
            import numpy as np

            part = np.ascontiguousarray(make(), dtype=float).ravel().tolist()
            self._offsets[key] = self._size
            self._parts.append(part)
            self._size += len(part)
        return self._offsets[key]

    def values(self) -> list[float]:
        """Every table, one after the other (what Python's arithmetic reads)."""
        return [v for part in self._parts for v in part] or [0.0]

    def array(self) -> Any:
        """:meth:`values` as a numpy array (what the kernels read)."""
        import numpy as np

        return np.asarray(self.values(), dtype=float)


TaskTable = tuple[str, Hashable, Callable[[], Any]]
"""A task's table: the ``PARAMS`` field holding its offset, its key (equal keys: one table)
and what builds it."""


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

    Subclasses declare ``NAME``, ``TITLE``, ``METRICS``, ``SERIES``, their record types
    ``PARAMS`` and ``STATE`` (whose type names the hooks, :func:`~phast.arith.tasks.implement_hooks`),
    ``OBS_FIELDS`` and ``PLAN_SETTINGS``; they fill the records in :meth:`start` and
    :meth:`operator_plan`, and implement :meth:`outcome`, :meth:`metrics` and :meth:`sample`.
    ``SEEDED_START``: whether :meth:`start` draws from the trial's seed (the batch engine
    shares one task object among the trials of a scene otherwise).
    """

    NAME: ClassVar[str] = ""
    TITLE: ClassVar[str] = ""
    METRICS: ClassVar[tuple[Metric, ...]] = ()
    SERIES: ClassVar[tuple[Series, ...]] = ()
    CHANNEL: ClassVar[str] = ""
    STATE_SCHEMA: ClassVar[dict[str, Any]] = {}
    PARAMS: ClassVar[RecordType]
    STATE: ClassVar[RecordType]
    OBS_FIELDS: ClassVar[int] = 0
    PLAN_SETTINGS: ClassVar[Mapping[str, float]] = {}
    SEEDED_START: ClassVar[bool] = False

    def __init__(self, scene: Scene, world: World) -> None:
        self.scene = scene
        self.world = world
        self.controlled = world.get(world.controlled)
        self.params: Any = self.PARAMS.new()
        self.state: Any = self.STATE.new()
        self.data: list[float] = [0.0]

    # --- the trial ---------------------------------------------------------------------
    def start(self, seed: int = 0) -> None:
        """Called once the robot is connected, before the first tick. ``seed`` is the trial's:
        what a task draws per trial (the goal an operator means) it draws from it, so that
        every controller meets the same draw. Subclasses fill the records and then call this
        (it places the tables)."""
        bank = DataBank()
        for name, offset in self.place_tables(bank).items():
            setattr(self.params, name, offset)
        self.data = bank.values()

    def tables(self) -> list[TaskTable]:
        """The task's tables (:data:`TaskTable`)."""
        return []

    def place_tables(self, bank: DataBank) -> dict[str, int]:
        """Put the task's tables into ``bank``; the ``PARAMS`` fields → their offsets."""
        return {name: bank.offset(key, make) for name, key, make in self.tables()}

    def step(self, dt: float) -> bool:
        """Advance what the task owns by ``dt`` seconds (the robot has moved); ``True`` ends
        the trial (the task's step hook)."""
        return task_step(self.params, self.state, self.controlled.pose, dt, self.data)

    def outcome(self, time_s: float) -> tuple[bool, str]:
        """Success and the reason, for a trial that :meth:`step` ended at ``time_s``."""
        raise NotImplementedError

    def metrics(self) -> dict[str, Any]:
        """The values of ``METRICS``, by name, in their declared order."""
        raise NotImplementedError

    def sample(self) -> tuple[float, ...]:
        """The values of ``SERIES`` now, in their declared order."""
        raise NotImplementedError

    def channel_state(self) -> dict[str, Any]:
        """What recordings write on ``CHANNEL`` each tick (plain data)."""
        return {}

    # --- the simulated operator --------------------------------------------------------
    def operator_plan(self, settings: Mapping[str, float] | None = None) -> None:
        """Set the operator's plan up for one participant: ``settings`` override
        ``PLAN_SETTINGS`` (an unknown name is a :class:`TaskError`); the plan's constants
        and state go into the records (:meth:`plan`)."""
        extra = sorted(set(settings or {}) - set(self.PLAN_SETTINGS))
        if extra:
            raise TaskError(f"the {self.NAME} plan has no setting {', '.join(map(repr, extra))} "
                            f"(settings: {', '.join(sorted(self.PLAN_SETTINGS))})")
        self.plan(dict(self.PLAN_SETTINGS) | {k: float(v) for k, v in (settings or {}).items()})

    def plan(self, settings: Mapping[str, float]) -> None:
        """Write the plan of these (complete) settings into the records."""

    def perceive(self) -> tuple[float, ...]:
        """What an operator sees of the task now: a row of ``OBS_FIELDS`` numbers (the
        perceive hook)."""
        row = [[0.0] * self.OBS_FIELDS]
        task_perceive(self.params, self.state, self.controlled.pose, row, 0)
        return tuple(row[0])

    def decide(self, seen: Sequence[float], now_s: float, operator: Any) -> float:
        """The plan's decision on the observation ``seen`` at ``now_s``: the intent into the
        operator record ``operator``; how long a move-and-wait operator holds it (s)."""
        return task_decide(self.params, self.state, operator, [list(seen)], 0, now_s,
                           self.data)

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
    def random_scene(cls, base: Scene, seed: int, index: int) -> Scene:
        """Scene ``index`` of a randomised sweep with ``seed`` (``phast eval --scenes
        random:N``), drawn around ``base``: a documented, seeded distribution that depends on
        ``(seed, index)`` alone. Raise :class:`TaskError` if the task has none."""
        raise TaskError(f"the task {cls.NAME!r} has no scene randomiser")

    @classmethod
    def scene_summary(cls, scene: Scene) -> dict[str, Any]:
        """What a (randomised) scene is, in a few numbers, for the study's tables and figures
        (pouring: the number of cups, the start distance, the fill, an obstacle or not)."""
        return {}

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
    if bottle.contents_ml <= 0.0:
        problems.append(f"{object_table(bottle.name)} fill_ml is 0: the bottle holds nothing to "
                        "pour")
    elif target > bottle.contents_ml:
        problems.append(f"target_ml {target:g} is more than the bottle holds "
                        f"({object_table(bottle.name)} fill_ml = {bottle.contents_ml:g})")
    for name in cups:
        shape = scene.object(name).shape
        if isinstance(shape, Cylinder) and target > shape.capacity_ml:
            problems.append(f"target_ml {target:g} is more than {name!r} holds "
                            f"({shape.capacity_ml:.0f} ml, {object_table(name)})")
    return problems
