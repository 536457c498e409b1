"""Phase maps: the feature plane coloured by the phase active there.

:func:`draw_phase_map` draws the features of a :class:`~phast.analysis.CoverageReport` (all
of them by default, at most four, or those named) with every phase's exact active region in
its colour, gaps grey and hatched, every threshold as a dashed line, and a legend with the
phase names in priority order. With more than two features it draws one panel per pair, the
other features fixed at values stated in each panel's title. Features without an upper bound
are drawn up to a little beyond their largest threshold; what lies beyond continues unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import combinations
from pathlib import Path
from typing import Any

from phast.analysis.coverage import CoverageReport, Finding
from phast.analysis.features import Feature, condition_feature_id, feature_id, is_threshold
from phast.analysis.intervals import Box, Interval, nice_point, region_contains
from phast.colours import phase_colours

GAP_FACE = "#d4d4d4"
GAP_EDGE = "#6e6e6e"
FORMATS = (".png", ".svg", ".pdf")
MAX_FEATURES = 4
_NOTE = {"boxstyle": "round,pad=0.15", "facecolor": "white", "alpha": 0.85, "linewidth": 0}


def select_features(report: CoverageReport, names: Sequence[str] | None = None) -> list[int]:
    """Indices of the features to draw.

    ``names`` are feature keys (``distance(bottle,cup)``) or feature names (``distance``, all
    features of that name); unknown names raise :class:`ValueError`. Without names: every
    feature, at most :data:`MAX_FEATURES` (those compared by the most conditions).
    """
    space = report.space
    if names:
        out: list[int] = []
        for name in names:
            name = name.strip().replace(" ", "")
            hits = [i for i, f in enumerate(space) if f.key.replace(" ", "") == name
                    or f.id == name]
            hits = hits or [i for i, f in enumerate(space) if f.name == name]
            if not hits:
                known = ", ".join(sorted({f.name for f in space} | {f.key for f in space}))
                raise ValueError(f"the tree has no feature {name!r} (features: "
                                 f"{known or 'none'})")
            out.extend(i for i in hits if i not in out)
        return out
    order = sorted(range(len(space)), key=lambda i: (-space[i].conditions, i))
    return sorted(order[:MAX_FEATURES])


def extent(f: Feature) -> tuple[float, float]:
    """The range of a feature shown on an axis."""
    finite = [t for t in f.thresholds if math.isfinite(t)]
    lo = f.domain.lo if f.domain.bounded_below else (min(finite) if finite else 0.0) - f.scale
    if f.domain.bounded_above:
        hi = f.domain.hi
    else:
        top = max(finite) if finite else lo
        hi = top + max(0.6 * abs(top), 0.5 * f.scale) if finite and top > lo else lo + f.scale
    return lo, hi


def _fixed_value(f: Feature) -> float:
    """A value to hold a feature at in panels that do not show it: a round value inside the
    widest stretch between its thresholds (never a threshold itself)."""
    lo, hi = extent(f)
    shown = f.domain.intersect(Interval.closed(lo, hi))
    pieces = [shown]
    for t in f.thresholds:
        pieces = [q for p in pieces for q in p.subtract(Interval.point(t))]
    if not pieces:
        return nice_point(shown, f.scale, f.unit)
    widest = max(pieces, key=lambda p: p.hi - p.lo)
    return nice_point(widest, f.scale, f.unit)


def _span(iv: Interval, lo: float, hi: float) -> tuple[float, float] | None:
    a, b = max(iv.lo, lo), min(iv.hi, hi)
    return None if a > b else (a, b)


def draw_phase_map(report: CoverageReport, path: str | Path,
                   features: Sequence[str] | None = None,
                   fixed: dict[str, float] | None = None) -> list[str]:
    """Write the phase map of ``report`` to ``path`` (PNG, SVG or PDF by its suffix).

    Returns one line per panel describing what it shows. Raises :class:`ValueError` for an
    unknown feature or file type.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Patch, Rectangle

    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"{path}: the map must be a {', '.join(FORMATS)} file")
    space = report.space
    chosen = select_features(report, features)
    values = {i: _fixed_value(f) for i, f in enumerate(space)}
    for key, v in (fixed or {}).items():
        for i, f in enumerate(space):
            if key in (f.key, f.id, f.name):
                values[i] = float(v)
    pairs: list[tuple[int, ...]] = list(combinations(chosen, 2)) if len(chosen) >= 2 \
        else [tuple(chosen)]
    if not chosen:
        return _no_features(report, path)
    cols = min(3, len(pairs))
    rows = math.ceil(len(pairs) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(7.6 * cols, 5.2 * rows), squeeze=False)
    by_name = phase_colours([pc.name for pc in report.phases])
    colours = {pc.index: to_rgba(by_name[pc.name]) for pc in report.phases}
    tree = report.tree
    lines: list[str] = []
    for n, pair in enumerate(pairs):
        ax = axes[n // cols][n % cols]
        lines.append(_panel(ax, report, pair, values, colours, Rectangle))
    for n in range(len(pairs), rows * cols):
        axes[n // cols][n % cols].set_visible(False)
    handles: list[Any] = [Patch(facecolor=colours[pc.index] if pc.exact
                                else (*colours[pc.index][:3], 0.4),
                                edgecolor="black", linewidth=0.6,
                     label=f"{pc.index + 1}. {pc.name}"
                     + (" (never active)" if pc.never_active else "")
                     + (" (approx.: where its sampled conditions hold)" if not pc.exact else ""))
               for pc in report.phases]
    handles.append(Patch(facecolor=GAP_FACE, edgecolor=GAP_EDGE, hatch="///",
                         label="no phase active (hold)"))
    if any(active < 0 for _, active in report.sampled):
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], marker="o", linestyle="", color="black", alpha=0.6,
                              markersize=3, label="sampled state, no phase active"))
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 0.93), frameon=False,
               title="phases, in priority order", fontsize=10, title_fontsize=10)
    how = "exact" if report.exact else f"approximate, {report.samples} sampled states"
    fig.suptitle(f"{tree.name}: active phase ({how})", fontsize=13, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    notes = [f"gap {k}: {g.witness_text}: no phase is active"
             + (" (approximate, from sampled states)" if g.approximate else "")
             for k, g in enumerate(report.gaps, 1)]
    notes += [f"out of reach: {r.node} in {r.phase} acts toward the {r.extra['target']} "
              f"however far away (e.g. {r.witness_text})" for r in report.reach]
    notes += [f"never active: {u.phase}" for u in report.unreachable]
    if notes:
        fig.text(0.01, 0.0, "\n".join(notes), ha="left", va="top", fontsize=9)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return lines


def _panel(ax: Any, report: CoverageReport, pair: tuple[int, ...], values: dict[int, float],
           colours: dict[int, Any], rectangle: Any) -> str:
    space = report.space
    xi = pair[0]
    yi = pair[1] if len(pair) > 1 else None
    fx = space[xi]
    fy = space[yi] if yi is not None else None
    x0, x1 = extent(fx)
    y0, y1 = extent(fy) if fy is not None else (0.0, 1.0)
    others = [i for i in range(len(space)) if i not in pair]

    def visible(box: Box) -> tuple[tuple[float, float], tuple[float, float]] | None:
        if any(not box[i].contains(values[i]) for i in others):
            return None
        sx = _span(box[xi], x0, x1)
        sy = _span(box[yi], y0, y1) if yi is not None else (y0, y1)
        if sx is None or sy is None:
            return None
        return sx, sy

    dx, dy = (x1 - x0), (y1 - y0)
    labels: dict[str, tuple[float, float, float]] = {}

    def fill(box: Box, face: Any, edge: str, hatch: str | None, label: str, z: float) -> None:
        seen = visible(box)
        if seen is None:
            return
        (a, b), (c, d) = seen
        if b - a < 1e-12 * max(1.0, dx) or d - c < 1e-12 * max(1.0, dy):
            # A single value: draw it as a line so that it stays visible.
            xs, ys = ([a, a], [c, d]) if b - a < 1e-12 * max(1.0, dx) else ([a, b], [c, c])
            ax.plot(xs, ys, color=edge if hatch else face, lw=5, zorder=4.5,
                    solid_capstyle="butt")
            return
        ax.add_patch(rectangle((a, c), b - a, d - c, facecolor=face, edgecolor=edge,
                               hatch=hatch, linewidth=0.0 if hatch is None else 0.8,
                               zorder=z))
        area = ((b - a) / dx) * ((d - c) / dy)
        if area > labels.get(label, (0.0, 0.0, 0.0))[2]:
            # leave room for the out-of-reach note drawn low in the same box
            up = 0.68 if box in reach_boxes else (0.62 if hatch == "///" else 0.5)
            labels[label] = ((a + b) / 2, c + up * (d - c), area)

    reach_boxes = [box for r in report.reach for box in r.region]
    for pc in report.phases:
        colour = colours[pc.index]
        for box in pc.active:
            # regions that rest on sampled conditions are drawn pale: an upper bound
            face = colour if pc.exact else (*colour[:3], 0.4)
            fill(box, face, "black", None, pc.name, 1)
    for box in report.gap_region:
        fill(box, GAP_FACE, GAP_EDGE, "///", "no phase (hold)", 2)
    for text, (x, y, area) in labels.items():
        if area > 0.02:
            ax.text(x, y, text, ha="center", va="center", fontsize=10, zorder=5,
                    bbox={"boxstyle": "round,pad=0.25", "facecolor": "white", "alpha": 0.8,
                          "linewidth": 0})

    # thresholds
    def marks(i: int) -> dict[float, list[str]]:
        out: dict[float, list[str]] = {}
        for phase in report.tree.phases:
            for cond in phase.conditions:
                if is_threshold(cond) and condition_feature_id(cond) == space[i].id:  # type: ignore[arg-type]
                    sym = {"lt": "<", "le": "≤", "gt": ">", "ge": "≥"}[cond.op]  # type: ignore[attr-defined]
                    out.setdefault(cond.value, []).append(  # type: ignore[attr-defined]
                        f"{cond.name} {sym} {cond.value:g}")  # type: ignore[attr-defined]
        return out

    for value, names in sorted(marks(xi).items()):
        if x0 <= value <= x1:
            ax.axvline(value, color="black", ls="--", lw=0.9, zorder=4)
            ax.text(value, y1 - 0.01 * dy, ", ".join(names), rotation=90, va="top",
                    ha="center", fontsize=8, zorder=6, color="#222222", bbox=_NOTE)
    if yi is not None:
        for value, names in sorted(marks(yi).items()):
            if y0 <= value <= y1:
                ax.axhline(value, color="black", ls="--", lw=0.9, zorder=4)
                ax.text(x1 - 0.01 * dx, value, ", ".join(names), va="center", ha="right",
                        fontsize=8, zorder=6, color="#222222", bbox=_NOTE)

    # sampled states where no phase was active (only where no other feature is held fixed)
    if not others and report.sampled:
        held = [(p[xi], p[yi] if yi is not None else (y0 + y1) / 2)
                for p, active in report.sampled if active < 0
                and not region_contains(report.gap_region, p)]
        if held:
            ax.scatter([h[0] for h in held], [h[1] for h in held], s=5, color="black",
                       alpha=0.6, zorder=3, linewidths=0,
                       label="sampled: no phase active")

    # gap witnesses
    for g in report.gaps:
        point = [g.witness.get(f.key, values[i]) for i, f in enumerate(space)]
        if any(point[i] != values[i] and not _free(space[i], g.region, i) for i in others):
            continue
        wx = point[xi]
        wy = point[yi] if yi is not None else (y0 + y1) / 2
        if x0 <= wx <= x1 and y0 <= wy <= y1:
            ax.plot([wx], [wy], marker="X", color="black", markersize=9, zorder=7,
                    markeredgecolor="white")
            number = report.gaps.index(g) + 1
            ax.annotate(f"gap {number}", (wx, wy), textcoords="offset points",
                        xytext=(7, -13), fontsize=8, zorder=7,
                        bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "alpha": 0.85,
                              "linewidth": 0})

    # SCANs acting outside their reach: their phase continues past the right edge
    for r in report.reach:
        for box in r.region:
            seen = visible(box)
            if seen is None or space.index(_reach_feature(r)) != xi:
                continue
            _, (c, d) = seen
            ax.annotate(f"{r.extra.get('scan', r.node)} acts at any distance →",
                        (x1, c + 0.22 * (d - c)), textcoords="offset points", xytext=(-4, 0),
                        ha="right", va="center", fontsize=8, zorder=7, color="#8b0000",
                        bbox={"boxstyle": "round,pad=0.2", "facecolor": "white",
                              "alpha": 0.85, "linewidth": 0})

    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    more = " (continues →)" if not fx.domain.bounded_above else ""
    ax.set_xlabel(fx.label() + more)
    if fy is not None:
        ax.set_ylabel(fy.label() + (" (continues ↑)" if not fy.domain.bounded_above else ""))
        if fy.unit == "deg" and y1 - y0 >= 90:
            ax.set_yticks([t for t in range(0, 181, 30) if y0 <= t <= y1])
    else:
        ax.set_yticks([])
    fixed_text = ", ".join(f"{space[i].key} = {space[i].value_text(values[i])}" for i in others)
    title = f"{fx.key} × {fy.key}" if fy is not None else fx.key
    ax.set_title(title + (f"\nother features fixed: {fixed_text}" if fixed_text else ""),
                 fontsize=10)
    return title + (f" at {fixed_text}" if fixed_text else "")


def _no_features(report: CoverageReport, path: Path) -> list[str]:
    import matplotlib.pyplot as plt

    first = report.phases[0].name if report.phases else "none"
    text = (f"{report.tree.name}: no condition compares a feature with a threshold;\n"
            f"phase {first} is active in every state")
    fig, ax = plt.subplots(figsize=(6.4, 1.6))
    ax.set_axis_off()
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=11)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return [text.replace("\n", " ")]


def _reach_feature(finding: Finding) -> str:
    return feature_id("distance", (finding.extra["object"], finding.extra["target"]))


def _free(f: Feature, region: list[Box], i: int) -> bool:
    return all(box[i] == f.domain for box in region)
