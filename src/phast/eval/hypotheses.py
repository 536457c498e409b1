"""The study's hypotheses and a verdict for each (docs/design.md §16).

The hypotheses are fixed in ``phast/data/hypotheses.txt`` before any study is run, one a line
(``H1. ...``). :func:`verdicts` judges each against a sweep's results by the rule written
beside it here — the same rule whatever the numbers — and says:

- ``supported``: the results meet the hypothesis;
- ``refuted``: they do not (for a hypothesis that asks for a significant difference, a
  difference that is not significant after Holm's correction does not meet it);
- ``not tested``: the sweep did not run what the hypothesis is about (a controller or an
  operator), so it says nothing either way.

"The PHAST tree" is the first tree of the sweep (``--trees``'s first file). Significance is
Holm-adjusted exact McNemar ``p < 0.05`` over the sweep's comparisons
(:mod:`phast.eval.analysis`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

SUPPORTED, REFUTED, NOT_TESTED = "supported", "refuted", "not tested"
ALPHA = 0.05
"""The significance level of the hypotheses, after Holm's correction."""
DIRECT_BASELINES = ("direct", "direct6", "autoswitch")
EQUIVALENCE_POINTS = 10.0
"""H4: the tree and direct "differ by less than" this many points of success."""
SWITCH_SHARE = (0.10, 0.24)
"""H6: the share of task time spent switching modes that validates the operator model."""


@dataclass(frozen=True)
class Hypothesis:
    key: str
    """``H1``, ``H2``, ...: the line's label."""
    text: str


@dataclass(frozen=True)
class Verdict:
    hypothesis: Hypothesis
    verdict: str
    """:data:`SUPPORTED`, :data:`REFUTED` or :data:`NOT_TESTED`."""
    because: str
    """The numbers the verdict rests on, in words (or what was not run)."""


def hypotheses() -> tuple[Hypothesis, ...]:
    """The study's hypotheses, written before the study was run (``phast/data/hypotheses.txt``,
    one a line)."""
    text = resources.files("phast.data").joinpath("hypotheses.txt").read_text(encoding="utf-8")
    out = []
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        key, _, rest = line.partition(". ")
        out.append(Hypothesis(key, rest) if rest else Hypothesis("", line))
    return tuple(out)


@dataclass(frozen=True)
class Results:
    """What the verdicts are judged on: the sweep's trees, summary rows, comparisons and
    validation rows."""

    trees: Sequence[str]
    summary: Sequence[Mapping[str, Any]]
    comparisons: Sequence[Mapping[str, Any]]
    validation: Sequence[Mapping[str, Any]]

    @property
    def tree(self) -> str | None:
        return self.trees[0] if self.trees else None

    def comparison(self, b: str, operator: str) -> Mapping[str, Any] | None:
        for c in self.comparisons:
            if c["a"] == self.tree and c["b"] == b and c["operator"] == operator \
                    and c["n_pairs"]:
                return c
        return None

    def operators(self) -> list[str]:
        return list(dict.fromkeys(str(s["operator"]) for s in self.summary))

    def controllers(self) -> list[str]:
        return list(dict.fromkeys(str(s["controller"]) for s in self.summary))


def _points(c: Mapping[str, Any]) -> str:
    lo, hi = c["diff_ci95"]
    return (f"{100 * c['diff']:+.1f} points against {c['b']} [{100 * lo:+.1f}, {100 * hi:+.1f}], "
            f"Holm p {_p(c['p_holm'])}")


def _p(x: float) -> str:
    return f"{x:.2g}" if x >= 1e-4 else f"{x:.1e}"


def _significant_gain(c: Mapping[str, Any]) -> bool:
    return bool(c["diff"] > 0 and c["p_holm"] < ALPHA)


def _missing(what: str) -> str:
    return f"the sweep did not run {what}"


