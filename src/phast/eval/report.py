"""``report.html``: the sweep on one page — the answer, the table, the figures, the sizes.

For a study (randomised scenes or drawn participants) the page opens with the study itself
(:mod:`phast.eval.study_report`: the hypotheses and their verdicts, the main table, the paired
comparisons, the validation), rendered from ``study.md``, and goes on with the sweep's
details. Every table follows a sentence on what its statistics mean."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from phast.eval.figures import outcomes_file
from phast.tasks.views import SummaryColumn

if TYPE_CHECKING:
    from phast.eval.outcome import EvalOptions, EvalOutcome

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222;
       line-height: 1.4; padding: 0 1em; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border-bottom: 1px solid #ddd; padding: 0.25em 0.7em; text-align: right; }
th { background: #f4f4f4; } td.l, th.l { text-align: left; }
img { max-width: 100%; border: 1px solid #eee; margin: 0.5em 0 1.5em; }
.ok { color: #1a7f37; font-weight: 600; } .bad { color: #b42318; font-weight: 600; }
code { background: #f4f4f4; padding: 0 0.2em; }
.study th, .study td { text-align: left; vertical-align: top; }
"""


def _e(x: Any) -> str:
    return html.escape(str(x))


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100.0 * x:.1f} %"


def _num(x: float | None, nd: int = 1) -> str:
    return "—" if x is None else f"{x:.{nd}f}"


