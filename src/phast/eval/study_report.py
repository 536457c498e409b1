"""The study's page: ``study.md`` (and the same as ``study.html``), docs/design.md §16.

In order: what was run (the command's design), the hypotheses — fixed in
``phast/data/hypotheses.txt`` before any study was run, so they stand before the numbers on the
page —, the headline figure, the
main table (per operator and controller: collision-free success with its Wilson interval,
Kaplan–Meier median time to success, collisions, mode-switch share of time, chatter, effort
meant), the paired comparisons (``comparisons.json``), the validation of the operator model,
and the other figures.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from phast.eval.analysis import NOT_OUTCOMES

if TYPE_CHECKING:
    from phast.eval.outcome import EvalOptions, EvalOutcome

def hypotheses() -> tuple[str, ...]:
    """The study's hypotheses, written before the study was run (``phast/data/hypotheses.txt``,
    one a line)."""
    text = resources.files("phast.data").joinpath("hypotheses.txt").read_text(encoding="utf-8")
    return tuple(line for line in text.splitlines() if line and not line.startswith("#"))


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100.0 * x:.1f} %"


def _num(x: float | None, nd: int = 1) -> str:
    return "—" if x is None else f"{x:.{nd}f}"


def _p(x: float) -> str:
    return f"{x:.2g}" if x >= 1e-4 else f"{x:.1e}"


def main_table(summary: Sequence[Mapping[str, Any]]) -> list[str]:
    """The main table as Markdown lines."""
    lines = ["| operator | controller | trials | success | 95 % interval | median time to "
             "success (s, KM) | collisions | mode-switch share | transitions / min | "
             "effort meant |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for s in sorted(summary, key=lambda s: (s["operator"], -s["success_rate"])):
        if s["controller"] in NOT_OUTCOMES:
            continue
        lo, hi = s["success_ci95"]
        lines.append(
            f"| {s['operator']} | {s['controller']} | {s['trials']} | "
            f"{_pct(s['success_rate'])} | {100 * lo:.1f}–{100 * hi:.1f} % | "
            f"{_num(s['median_time_s'])} | {_pct(s.get('collision_rate'))} | "
            f"{_pct(s.get('mode_switch_share'))} | {_num(s.get('transitions_per_min'), 2)} | "
            f"{_num(s.get('mean_intent_effort'), 2)} |")
    return lines


def comparison_table(comps: Sequence[Mapping[str, Any]]) -> list[str]:
    lines = ["| operator | tree | baseline | pairs | only tree | only baseline | difference "
             "| 95 % interval (Newcombe) | p (exact McNemar) | p (Holm) |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for c in comps:
        lo, hi = c["diff_ci95"]
        lines.append(f"| {c['operator']} | {c['a']} | {c['b']} | {c['n_pairs']} | "
                     f"{c['only_a']} | {c['only_b']} | {100 * c['diff']:+.1f} | "
                     f"{100 * lo:+.1f} to {100 * hi:+.1f} | {_p(c['p'])} | {_p(c['p_holm'])} |")
    return lines


def validation_table(valid: Sequence[Mapping[str, Any]]) -> list[str]:
    lines = ["| quantity | model | cited | source | how |", "|---|---:|---:|---|---|"]
    for v in valid:
        model = v["model"]
        text = _pct(model) if isinstance(model, float) and "share" in v["quantity"] else \
            ("—" if model is None else f"{model}")
        cited = v["cited"]
        cited_text = _pct(cited) if isinstance(cited, float) else str(cited)
        lines.append(f"| {v['quantity']} | {text} | {cited_text} | {v['source']} | "
                     f"{v['kind']} |")
    return lines


def design_lines(outcome: EvalOutcome, opts: EvalOptions) -> list[str]:
    scenes = outcome.design.get("scenes", {})
    goals: dict[int, int] = {}
    for s in scenes.values():
        goals[int(s.get("goals", 1))] = goals.get(int(s.get("goals", 1)), 0) + 1
    people = outcome.design.get("participants", {})
    trees = ", ".join(outcome.trees) or "none"
    base = ", ".join(c for c in outcome.controllers if c not in outcome.trees)
    return [
        f"Scenes: `{opts.scenes}` (seed {opts.seed}): {len(scenes)} scenes, "
        + ", ".join(f"{n} with {k} goal{'s' if k > 1 else ''}" for k, n in sorted(goals.items()))
        + f"; {sum(int(s.get('obstacle', 0)) for s in scenes.values())} with an obstacle. "
        f"Participants: {', '.join(f'{len(v)} {op}' for op, v in people.items())}. "
        f"{opts.trials} repetition(s) each. Trees: {trees}. Baselines: {base}. Every "
        "controller ran the same scene, participant and seed (paired trials). Simulation "
        f"`{opts.sim}` at {opts.rate_hz:g} Hz.",
    ]


def write_study_page(outcome: EvalOutcome, opts: EvalOptions) -> Path:
    """Write ``study.md`` and ``study.html``; returns the Markdown file."""
    figs = {p.name for p in outcome.figures}
    md = ["# PHAST study", "", *design_lines(outcome, opts), "", "## Hypotheses", "",
          "Stated before the study was run:", "", *(f"- {h}" for h in hypotheses()), ""]
    if "headline.png" in figs:
        md += ["## Headline", "", "![headline](headline.png)", ""]
    md += ["## Main table", "", *main_table(outcome.summary), "",
           "## Paired comparisons (`comparisons.json`)", "",
           *comparison_table(outcome.comparisons), "",
           "## Validation of the operator model", "", *validation_table(outcome.validation),
           ""]
    for name, title in (("time_to_success.png", "Time to success"),
                        ("mode_switch_share.png", "Mode-switch share of task time"),
                        ("chatter.png", "Chatter (phase transitions per minute)")):
        if name in figs:
            md += [f"## {title}", "", f"![{title}]({name})", ""]
    path = outcome.out / "study.md"
    text = "\n".join(md) + "\n"
    path.write_text(text, encoding="utf-8")
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>PHAST study</title>"
            "</head><body><pre style='white-space: pre-wrap'>" + html.escape(text)
            + "</pre></body></html>\n")
    (outcome.out / "study.html").write_text(page, encoding="utf-8")
    return path
