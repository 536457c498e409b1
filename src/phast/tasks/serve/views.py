"""What serving shows people: descriptions, report rows, figures and aggregates."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from phast.paths import PathCurve
from phast.robots.base import Marker
from phast.scene.model import Scene
from phast.tasks.collisions import collision_summary
from phast.tasks.views import Distribution, Figure, Line, Panel, Reference, SummaryColumn, TaskViews

PATH_RGBA = (0.15, 0.65, 0.3, 0.7)
"""The colour of the path's dots in rendered frames."""


class ServeViews:
    """The serving task's views (mixed into :class:`~phast.tasks.serve.task.ServeTask`)."""

    @classmethod
    def describe(cls, values: Mapping[str, Any]) -> str:
        parts = []
        if "progress" in values:
            parts.append(f"{100.0 * float(values['progress']):.0f} % along the path")
        if "place_error_m" in values:
            parts.append(f"{100.0 * float(values['place_error_m']):.1f} cm from the set-down "
                         "point")
        if "spilled_ml" in values:
            parts.append(f"spilled {float(values['spilled_ml']):.1f} ml")
        if values.get("min_clearance_m") is not None:
            parts.append(f"closest {100.0 * float(values['min_clearance_m']):.1f} cm to an "
                         "obstacle")
        if values.get("collision"):
            parts.append("collided")
        return ", ".join(parts)

    @classmethod
    def report_rows(cls, metrics: Mapping[str, Any]) -> list[tuple[str, str]]:
        clear = metrics.get("min_clearance_m")
        return [
            ("set down", f"{100.0 * float(metrics.get('place_error_m', 0)):.1f} cm from the "
                         "point"),
            ("spilled", f"{float(metrics.get('spilled_ml', 0)):.1f} ml of "
                        f"{float(metrics.get('fill_ml', 0)):.0f} ml"),
            ("closest to an obstacle", "—" if clear is None else
             f"{100.0 * float(clear):.1f} cm ({metrics.get('closest_obstacle', '')})"),
            ("collision", "yes" if metrics.get("collision") else "no"),
        ]

    @classmethod
    def views(cls, scene: Scene) -> TaskViews:
        timeline = Figure(
            "timeline.png",
            "{controller} with the {operator} operator: progress and clearance, shaded by "
            "the active phase",
            "Progress along the path, the clearance to the nearest obstacle and the cup's "
            "tilt over time. The background shows which phase of the tree was active.",
            (Panel("progress along the path", (Line("progress", "progress"),),
                   feature="progress", ylim=(0.0, 1.05)),
             Panel("clearance [m]", (Line("clearance_m", "clearance"),), feature="clearance",
                   feature_unit=" m", references=(Reference(0.0, "contact", "#d62728"),)),
             Panel("cup tilt [deg]", (Line("tilt_deg", "tilt"),), feature="tilt",
                   feature_unit="°")),
            height_in=6.4,
        )
        goal = scene.goals[0] if scene.goals else ""
        typical = (
            Panel("progress", (Line("progress", "progress", width=1.4),), ylim=(0.0, 1.05)),
            Panel("clearance (m)", (Line("clearance_m", "clearance (m)", "#1f77b4", width=1.0),),
                  colour="#1f77b4"),
        )
        limit = 100.0 * float(scene.task_settings.get("max_spill_fraction", 0.05))
        spill = Distribution("spill_pct", "spill", "spill (% of the fill)", "Spill, all trials",
                             Reference(limit, f"{limit:g} % limit", "#d62728", "--"))
        clearance = Distribution("min_clearance_m", "clearance", "smallest clearance (m)",
                                 "Smallest clearance to an obstacle, all trials",
                                 Reference(0.0, "contact", "#d62728", "--"))
        summary = (SummaryColumn("collision_rate", "collisions (share of trials)", "coll."),
                   SummaryColumn("mean_spilled_ml", "mean spill (ml)", "spill ml"),
                   SummaryColumn("median_min_clearance_m", "median smallest clearance (m)",
                                 "clear. m", 3))
        return TaskViews((timeline,), goal, typical, (spill, clearance), summary)

    @classmethod
    def aggregate(cls, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        return collision_summary(rows) | {
            "mean_spilled_ml": _mean([float(r["spilled_ml"]) for r in rows], 3)}



def _mean(xs: Sequence[float], nd: int) -> float | None:
    return round(sum(xs) / len(xs), nd) if xs else None


def path_markers(path: PathCurve, spacing_m: float = 0.04) -> list[Marker]:
    """Small spheres along ``path`` every ``spacing_m``, to draw it into rendered frames."""
    n = max(2, int(path.length_m / spacing_m) + 1)
    return [(path.at(path.length_m * k / (n - 1))[0], 0.004, PATH_RGBA) for k in range(n)]