def summary_table(summary: list[dict[str, Any]], columns: Sequence[SummaryColumn] = ()) -> str:
    """The summary as an HTML table: the loop's figures and the task's ``columns``."""
    head = ("<tr><th class=l>controller</th><th class=l>operator</th><th>trials</th>"
            "<th>success</th><th>95 % interval</th><th>median time (s)</th>"
            + "".join(f"<th>{_e(c.label)}</th>" for c in columns)
            + "<th>mode switches (mean)</th><th>no phase (s, mean)</th></tr>")
    rows = []
    for s in summary:
        lo, hi = s["success_ci95"]
        rows.append(
            f"<tr><td class=l>{_e(s['controller'])}</td><td class=l>{_e(s['operator'])}</td>"
            f"<td>{s['trials']}</td><td>{_pct(s['success_rate'])}</td>"
            f"<td>{100 * lo:.1f}–{100 * hi:.1f} %</td><td>{_num(s['median_time_s'])}</td>"
            + "".join(f"<td>{_num(s.get(c.key), c.digits)}</td>" for c in columns)
            + f"<td>{_num(s['mean_mode_switches'], 2)}</td>"
            f"<td>{_num(s['mean_no_phase_s'], 2)}</td></tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def engines_paragraph(outcome: EvalOutcome) -> str:
    """Where the trials ran: how many on each engine, and why any went to the reference
    engine when the batch engine was asked for."""
    counts = ", ".join(f"{n} on the {_e(e)} engine" for e, n in outcome.engines.items())
    text = f"<p>Engines (asked: <code>{_e(outcome.engine)}</code>): {counts or 'none'}."
    if outcome.fallbacks:
        text += " On the reference engine because: " + "; ".join(
            f"{_e(reason)} ({n} trials)" for reason, n in outcome.fallbacks.items()) + "."
    return text + " Both engines give the same rows (docs/design.md §17).</p>"


SUMMARY_TEXT = (
    "<p>How to read it: <b>success</b> is the share of trials that ended in success, with "
    "Wilson's 95 % <b>interval</b> (the true rate lies in it with 95 % confidence; the fewer "
    "the trials, the wider it is); <b>median time</b> is the Kaplan–Meier median time to "
    "success, failures counted as not done by the time limit (— when fewer than half "
    "succeeded); the task's columns are means over the trials (shares for collisions); "
    "<b>mode switches</b> is the mean count of switches between translation and rotation; "
    "<b>no phase</b> the mean time in which no phase of the tree was active and the robot "
    "held.</p>")


def authoring_tables(a: dict[str, Any]) -> str:
    if not a or "error" in a:
        return ""
    parts = ["<table><tr><th class=l>activity</th><th class=l>model</th><th>phases/states</th>"
             "<th>conditions/transitions</th><th>guards</th><th>SCANs</th>"
             "<th>size</th></tr>"]
    labels = {"tree": "PHAST tree", "sct": "SCT (hand-written)",
              "fsm_adjacent": "FSM, neighbour transitions", "fsm_complete": "FSM, all transitions"}
    for activity, models in a.items():
        if activity in ("add_hover", "growth", "edit") or not isinstance(models, dict):
            continue
        for key, label in labels.items():
            m = models.get(key)
            if m is None:
                continue
            if key == "tree":
                cells = (m["phases"], m["conditions"], "—", m["scans"])
                if models.get("note"):
                    label += f" ({_e(models['note'])})"
            else:
                cells = (m["states"], m["transitions"], m["guards"], m["scans"])
            parts.append(f"<tr><td class=l>{_e(activity)}</td><td class=l>{label}</td>"
                         + "".join(f"<td>{c}</td>" for c in cells) + f"<td>{m['total']}</td></tr>")
    parts.append("</table>")
    add = a.get("add_hover")
    edit = a.get("edit", {})
    if add:
        parts.append(f"<p>Adding the <code>{_e(edit.get('phase', ''))}</code> phase "
                     f"({_e(edit.get('what', ''))}) to <code>{_e(edit.get('tree', ''))}</code>:"
                     "</p><table><tr><th class=l>model</th><th>added</th>"
                     "<th>removed or changed</th><th>edit</th></tr>")
        for key, label in labels.items():
            e = add.get(key)
            if e is not None:
                parts.append(f"<tr><td class=l>{label}</td><td>{e['added']}</td>"
                             f"<td>{e['removed_or_changed']}</td><td>{e['total']}</td></tr>")
        parts.append("</table>")
    return "".join(parts)


def write_study_report(outcome: EvalOutcome, opts: EvalOptions) -> Path:
    """Write ``report.html``: the answer, the task's targets, the summary, the figures."""
    out = outcome.out
    figs = {p.name: p for p in outcome.figures}
    checks = outcome.task.targets(outcome.summary)
    views = outcome.task.views(outcome.scene)
    outcomes_title = " and ".join(["Completion time", *(d.short for d in views.distributions)])
    body: list[str] = []
    if outcome.design:
        from phast.eval.study_report import study_html, study_markdown

        markdown = study_markdown(outcome, opts).replace(
            "# PHAST study", f"# PHAST study: {len(outcome.rows)} simulated trials", 1)
        body += [f"<div class=study>{study_html(markdown)}</div>", "<h1>The sweep in detail</h1>"]
    else:
        body.append(f"<h1>PHAST evaluation: {len(outcome.rows)} simulated trials</h1>")
    body += [
            f"<p>Controllers: {_e(', '.join(outcome.controllers))}. Operators: "
            f"{_e(', '.join(outcome.operators))}. {opts.trials} trials per cell, base seed "
            f"{opts.seed}, simulation <code>{_e(opts.sim)}</code> at {opts.rate_hz:g} Hz. "
            "Trial <i>i</i> has the same seed, hence the same operator noise, for every "
            "controller. Files: <code>trials.csv</code>, <code>summary.json</code>, "
            "<code>authoring.json</code>.</p>", engines_paragraph(outcome)]
    if "success_rate.png" in figs:
        body.append("<h2>Does PHAST help?</h2><img src='success_rate.png' alt='success rate'>")
    if checks:
        body.append("<h3>Targets</h3><ul>")
        for text, ok in checks:
            cls, mark = ("ok", "met") if ok else ("bad", "not met") if ok is not None else ("", "?")
            body.append(f"<li>{_e(text)} — <span class={cls}>{mark}</span></li>")
        body.append("</ul>")
    body.append("<h2>Summary</h2>" + SUMMARY_TEXT + summary_table(outcome.summary, views.summary))
    for name, title in ((outcomes_file(outcome), outcomes_title),
                        ("mode_switches.png", "Mode switches of direct teleoperation"),
                        ("phase_timeline.png", "A typical trial per controller")):
        if name in figs:
            body.append(f"<h2>{title}</h2><img src='{name}' alt='{_e(title)}'>")
    sizes = authoring_tables(outcome.authoring)
    if sizes:
        body.append("<h2>Authoring size: PHAST tree vs state machine</h2>"
                    "<p>Tree: phases + conditions + SCANs. State machine: states + transitions "
                    "+ guards (its states run the same SCANs). Counted from the structures.</p>")
        body.append(sizes)
    if "authoring_growth.png" in figs:
        body.append("<img src='authoring_growth.png' alt='authoring growth'>")
    if outcome.notes:
        body.append("<h2>Notes</h2><ul>" + "".join(f"<li>{_e(n)}</li>" for n in outcome.notes)
                    + "</ul>")
    title = "PHAST study" if outcome.design else "PHAST evaluation"
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{title}</title>"
            f"<style>{_CSS}</style></head><body>{''.join(body)}</body></html>\n")
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
