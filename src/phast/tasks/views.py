"""What a task shows: the figures of its reports and of ``phast eval``, as data.

A task declares its views (docs/design.md §7) and the report and evaluation modules draw them;
no task draws anything itself, and no report names a task's objects. Every value plotted is a
:class:`~phast.tasks.base.Series` the trace recorded, or a metric of ``trials.csv``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Line:
    """One recorded series drawn as a line: ``scale`` multiplies the values (``× 10``)."""

    series: str
    label: str
    colour: str = "black"
    style: str = "-"
    width: float = 1.6
    scale: float = 1.0
    alpha: float = 1.0


@dataclass(frozen=True)
class Reference:
    """A horizontal line at ``value`` with its label (a target, a limit)."""

    value: float
    label: str
    colour: str = "#555555"
    style: str = "--"
    width: float = 1.0


@dataclass(frozen=True)
class Panel:
    """One plot over time (or one axis of it).

    ``feature`` names a condition feature (``distance``, ``tilt``): the tree's thresholds on
    it are drawn as dashed lines labelled with the condition's name and ``feature_unit``.
    ``legend`` is where the lines' legend goes (matplotlib's ``loc``), empty for none.
    """

    ylabel: str
    lines: tuple[Line, ...]
    feature: str = ""
    feature_unit: str = ""
    references: tuple[Reference, ...] = ()
    ylim: tuple[float | None, float | None] = (None, None)
    yticks: tuple[float, ...] = ()
    colour: str = ""
    legend: str = ""


@dataclass(frozen=True)
class Figure:
    """A figure of one trial's report: panels stacked over a shared time axis, each shaded by
    the active phase. ``title`` may use ``{controller}`` and ``{operator}``."""

    file: str
    title: str
    caption: str
    panels: tuple[Panel, ...]
    height_in: float = 5.6
    phase_legend: bool = True


@dataclass(frozen=True)
class Distribution:
    """A metric of ``trials.csv`` shown per controller and operator as box plots."""

    metric: str
    short: str
    ylabel: str
    title: str
    limit: Reference | None = None


@dataclass(frozen=True)
class SummaryColumn:
    """One of the task's summary figures (:meth:`~phast.tasks.base.Task.aggregate`) in a
    table: its key, its heading in the study report, its short heading in the terminal,
    and the digits shown."""

    key: str
    label: str
    short: str
    digits: int = 2


@dataclass(frozen=True)
class TaskViews:
    """Everything a task shows.

    ``figures``: the trial report's figures over time. ``path_goal``: the object the trial
    report's path figure is drawn around (from above, and from the side against the distance
    from its vertical axis). ``typical``: the panels (left axis, then an optional right axis)
    of the evaluation's typical-trial timeline. ``distributions``: the evaluation's box plots
    beside the completion time. ``summary``: the task's columns in summary tables.
    """

    figures: tuple[Figure, ...]
    path_goal: str
    typical: tuple[Panel, ...]
    distributions: tuple[Distribution, ...] = ()
    summary: tuple[SummaryColumn, ...] = ()
