"""Figures of one trial: the task's figures over time, and the controlled object's path.

What is drawn comes from the task (:meth:`~phast.tasks.base.Task.views`) and the trace
(:class:`~phast.observers.trace.Trace`); this module only draws: every panel is shaded by the
active phase (the colours of :mod:`phast.colours`), with the tree's thresholds on the
panel's feature dashed and labelled.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Patch, Rectangle

from phast.colours import phase_colours
from phast.observers.trace import Trace
from phast.scene.model import Cuboid, Cylinder, Scene, Sphere
from phast.tasks.views import Figure, Panel


def trace_colours(trace: Trace) -> dict[int, str]:
    """Phase index → colour for a trace (``-1``: no phase)."""
    by_name = phase_colours(trace.phase_names)
    out = {k: by_name[name] for k, name in enumerate(trace.phase_names)}
    out[-1] = by_name[None]
    return out


def _bands(ax: plt.Axes, t: np.ndarray, phase: np.ndarray, colours: dict[int, str]) -> None:
    """Shade the time axis by active phase."""
    if len(t) < 2:
        return
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or phase[i] != phase[start]:
            end_t = t[i] if i < len(t) else t[-1]
            ax.axvspan(t[start], end_t, color=colours[int(phase[start])], alpha=0.22, lw=0)
            start = i


def _legend_patches(trace: Trace, colours: dict[int, str], used: set[int]) -> list[Patch]:
    patches = [Patch(color=colours[k], alpha=0.5, label=name)
               for k, name in enumerate(trace.phase_names) if k in used]
    if -1 in used:
        patches.append(Patch(color=colours[-1], alpha=0.6, label="no phase (hold)"))
    return patches


def _threshold_lines(ax: plt.Axes, thresholds: list[tuple[float, str]], t: np.ndarray,
                     unit: str) -> None:
    for value, name in thresholds:
        ax.axhline(value, color="#555", ls="--", lw=0.9)
        ax.annotate(f"{name} ({value:g}{unit})", (t[-1] if len(t) else 0, value), fontsize=8,
                    ha="right", va="bottom", color="#333")


def draw_panel(ax: Any, panel: Panel, t: np.ndarray, values: dict[str, np.ndarray],
               thresholds: dict[str, list[tuple[float, str]]]) -> None:
    """One panel's lines, thresholds and reference lines on ``ax`` (no bands)."""
    for line in panel.lines:
        ax.plot(t, line.scale * values[line.series], color=line.colour, ls=line.style,
                lw=line.width, alpha=line.alpha, label=line.label)
    if panel.feature:
        _threshold_lines(ax, thresholds.get(panel.feature, []), t, panel.feature_unit)
    for ref in panel.references:
        ax.axhline(ref.value, color=ref.colour, ls=ref.style, lw=ref.width, label=ref.label)
    if panel.colour:
        ax.set_ylabel(panel.ylabel, color=panel.colour)
    else:
        ax.set_ylabel(panel.ylabel)
    low, high = panel.ylim
    if low is not None or high is not None:
        ax.set_ylim(bottom=low, top=high)
    if panel.yticks:
        ax.set_yticks(list(panel.yticks))
    if panel.colour:
        ax.tick_params(axis="y", colors=panel.colour)


