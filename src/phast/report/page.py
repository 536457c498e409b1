"""The report of one trial: metrics JSON, the task's figures, frames, the tree's phase map and
text, and an HTML page tying them together (``phast run --report``, ``phast demo``)."""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from pathlib import Path

from phast.formats.text import tree_text
from phast.images import write_png
from phast.observers.frames import Frame
from phast.observers.trace import Trace
from phast.report.figures import plot_figure, plot_path
from phast.runtime.result import TrialResult
from phast.scene.model import Scene
from phast.tasks.registry import TASKS
from phast.tree import PhastTree

STOPPED = "stopped "
"""How the reason of a trial a person ended on purpose begins (a stop button, Stop in the
studio): the trial did not fail, it was stopped."""


def _row(label: str, value: str) -> str:
    return f"<tr><th>{html.escape(label)}</th><td>{html.escape(value)}</td></tr>"


def write_trial_report(out_dir: str | Path, result: TrialResult, trace: Trace, scene: Scene,
                       frames: Sequence[Frame] = (), *, tree: PhastTree | None = None,
                       tree_source: str = "", notes: Sequence[str] = (),
                       extra_figures: Sequence[tuple[str, str]] = ()) -> Path:
    """Write ``metrics.json``, the figures, the frames and ``report.html`` into ``out_dir``.

    With ``tree``, the page shows the tree as text and its phase map (``phase_map.png``).
    ``extra_figures`` are (file name in ``out_dir``, caption) pairs shown after the trial's
    figures. Returns the path of the HTML page.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = result.to_json()
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n", encoding="utf-8")
    task = TASKS.get(result.task)
    views = task.views(scene)
    figures = [(plot_figure(f, trace, out / f.file), f.caption) for f in views.figures]
    if views.path_goal:
        figures.append((plot_path(trace, scene, views.path_goal, out / "path.png"),
                        f"The {trace.controlled}'s path from above and from the side, "
                        "coloured by the active phase."))
    notes = list(notes)
    extra = list(extra_figures)
    text = ""
    if tree is not None:
        text = tree_text(tree, tree_source)
        try:
            from phast.analysis.coverage import analyze
            from phast.analysis.phasemap import draw_phase_map

            draw_phase_map(analyze(tree), out / "phase_map.png")
            extra.append(("phase_map.png", "The tree's phase map: which phase is active for "
                          "every distance and tilt (computed exactly by phast check)."))
        except Exception as exc:  # the report is still useful without the map
            notes.append(f"No phase map: {exc}")
    frame_files = []
    for k, frame in enumerate(frames):
        name = f"frame_{k}.png"
        write_png(frame.rgb, out / name)
        frame_files.append((name, f"t = {frame.t:.1f} s — {frame.label}"))

    if result.success:
        verdict = "succeeded"
    elif result.reason.startswith(STOPPED):  # a person ended it on purpose: not a failure
        verdict = result.reason
    else:
        verdict = f"did not succeed ({result.reason})"
    rows = [
        _row("controller", result.controller),
        _row("operator", f"{result.operator} (seed {result.seed})"),
        _row("simulation", f"{result.sim} at {result.rate_hz:g} Hz"),
        _row("outcome", verdict),
        _row("time", f"{result.time_s:.1f} s"),
        *(_row(label, value) for label, value in task.report_rows(result.metrics)),
        _row("time per phase", ", ".join(f"{k} {v:.1f} s" for k, v in result.phase_time_s.items())),
        _row("rejected inputs", str(result.rejected_inputs)),
    ]
    if result.ticks and result.tick_us.get("median"):
        budget_us = 1e6 / result.rate_hz
        rows.append(_row("loop step", f"median {result.tick_us['median']:.1f} µs, "
                                      f"p99 {result.tick_us['p99']:.1f} µs — the time one tick "
                                      "takes (read the input, tick the tree, filter and send "
                                      "the command, step the simulation); p99: 1 tick in 100 "
                                      f"took longer. A tick at {result.rate_hz:g} Hz has "
                                      f"{budget_us:,.0f} µs"))
    controller = html.escape(result.controller)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>PHAST report: {controller}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse}th,td{padding:4px 12px;text-align:left;"
        "border-bottom:1px solid #ddd}figure{margin:1.5em 0}img{max-width:100%}"
        ".frames{display:grid;grid-template-columns:repeat(3,1fr);gap:8px}"
        ".frames figure{margin:0}figcaption{font-size:0.9em;color:#555}"
        "pre{background:#f6f6f6;padding:1em;overflow-x:auto}</style></head><body>",
        f"<h1>{html.escape(task.TITLE)} with <code>{controller}</code>: "
        f"{html.escape(verdict)}</h1>",
        "<table>", *rows, "</table>",
    ]
    for note in notes:
        parts.append(f"<p>{html.escape(note)}</p>")
    if frame_files:
        parts.append("<h2>The simulation</h2><div class='frames'>")
        for name, caption in frame_files:
            parts.append(f"<figure><img src='{name}' alt='{html.escape(caption)}'>"
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")
        parts.append("</div>")
    parts.append("<h2>What the tree did</h2>")
    for fig_path, caption in figures:
        parts.append(f"<figure><img src='{fig_path.name}' alt='{html.escape(caption)}'>"
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    for name, caption in extra:
        parts.append(f"<figure><img src='{html.escape(name)}' alt='{html.escape(caption)}'>"
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    if text:
        parts.append(f"<h2>The tree</h2><pre>{html.escape(text)}</pre>")
    parts.append("<p>Files: <a href='metrics.json'>metrics.json</a></p></body></html>")
    page = out / "report.html"
    page.write_text("\n".join(parts), encoding="utf-8")
    return page