def _beats(results: Results, baselines: Sequence[str], operator: str) -> tuple[str, str]:
    """The tree succeeds significantly more often than each of ``baselines`` with
    ``operator``."""
    if results.tree is None:
        return NOT_TESTED, _missing("a PHAST tree")
    if operator not in results.operators():
        return NOT_TESTED, _missing(f"the {operator} operator")
    found = {b: results.comparison(b, operator) for b in baselines}
    shown = "; ".join(_points(c) for c in found.values() if c is not None)
    if any(c is not None and not _significant_gain(c) for c in found.values()):
        return REFUTED, f"{results.tree} with {operator}: {shown}"
    absent = [b for b, c in found.items() if c is None]
    if absent:
        return NOT_TESTED, (_missing(", ".join(absent)) + (f" ({shown})" if shown else ""))
    return SUPPORTED, f"{results.tree} with {operator}: {shown}"


def _h1(results: Results) -> tuple[str, str]:
    return _beats(results, DIRECT_BASELINES, "bci")


def _h2(results: Results) -> tuple[str, str]:
    if results.tree is None:
        return NOT_TESTED, _missing("a PHAST tree")
    c = results.comparison("blend", "bci")
    if c is None:
        return NOT_TESTED, _missing("blend with the bci operator")
    behind = c["diff"] < 0 and c["p_holm"] < ALPHA
    return (REFUTED if behind else SUPPORTED), (
        f"{results.tree} with bci: {_points(c)} (refuted only if significantly behind)")


def _h3(results: Results) -> tuple[str, str]:
    if "auto" not in results.controllers():
        return NOT_TESTED, _missing("auto")
    beaten = []
    for s in results.summary:
        if s["controller"] == "auto":
            continue
        auto = next((a for a in results.summary
                     if a["controller"] == "auto" and a["operator"] == s["operator"]), None)
        if auto is not None and s["success_rate"] > auto["success_rate"]:
            beaten.append(f"{s['controller']} with {s['operator']} "
                          f"({100 * s['success_rate']:.1f} % against auto's "
                          f"{100 * auto['success_rate']:.1f} %)")
    if beaten:
        return REFUTED, "auto is beaten by " + "; ".join(beaten)
    return SUPPORTED, "no controller succeeds more often than auto with any operator"


def _h4(results: Results) -> tuple[str, str]:
    if results.tree is None:
        return NOT_TESTED, _missing("a PHAST tree")
    c = results.comparison("direct", "joystick")
    if c is None:
        return NOT_TESTED, _missing("direct with the joystick operator")
    close = abs(100 * c["diff"]) < EQUIVALENCE_POINTS
    return (SUPPORTED if close else REFUTED), f"{results.tree} with joystick: {_points(c)}"


def _h5(results: Results) -> tuple[str, str]:
    return _beats(results, ("direct",), "space")


def _h6(results: Results) -> tuple[str, str]:
    row = next((v for v in results.validation
                if str(v.get("quantity", "")).startswith("share of task time spent switching")),
               None)
    if row is None or row.get("model") is None:
        return NOT_TESTED, _missing("direct with the joystick operator")
    share = float(row["model"])
    lo, hi = SWITCH_SHARE
    inside = lo <= share <= hi
    return (SUPPORTED if inside else REFUTED), (
        f"direct with joystick spends {100 * share:.1f} % of task time switching modes "
        f"({100 * lo:.0f}–{100 * hi:.0f} % asked)")


RULES: dict[str, Callable[[Results], tuple[str, str]]] = {
    "H1": _h1, "H2": _h2, "H3": _h3, "H4": _h4, "H5": _h5, "H6": _h6,
}
"""Each hypothesis's rule, by its label."""


def verdicts(results: Results) -> list[Verdict]:
    """A verdict for every hypothesis (see the module docstring)."""
    out = []
    for h in hypotheses():
        rule = RULES.get(h.key)
        if rule is None:
            out.append(Verdict(h, NOT_TESTED, "no rule judges this hypothesis"))
            continue
        verdict, because = rule(results)
        out.append(Verdict(h, verdict, because))
    return out
