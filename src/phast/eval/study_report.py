"""The study's page: ``study.md``, rendered into ``report.html`` (docs/design.md §16).

In order: what was run (the command's design), the hypotheses — fixed in
``phast/data/hypotheses.txt`` before any study was run, so they stand before the numbers on the
page — with a verdict each (:mod:`phast.eval.hypotheses`), the headline figure, the main table
(per operator and controller: collision-free success with its Wilson interval, Kaplan–Meier
median time to success, collisions, mode-switch share of time, chatter, effort meant), the
paired comparisons (``comparisons.json``), the validation of the operator model, and the other
figures; each table follows a paragraph on what its statistics mean. :func:`study_html`
renders the Markdown with markdown-it-py (CommonMark and tables; raw HTML in it is shown as
text).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from markdown_it import MarkdownIt

from phast.eval.analysis import NOT_OUTCOMES
from phast.eval.hypotheses import NOT_TESTED, REFUTED, SUPPORTED, Results, Verdict, verdicts

if TYPE_CHECKING:
    from phast.eval.outcome import EvalOptions, EvalOutcome

MAIN_TABLE_TEXT = (
    "How to read it. **Success** is the share of trials that ended in success by the "
    "task's rule (done within the time limit, nothing collided). The **95 % interval** is"
    " Wilson's score interval: the true success rate lies in it with 95 % confidence; "
    "with few trials it is wide (12 trials span about ±25 points), so differences inside "
    "it are noise. **Median time to success** is the Kaplan–Meier median with failures "
    "counted as not done by the time limit (— when fewer than half succeeded). "
    "**Collisions** is the share of trials in which the held object entered another "
    "object. **Mode-switch share** is the share of task time spent switching between "
    "translation and rotation (direct teleoperation with modes). **Transitions / min** "
    "counts phase changes a minute (chatter between phases). **Effort meant** is the "
    "input the operator meant to give, integrated over the trial (full deflection for a "
    "second counts 1).")
COMPARISON_TEXT = (
    "How to read it. Each row pairs the tree with a baseline on the same trials (the same "
    "scene, participant and seed). **Pairs** is the number of such trials; **only tree** and "
    "**only baseline** count the pairs in which only one of the two succeeded — the only "
    "pairs that tell them apart. **Difference** is the tree's success rate minus the "
    "baseline's, in points. The **95 % interval** (Newcombe's, for paired data) holds the true "
    "difference with 95 % confidence: one that contains 0 shows no difference. **p (exact "
    "McNemar)** is the chance of discordant pairs at least this uneven if the two controllers "
    "were equally good. **p (Holm)** is that chance adjusted for the number of comparisons "
    "on the page (the more comparisons, the more likely one is small by luck): below 0.05 the "
    "difference is significant.")
VALIDATION_TEXT = (
    "How to read it. **Model** is what the simulated participants did (emergent) or were "
    "drawn with (by construction); **cited** is what the cited study measured in people. An "
    "emergent figure near the cited one supports the operator model; one by construction "
    "only checks that the parameter file was read as written.")
VERDICT_TEXT = (
    "Each hypothesis is judged by a rule fixed with it: *supported* when the results meet "
    "it, *refuted* when they do not (a difference that the hypothesis asks to be significant "
    "and that is not, after Holm's correction, does not meet it), *not tested* when the "
    "sweep did not run the controllers or operators it is about. \"The PHAST tree\" is the "
    "sweep's first tree.")
MARK = {SUPPORTED: "✔ supported", REFUTED: "✘ refuted", NOT_TESTED: "– not tested"}


def _cell(text: str) -> str:
    """Text for a Markdown table cell."""
    return str(text).replace("|", "\\|").replace("\n", " ")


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
             "(points) | 95 % interval (Newcombe) | p (exact McNemar) | p (Holm) |",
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


def verdict_table(found: Sequence[Verdict]) -> list[str]:
    lines = ["| hypothesis | verdict | on what |", "|---|---|---|"]
    for v in found:
        label = f"**{v.hypothesis.key}.** " if v.hypothesis.key else ""
        lines.append(f"| {label}{_cell(v.hypothesis.text)} | **{MARK[v.verdict]}** | "
                     f"{_cell(v.because)} |")
    return lines


def study_results(outcome: EvalOutcome) -> Results:
    return Results(outcome.trees, outcome.summary, outcome.comparisons, outcome.validation)


def study_markdown(outcome: EvalOutcome, opts: EvalOptions) -> str:
    """The study's page as Markdown (see the module docstring)."""
    figs = {p.name for p in outcome.figures}
    found = verdicts(study_results(outcome))
    md = ["# PHAST study", "", *design_lines(outcome, opts), "", "## Hypotheses", "",
          "Stated before the study was run, and judged on its results:", "",
          *verdict_table(found), "", VERDICT_TEXT, ""]
    if "headline.png" in figs:
        md += ["## Headline", "", "![Collision-free success of each controller against the "
               "operator's noise, a panel per number of goals](headline.png)", ""]
    md += ["## Main table", "", MAIN_TABLE_TEXT, "", *main_table(outcome.summary), "",
           "## Paired comparisons", "", COMPARISON_TEXT, "",
           *comparison_table(outcome.comparisons), "",
           "## Validation of the operator model", "", VALIDATION_TEXT, "",
           *validation_table(outcome.validation), ""]
    for name, title, text in (
            ("time_to_success.png", "Time to success",
             "The share of trials done by each time (Kaplan–Meier), per operator."),
            ("mode_switch_share.png", "Mode-switch share of task time",
             "How much of the task time each controller spends switching modes."),
            ("chatter.png", "Chatter (phase transitions per minute)",
             "How often the active phase changes: many changes a minute mean the assistance "
             "flickers between phases.")):
        if name in figs:
            md += [f"## {title}", "", text, "", f"![{title}]({name})", ""]
    return "\n".join(md) + "\n"


def study_html(markdown: str) -> str:
    """The study's Markdown as HTML (a fragment for the report's body)."""
    return str(MarkdownIt("commonmark", {"html": False}).enable("table").render(markdown))


def write_study_page(outcome: EvalOutcome, opts: EvalOptions) -> Path:
    """Write ``study.md`` (the report's study part, as Markdown); returns the file."""
    path = outcome.out / "study.md"
    path.write_text(study_markdown(outcome, opts), encoding="utf-8")
    return path