def plot_figure(figure: Figure, trace: Trace, path: Path) -> Path:
    """A task's figure of one trial: its panels over time, shaded by the active phase."""
    a = trace.arrays()
    t, phase = a["t"], a["phase"]
    colours = trace_colours(trace)
    n = len(figure.panels)
    fig, axes = plt.subplots(n, 1, figsize=(9, figure.height_in), sharex=True,
                             constrained_layout=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], figure.panels, strict=True):
        _bands(ax, t, phase, colours)
        ax.grid(alpha=0.3)
        draw_panel(ax, panel, t, a, trace.thresholds)
        if panel.legend:
            ax.legend(loc=panel.legend)
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(figure.title.format(controller=trace.controller,
                                             operator=trace.operator))
    if figure.phase_legend:
        used = {int(p) for p in phase}
        fig.legend(handles=_legend_patches(trace, colours, used), loc="outside right upper",
                   title="active phase")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_path(trace: Trace, scene: Scene, goal: str, path: Path) -> Path:
    """The controlled object's path from above (x–y) and from the side (the horizontal
    distance from ``goal``'s vertical axis against height), with the scene's objects (their
    cylinders, boxes and balls) and its named paths (dashed)."""
    a = trace.arrays()
    pos, phase = a["position"], a["phase"]
    colours = trace_colours(trace)
    obj = scene.object(goal)
    cx, cy, cz = obj.pose.position
    shape = obj.shape
    r = shape.radius_m if isinstance(shape, Cylinder) else 0.0
    fig, (ax_top, ax_side) = plt.subplots(1, 2, figsize=(11, 4.8), constrained_layout=True)

    def segments(ax: plt.Axes, xs: np.ndarray, ys: np.ndarray) -> None:
        start = 0
        for i in range(1, len(xs) + 1):
            if i == len(xs) or phase[i] != phase[start]:
                stop = min(i + 1, len(xs))
                ax.plot(xs[start:stop], ys[start:stop], color=colours[int(phase[start])], lw=2.5)
                start = i
        ax.plot(xs[0], ys[0], "o", color="black", ms=7, label="start")
        ax.plot(xs[-1], ys[-1], "s", color="black", ms=7, label="end")

    if len(pos):
        segments(ax_top, pos[:, 0], pos[:, 1])
    for route in scene.paths:
        xy = np.asarray(route.points)
        ax_top.plot(xy[:, 0], xy[:, 1], ls="--", lw=1.2, color="#2ca02c",
                    label=f"path {route.name}")
    for other in scene.objects:
        if other.name == trace.controlled or other.shape is None:
            continue
        ox, oy, _ = other.pose.position
        s = other.shape
        if isinstance(s, Cuboid):
            w, q = other.pose.quat[0], other.pose.quat[3]
            yaw = np.degrees(2.0 * np.arctan2(q, w))
            hx, hy = 0.5 * s.size_m[0], 0.5 * s.size_m[1]
            c, sn = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
            corner = (ox - c * hx + sn * hy, oy - sn * hx - c * hy)
            ax_top.add_patch(Rectangle(corner, 2 * hx, 2 * hy, angle=yaw, fill=False, lw=2,
                                       color="#444"))
            below = hy
        else:
            below = s.radius_m
            ax_top.add_patch(Circle((ox, oy), s.radius_m, fill=False, lw=2, color="#444"))
        ax_top.annotate(other.name, (ox, oy - below), textcoords="offset points",
                        xytext=(0, -14), ha="center")
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.set_xlabel("x (forward) [m]")
    ax_top.set_ylabel("y (left) [m]")
    ax_top.set_title(f"From above: {trace.controlled} centre")
    ax_top.grid(alpha=0.3)
    ax_top.legend(loc="best", fontsize=8)

    # Side view: horizontal distance from the goal's axis against height.
    table_z = scene.table.top_z_m
    if len(pos):
        horiz = np.hypot(pos[:, 0] - cx, pos[:, 1] - cy)
        segments(ax_side, horiz, pos[:, 2])
    if isinstance(shape, Cylinder):
        ax_side.add_patch(Rectangle((-r, cz + shape.bottom_z_m), 2 * r, shape.height_m,
                                    fill=False, lw=2, color="#444"))
    elif isinstance(shape, Cuboid):
        r = 0.5 * max(shape.size_m[0], shape.size_m[1])
        ax_side.add_patch(Rectangle((-r, cz - 0.5 * shape.size_m[2]), 2 * r, shape.size_m[2],
                                    fill=False, lw=2, color="#444"))
    elif isinstance(shape, Sphere):
        r = shape.radius_m
        ax_side.add_patch(Circle((0.0, cz), r, fill=False, lw=2, color="#444"))
    ax_side.axhline(table_z, color="#8c6d31", lw=2)
    ax_side.annotate(goal, (0, cz), textcoords="offset points", xytext=(0, 4), ha="center")
    ax_side.set_aspect("equal", adjustable="box")
    if len(pos):
        top = max(float(pos[:, 2].max()), cz) + 0.08
        right = max(float(horiz.max()), r) + 0.05
        ax_side.set_xlim(-r - 0.05, right)
        ax_side.set_ylim(table_z - 0.03, top)
        ax_side.annotate("table", (right, table_z), textcoords="offset points",
                         xytext=(-4, 3), fontsize=8, ha="right")
    ax_side.set_xlabel(f"horizontal distance from the {goal}'s axis [m]")
    ax_side.set_ylabel("height z [m]")
    ax_side.set_title("From the side")
    ax_side.grid(alpha=0.3)
    used = {int(p) for p in phase}
    fig.legend(handles=_legend_patches(trace, colours, used), loc="outside right upper",
               title="active phase")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
