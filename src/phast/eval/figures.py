"""Figures of a sweep (matplotlib, Agg backend; PNG files in the output directory).

``success_rate.png``
    the answer first: success rate per operator preset, one bar per controller, with 95 %
    Wilson intervals.
``time_<…>.png``
    completion time of the successful trials and the task's distributions (pouring:
    ``time_spill.png``, spill in % of what left the bottle with the success limit marked)
    per controller and operator.
``mode_switches.png``
    mode switches per trial of the direct baseline (the modal 3-axis interface), per operator.
``phase_timeline.png``
    a typical trial per controller: the active phase (state) over time, with the task's
    typical-trial panels (pouring: the liquid poured and spilled, the bottle's tilt).

What the task contributes comes from its views (:meth:`~phast.tasks.base.Task.views`); the
phase colours are :mod:`phast.colours`'.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Patch

from phast.colours import phase_colours
from phast.report.figures import draw_panel

if TYPE_CHECKING:
    from phast.eval.outcome import EvalOutcome
    from phast.observers.trace import Trace

_CONTROLLER_COLOURS = ("#1f77b4", "#9ecae1", "#d62728", "#2ca02c", "#9467bd", "#8c564b",
                       "#e377c2", "#7f7f7f")


def _style() -> None:
    plt.rcParams.update({
        "font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9,
        "axes.spines.top": False, "axes.spines.right": False, "figure.dpi": 110,
    })


def controller_colours(names: Sequence[str]) -> dict[str, str]:
    return {n: _CONTROLLER_COLOURS[i % len(_CONTROLLER_COLOURS)] for i, n in enumerate(names)}


def _cells(outcome: EvalOutcome) -> dict[tuple[str, str], dict[str, Any]]:
    return {(s["controller"], s["operator"]): s for s in outcome.summary}


def success_rate(outcome: EvalOutcome, path: Path) -> Path:
    _style()
    cs, ops = outcome.controllers, outcome.operators
    cells = _cells(outcome)
    colours = controller_colours(cs)
    fig, ax = plt.subplots(figsize=(max(7.0, 0.55 * len(ops) * len(cs) + 2.5), 4.6))
    width = 0.8 / max(1, len(cs))
    for j, c in enumerate(cs):
        xs, ys, lo, hi = [], [], [], []
        for i, o in enumerate(ops):
            s = cells.get((c, o))
            if s is None or not s["trials"]:
                continue
            xs.append(i - 0.4 + width * (j + 0.5))
            ys.append(100.0 * s["success_rate"])
            lo.append(100.0 * (s["success_rate"] - s["success_ci95"][0]))
            hi.append(100.0 * (s["success_ci95"][1] - s["success_rate"]))
        ax.bar(xs, ys, width * 0.92, color=colours[c], label=c, edgecolor="white", linewidth=0.5)
        ax.errorbar(xs, ys, yerr=[lo, hi], fmt="none", ecolor="#333333", elinewidth=1,
                    capsize=3)
        for x, y, up in zip(xs, ys, hi, strict=True):
            if y >= 12.0:  # inside the bar, at its foot, clear of the interval's caps
                ax.text(x, 3.0, f"{y:.0f}", ha="center", va="bottom", fontsize=7,
                        color="white")
            else:  # above the interval
                ax.text(x, y + up + 1.5, f"{y:.0f}", ha="center", va="bottom", fontsize=7)
    n = max((s["trials"] for s in outcome.summary), default=0)
    ax.set_xticks(range(len(ops)), ops)
    ax.set_xlabel("operator preset")
    ax.set_ylabel("success rate (% of trials)")
    ax.set_ylim(0, 105)
    ax.set_yticks(range(0, 101, 20))
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(f"Does PHAST help? {outcome.task.TITLE} success per operator and controller\n"
                 f"({n} trials per bar, 95 % Wilson intervals)")
    ax.legend(title="controller", loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _grouped_box(ax: Any, outcome: EvalOutcome, values: dict[tuple[str, str], list[float]],
                 colours: dict[str, str]) -> None:
    cs, ops = outcome.controllers, outcome.operators
    width = 0.8 / max(1, len(cs))
    for j, c in enumerate(cs):
        data, pos = [], []
        for i, o in enumerate(ops):
            v = values.get((c, o), [])
            if v:
                data.append(v)
                pos.append(i - 0.4 + width * (j + 0.5))
        if not data:
            continue
        bp = ax.boxplot(data, positions=pos, widths=width * 0.8, patch_artist=True,
                        showfliers=True, flierprops={"markersize": 2, "alpha": 0.5},
                        medianprops={"color": "black"})
        for box in bp["boxes"]:
            box.set_facecolor(colours[c])
            box.set_alpha(0.85)
    ax.set_xticks(range(len(ops)), ops)
    ax.set_xlim(-0.6, len(ops) - 0.4)
    ax.grid(axis="y", alpha=0.3)


def outcomes_file(outcome: EvalOutcome) -> str:
    """The completion-time figure's file name: ``time_spill.png`` for pouring."""
    views = outcome.task.views(outcome.scene)
    return "_".join(["time", *(d.short for d in views.distributions)]) + ".png"


