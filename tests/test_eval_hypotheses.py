"""The study's hypotheses and their verdicts, and the one report they are on
(phast.eval.hypotheses, phast.eval.study_report, phast.eval.report)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from phast.eval import EvalOptions, run_eval
from phast.eval.figures import strip_labels
from phast.eval.hypotheses import NOT_TESTED, REFUTED, SUPPORTED, Results, hypotheses, verdicts
from phast.eval.study_report import study_html

ROOT = Path(__file__).resolve().parents[1]


def comp(b: str, op: str, diff: float, p_holm: float, n: int = 100) -> dict:
    return {"a": "tree", "b": b, "operator": op, "n_pairs": n, "only_a": 0, "only_b": 0,
            "diff": diff, "diff_ci95": [diff - 0.1, diff + 0.1], "p": p_holm, "p_holm": p_holm}


def row(controller: str, op: str, rate: float) -> dict:
    return {"controller": controller, "operator": op, "success_rate": rate}


def by_key(results: Results) -> dict[str, tuple[str, str]]:
    return {v.hypothesis.key: (v.verdict, v.because) for v in verdicts(results)}


def test_every_shipped_hypothesis_has_a_label_and_a_rule():
    keys = [h.key for h in hypotheses()]
    assert keys == ["H1", "H2", "H3", "H4", "H5", "H6"]
    judged = by_key(Results(["tree"], [], [], []))
    assert all(v == NOT_TESTED for v, _ in judged.values())
    assert "did not run" in judged["H3"][1]


def test_h1_needs_a_significant_gain_over_every_direct_baseline():
    wins = [comp(b, "bci", 0.2, 0.001) for b in ("direct", "direct6", "autoswitch")]
    summary = [row("tree", "bci", 0.6)]
    assert by_key(Results(["tree"], summary, wins, []))["H1"][0] == SUPPORTED
    one_short = [*wins[:2], comp("autoswitch", "bci", 0.08, 0.13)]
    verdict, because = by_key(Results(["tree"], summary, one_short, []))["H1"]
    assert verdict == REFUTED and "+8.0 points against autoswitch" in because
    # two of three run, both won: not tested (the third is missing), never supported
    verdict, because = by_key(Results(["tree"], summary, wins[:2], []))["H1"]
    assert verdict == NOT_TESTED and "autoswitch" in because


def test_h2_h4_h5_h3_h6_follow_their_rules():
    summary = [row("tree", "bci", 0.5), row("blend", "bci", 0.6), row("auto", "bci", 0.7),
               row("tree", "joystick", 0.7), row("auto", "joystick", 0.65)]
    comps = [comp("blend", "bci", -0.05, 0.4), comp("direct", "joystick", 0.12, 0.2),
             comp("direct", "space", 0.05, 0.01)]
    valid = [{"quantity": "share of task time spent switching modes, direct × joystick",
              "model": 0.122}]
    judged = by_key(Results(["tree"], summary, comps, valid))
    assert judged["H2"][0] == SUPPORTED  # behind, but not significantly
    assert judged["H4"][0] == REFUTED  # 12 points apart
    assert judged["H5"][0] == NOT_TESTED  # no space operator in the summary
    assert judged["H3"][0] == REFUTED and "tree with joystick" in judged["H3"][1]
    assert judged["H6"][0] == SUPPORTED and "12.2 %" in judged["H6"][1]
    comps[0] = comp("blend", "bci", -0.2, 0.01)
    assert by_key(Results(["tree"], summary, comps, []))["H2"][0] == REFUTED


def test_the_study_markdown_is_rendered_as_html_tables_and_text_never_as_markup():
    html = study_html("# T\n\n| a | b |\n|---|---:|\n| <script>x</script> | 1 |\n\n![c](c.png)\n")
    assert "<table>" in html and "<td style=\"text-align:right\">1</td>" in html
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert '<img src="c.png" alt="c"' in html


@pytest.mark.slow
def test_a_study_has_one_readable_report_with_verdicts_and_comparisons(tmp_path):
    out = tmp_path / "study"
    outcome = run_eval(EvalOptions(
        trees=[str(ROOT / "activities" / "pour_any.xml")], baselines=["direct", "blend"],
        operators=["bci"], trials=1, scenes="random:2", participants=1, workers=1, out=out,
        progress=False))
    page = (out / "report.html").read_text()
    assert "<pre" not in page and "![" not in page and "| ---" not in page
    assert page.index("Hypotheses") < page.index("Main table") < page.index("Paired comparisons")
    for key in ("H1", "H2", "H3", "H4", "H5", "H6"):
        assert f"<strong>{key}.</strong>" in page
    assert page.count("not tested") >= 3  # H3 (no auto), H4 (no joystick), H5 (no space)
    assert re.search(r"<td>bci</td>\s*<td>pour_any</td>\s*<td>direct</td>", page)
    assert "How to read it" in page and "Newcombe" in page and "Holm" in page
    assert "not computed" not in page and "has no port" not in page
    assert '<img src="headline.png"' in page
    assert not (out / "study.html").exists() and (out / "study.md").is_file()
    assert outcome.traces["blend"][1].phase_names == ["direct"]  # inside, blend moves directly
    assert strip_labels("blend", ["direct"], outcome.trees) == ["blend"]  # its strip says blend
    assert strip_labels("pour_any", ["free", "tip"], outcome.trees) == ["free", "tip"]
    assert (out / "phase_timeline.png").is_file()
