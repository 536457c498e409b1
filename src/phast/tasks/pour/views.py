"""What pouring shows people: descriptions, report rows, figures, aggregates and targets."""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

from phast.scene.model import Scene
from phast.tasks.collisions import collision_summary
from phast.tasks.views import (
    Distribution,
    Figure,
    Line,
    Panel,
    Reference,
    SummaryColumn,
    TaskViews,
)


class PourViews:
    """The pouring task's views (mixed into :class:`~phast.tasks.pour.task.PourTask`)."""

    TARGET: ClassVar[str] = "cup"
    """The object poured into."""

    @classmethod
    def describe(cls, values: Mapping[str, Any]) -> str:
        parts = []
        if "poured_ml" in values:
            target = values.get("target_ml")
            of = f" of {float(target):g}" if target is not None else ""
            parts.append(f"poured {float(values['poured_ml']):.1f} ml{of}")
        if "spilled_ml" in values:
            parts.append(f"spilled {float(values['spilled_ml']):.1f} ml")
        if "in_bottle_ml" in values:
            parts.append(f"{float(values['in_bottle_ml']):.1f} ml left in the bottle")
        if "max_tilt_deg" in values:
            parts.append(f"max tilt {float(values['max_tilt_deg']):.0f}°")
        return ", ".join(parts)

    @classmethod
    def report_rows(cls, metrics: Mapping[str, Any]) -> list[tuple[str, str]]:
        return [
            ("poured", f"{float(metrics.get('poured_ml', 0)):.0f} ml of "
                       f"{float(metrics.get('target_ml', 0)):.0f} ml"),
            ("spilled", f"{float(metrics.get('spilled_ml', 0)):.1f} ml"),
        ]

    @classmethod
    def views(cls, scene: Scene) -> TaskViews:
        target = float(scene.task_settings.get("target_ml", 0.0))
        timeline = Figure(
            "timeline.png",
            "{controller} with the {operator} operator: distance and tilt, shaded by the "
            "active phase",
            "Distance from the bottle to the cup and the bottle's tilt over time. The "
            "background shows which phase of the tree was active; dashed lines are the tree's "
            "thresholds.",
            (Panel("bottle–cup distance [m]", (Line("distance_m", "distance"),),
                   feature="distance", feature_unit=" m"),
             Panel("bottle tilt [deg]", (Line("tilt_deg", "tilt"),), feature="tilt",
                   feature_unit="°")),
        )
        liquid = Figure(
            "liquid.png",
            "Liquid: volume in the cup and spilled (bands: active phase as above)",
            "Volume that landed in the cup and volume spilled, against the target.",
            (Panel("volume [ml]",
                   (Line("poured_ml", "in the cup (poured)", "#1f77b4", width=2.0),
                    Line("spilled_ml", "spilled", "#d62728", width=2.0)),
                   references=(Reference(target, f"target {target:g} ml", "#1f77b4", ":", 1.2),)
                   if target else (),
                   ylim=(0.0, None), legend="center left"),),
            height_in=3.8, phase_legend=False,
        )
        typical = (
            Panel("volume (ml)",
                  (Line("poured_ml", "poured (ml)", width=1.4),
                   Line("spilled_ml", "spilled × 10 (ml)", "#d62728", "--", 1.0, scale=10.0)),
                  ylim=(0.0, None)),
            Panel("tilt (°)", (Line("tilt_deg", "tilt (°)", "#1f77b4", width=1.0, alpha=0.8),),
                  ylim=(0.0, 150.0), yticks=(0.0, 30.0, 60.0, 90.0, 120.0), colour="#1f77b4"),
        )
        limit = 100.0 * float(scene.task_settings.get("max_spill_fraction", 0.05))
        spill = Distribution("spill_pct", "spill", "spill (% of liquid that left the bottle)",
                             "Spill, all trials",
                             Reference(limit, f"{limit:g} % limit", "#d62728", "--"))
        summary = (SummaryColumn("mean_spilled_ml", "mean spill (ml)", "spill ml"),
                   SummaryColumn("mean_spill_pct", "mean spill (%)", "spill %"),
                   SummaryColumn("max_spill_pct", "max spill (%)", ""),
                   SummaryColumn("collision_rate", "collisions (share of trials)", "coll."))
        return TaskViews((timeline, liquid), cls.TARGET, typical, (spill,), summary)

    # --- many trials -------------------------------------------------------------------
    @classmethod
    def aggregate(cls, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        spill_pct = [100.0 * float(r["spilled_ml"]) / float(r["left_bottle_ml"])
                     for r in rows if float(r["left_bottle_ml"]) > 0.0]
        return {
            "mean_poured_ml": _rounded(_mean([float(r["poured_ml"]) for r in rows]), 2),
            "mean_spilled_ml": _rounded(_mean([float(r["spilled_ml"]) for r in rows]), 3),
            "mean_spill_pct": _rounded(_mean(spill_pct), 3),
            "max_spill_pct": _rounded(max(spill_pct) if spill_pct else None, 3),
        } | collision_summary(rows)

    @classmethod
    def targets(cls, summary: Sequence[Mapping[str, Any]]) -> list[tuple[str, bool | None]]:
        """With bci input: the corrected tree pours in ≥ 95 % of trials and spills ≤ 5 %,
        direct teleoperation succeeds in ≤ 30 %."""
        cells = {(s["controller"], s["operator"]): s for s in summary}
        out: list[tuple[str, bool | None]] = []
        pour = cells.get(("pour", "bci"))
        direct = cells.get(("direct", "bci"))
        if pour is not None:
            out.append((f"pour × bci succeeds in ≥ 95 % of trials: {_pct(pour['success_rate'])}",
                        pour["success_rate"] >= 0.95))
            worst = pour.get("max_spill_pct")
            worst_text = "—" if worst is None else f"{worst:.2f}"
            out.append((f"pour × bci spills ≤ 5 % (worst trial {worst_text} %)",
                        None if worst is None else worst <= 5.0))
        if direct is not None:
            out.append((f"direct × bci succeeds in ≤ 30 % of trials: "
                        f"{_pct(direct['success_rate'])}", direct["success_rate"] <= 0.30))
        return out


def _mean(xs: Sequence[float]) -> float | None:
    return float(statistics.fmean(xs)) if xs else None


def _rounded(x: float | None, nd: int) -> float | None:
    return None if x is None else round(x, nd)


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100.0 * x:.1f} %"