def time_and_distributions(outcome: EvalOutcome, path: Path) -> Path:
    """Completion time of the successful trials, then each of the task's distributions."""
    _style()
    views = outcome.task.views(outcome.scene)
    colours = controller_colours(outcome.controllers)
    times: dict[tuple[str, str], list[float]] = {}
    dists: list[dict[tuple[str, str], list[float]]] = [{} for _ in views.distributions]
    for r in outcome.rows:
        key = (r["controller"], r["operator"])
        if r["success"]:
            times.setdefault(key, []).append(r["time_s"])
        for d, values in zip(views.distributions, dists, strict=True):
            values.setdefault(key, []).append(r[d.metric])
    n = 1 + len(views.distributions)
    fig, axes = plt.subplots(n, 1, figsize=(max(8.0, 2.0 * len(outcome.operators)),
                                            3.75 * n), sharex=True, squeeze=False)
    a = axes[0, 0]
    _grouped_box(a, outcome, times, colours)
    a.set_ylabel("completion time (s)")
    a.set_title("Completion time of successful trials")
    for ax, d, values in zip(axes[1:, 0], views.distributions, dists, strict=True):
        _grouped_box(ax, outcome, values, colours)
        if d.limit is not None:
            ax.axhline(d.limit.value, color=d.limit.colour, linestyle=d.limit.style,
                       linewidth=d.limit.width)
            ax.text(-0.55, d.limit.value, d.limit.label, color=d.limit.colour, ha="left",
                    va="bottom", fontsize=8)
        ax.set_ylabel(d.ylabel)
        ax.set_title(d.title)
        ax.set_ylim(bottom=0)
    axes[-1, 0].set_xlabel("operator preset")
    handles = [Patch(color=colours[c], label=c) for c in outcome.controllers]
    a.legend(handles=handles, title="controller", loc="upper left", bbox_to_anchor=(1.0, 1.0),
             frameon=False)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def mode_switches(outcome: EvalOutcome, path: Path, controller: str = "direct") -> Path | None:
    rows = [r for r in outcome.rows if r["controller"] == controller]
    if not rows:
        return None
    from phast.inputs.interfaces import SWITCH_TIME_S

    _style()
    ops = [o for o in outcome.operators if any(r["operator"] == o for r in rows)]
    colour = controller_colours(outcome.controllers).get(controller, "#d62728")
    fig, ax = plt.subplots(figsize=(max(7.0, 1.5 * len(ops)), 4.2))
    top = 1.0
    for i, o in enumerate(ops):
        mine = sorted((r for r in rows if r["operator"] == o), key=lambda r: r["trial"])
        counts = [r["mode_switches"] for r in mine]
        mean = sum(counts) / len(counts)
        share = sum(SWITCH_TIME_S * r["mode_switches"] for r in mine) / \
            max(1e-9, sum(r["time_s"] for r in mine))
        ax.bar(i, mean, 0.6, color=colour, alpha=0.35, edgecolor=colour)
        # every trial as a dot, spread sideways by its index so equal counts stay visible
        xs = [i - 0.25 + 0.5 * (k + 0.5) / len(counts) for k in range(len(counts))]
        ax.scatter(xs, counts, s=6, color=colour, alpha=0.7, linewidths=0)
        top = max(top, max(counts))
        ax.text(i, max(counts) + 0.15, f"mean {mean:.2f}\n{100 * share:.0f} % of time",
                ha="center", va="bottom", fontsize=8)
    ax.set_xticks(range(len(ops)), ops)
    ax.set_xlabel("operator preset")
    ax.set_ylabel("mode switches per trial (count)")
    ax.set_ylim(0, top * 1.35 + 0.5)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(f"Mode switches of the {controller} baseline: bar = mean, dots = trials; "
                 f"each switch takes {SWITCH_TIME_S:g} s", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _segments(trace: Trace) -> list[tuple[int, float, float]]:
    """(phase index, start, length) of each stretch of one active phase."""
    a = trace.arrays()
    t, phase = a["t"], a["phase"]
    segs: list[tuple[int, float, float]] = []
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or phase[i] != phase[start]:
            end_t = t[i] if i < len(t) else t[-1]
            segs.append((int(phase[start]), float(t[start]), float(end_t - t[start])))
            start = i
    return segs


def strip_labels(controller: str, phase_names: Sequence[str], trees: Sequence[str]) -> list[str]:
    """The labels of a controller's phases in the timeline's strip: a tree's phase names; a
    baseline's own name (its one "phase" is its control law, whatever it is called inside)."""
    return list(phase_names) if controller in trees else [controller]


def phase_timeline(outcome: EvalOutcome, path: Path) -> Path | None:
    traces = outcome.traces
    if not traces:
        return None
    _style()
    from matplotlib.lines import Line2D

    views = outcome.task.views(outcome.scene)
    names = [c for c in outcome.controllers if c in traces]

    def strip_names(name: str) -> list[str]:
        return strip_labels(name, traces[name][1].phase_names, outcome.trees)

    colours = phase_colours(*(strip_names(n) for n in names))
    fig, axes = plt.subplots(len(names), 1, figsize=(9.0, 2.1 * len(names) + 1.0), sharex=True,
                             squeeze=False)
    t_end = max(tr.t[-1] for _, tr in traces.values() if tr.t)
    left = views.typical[0] if views.typical else None
    right = views.typical[1] if len(views.typical) > 1 else None
    top = 10.0
    if left is not None:
        for _, tr in traces.values():
            a = tr.arrays()
            for line in left.lines:
                if len(a[line.series]):
                    top = max(top, float(line.scale * a[line.series].max()))
    op = ""
    used: dict[str | None, str] = {}
    for ax, name in zip(axes[:, 0], names, strict=True):
        row, trace = traces[name]
        op = row["operator"]
        a = trace.arrays()
        band = ax.get_xaxis_transform()  # x in seconds, y in axes fractions
        labels = strip_names(name)
        for k, start, length in _segments(trace):
            phase = (labels[k] if k < len(labels) else labels[-1]) if k >= 0 else None
            used.setdefault(phase, colours[phase])
            ax.broken_barh([(start, length)], (0.84, 0.16), color=colours[phase], linewidth=0,
                           transform=band)
        if left is not None:
            draw_panel(ax, left, a["t"], a, {})
            ax.set_ylim(0, 1.25 * top)
        switched = [float(a["t"][k]) for k in range(1, len(a["switches"]))
                    if a["switches"][k] > a["switches"][k - 1]]
        for t in switched:
            ax.axvline(t, color="#444444", linewidth=0.8, linestyle=":")
        ax.set_xlim(0, t_end)
        if right is not None:
            twin = ax.twinx()
            draw_panel(twin, right, a["t"], a, {})
            twin.spines["top"].set_visible(False)
        outcome_text = "success" if row["success"] else f"failed ({row['reason']})"
        ax.set_title(f"{name}: trial {row['trial']} (seed {row['seed']}), {outcome_text} "
                     f"after {row['time_s']:.1f} s", loc="left", fontsize=9)
    axes[-1, 0].set_xlabel("time (s)")
    handles: list[Any] = [Patch(color=c, label="no phase (hold)" if p is None else p)
                          for p, c in used.items()]
    for panel in (p for p in (left, right) if p is not None):
        handles += [Line2D([], [], color=line.colour, linestyle=line.style,  # type: ignore[arg-type]
                           linewidth=line.width, label=line.label) for line in panel.lines]
    if any(tr.switches and tr.switches[-1] for _, tr in traces.values()):
        handles.append(Line2D([], [], color="#444444", linestyle=":", label="mode switch"))
    ncol = min(5, len(handles))
    rows_legend = -(-len(handles) // ncol)
    fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"Active phase (coloured strip) in a typical trial per controller, "
                 f"operator {op}", fontsize=11)
    fig.tight_layout(rect=(0, 0.035 * rows_legend * 4 / max(2, len(names)), 1, 1))
    fig.savefig(path)
    plt.close(fig)
    return path


def authoring_growth(outcome: EvalOutcome, path: Path) -> Path | None:
    growth = outcome.authoring.get("growth") if outcome.authoring else None
    if not growth:
        return None
    _style()
    n = [g["phases"] for g in growth]
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    ax.plot(n, [g["tree"] for g in growth], "o-", label="PHAST tree: phases + conditions + SCANs")
    ax.plot(n, [g["fsm_adjacent"] for g in growth], "s-",
            label="state machine, neighbour transitions")
    ax.plot(n, [g["fsm_complete"] for g in growth], "^-",
            label="state machine, all transitions (tree-equivalent)")
    ax.set_xlabel("phases (states) in the activity")
    ax.set_ylabel("authoring size (elements)")
    ax.set_xticks(n)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(frameon=False)
    ax.set_title("Authoring size as phases are added (states + transitions + guards)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def draw_all(outcome: EvalOutcome) -> list[Path]:
    out = outcome.out
    paths = [
        success_rate(outcome, out / "success_rate.png"),
        time_and_distributions(outcome, out / outcomes_file(outcome)),
        mode_switches(outcome, out / "mode_switches.png"),
        phase_timeline(outcome, out / "phase_timeline.png"),
        authoring_growth(outcome, out / "authoring_growth.png"),
    ]
    return [p for p in paths if p is not None]
