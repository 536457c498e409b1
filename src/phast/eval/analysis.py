"""The study's analysis (docs/design.md §16): paired comparisons, the extra per-cell figures,
the validation of the operator model, and the files they go into.

:func:`comparisons` pairs every tree with every outcome baseline (``sct`` is an equivalence
test, not an outcome: it is left out) per operator on the trials both ran (the same scene,
participant and seed), and gives the exact McNemar p-value, Newcombe's interval of the paired
difference of success rates and Holm's adjustment over the whole family
(:mod:`phast.eval.paired`). :func:`study_outputs` writes ``comparisons.json``,
``design.json`` (the scenes and participants), ``validation.json``, adds the study's figures
to ``summary.json`` (collision rate, mode-switch share of time, phase transitions per minute,
intent effort) and draws the study's figures and page (:mod:`phast.eval.study_figures`,
:mod:`phast.eval.study_report`).
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from phast.eval.paired import PairedTable, holm, mcnemar_exact, newcombe_paired_interval

if TYPE_CHECKING:
    from phast.eval.outcome import EvalOutcome

# Baselines that are no outcome of the study: ``sct`` equals its tree by construction (an
# equivalence test and an authoring comparison).
NOT_OUTCOMES = ("sct",)
HERLANT_SWITCH_SHARE = 0.174
"""Share of task time spent switching modes with the JACO's modal joystick (Herlant, Holladay
& Srinivasa, HRI 2016)."""


def _pair_key(r: Mapping[str, Any]) -> tuple[str, str, int]:
    return (str(r["scene"]), str(r["participant"]), int(r["seed"]))


def comparisons(rows: Sequence[Mapping[str, Any]], trees: Sequence[str],
                baselines: Sequence[str], operators: Sequence[str],
                where: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """Every tree against every outcome baseline per operator (see the module docstring);
    ``where`` keeps only rows whose columns have these values."""
    by: dict[tuple[str, str], dict[tuple[str, str, int], bool]] = {}
    for r in rows:
        if where and any(r.get(k) != v for k, v in where.items()):
            continue
        by.setdefault((str(r["controller"]), str(r["operator"])), {})[_pair_key(r)] = \
            bool(r["success"])
    out: list[dict[str, Any]] = []
    for op in operators:
        for a in trees:
            for b in baselines:
                if b in NOT_OUTCOMES or a == b:
                    continue
                ra, rb = by.get((a, op), {}), by.get((b, op), {})
                keys = sorted(set(ra) & set(rb))
                t = PairedTable.of([ra[k] for k in keys], [rb[k] for k in keys])
                lo, hi = newcombe_paired_interval(t)
                out.append({
                    "a": a, "b": b, "operator": op, "n_pairs": t.n,
                    "only_a": t.only_a, "only_b": t.only_b,
                    "success_a": round((t.n11 + t.only_a) / t.n, 4) if t.n else None,
                    "success_b": round((t.n11 + t.only_b) / t.n, 4) if t.n else None,
                    "diff": round((t.only_a - t.only_b) / t.n, 4) if t.n else 0.0,
                    "diff_ci95": [round(lo, 4), round(hi, 4)],
                    "p": mcnemar_exact(t.only_a, t.only_b),
                })
    for c, adj in zip(out, holm([c["p"] for c in out]), strict=True):
        c["p_holm"] = adj
    return out


def cell_extras(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The study's figures of one controller × operator: collision rate, the share of time
    spent switching modes, phase transitions per minute, the mean effort meant."""
    n = len(rows)
    total = sum(float(r["time_s"]) for r in rows)
    switching = sum(float(r.get("mode_switch_s") or 0.0) for r in rows)
    transitions = sum(int(r.get("phase_transitions") or 0) for r in rows)
    hits = [int(r["collision"]) for r in rows if r.get("collision") not in (None, "")]
    return {
        "collision_rate": round(sum(hits) / len(hits), 4) if hits else None,
        "mode_switch_share": round(switching / total, 4) if total > 0 else None,
        "transitions_per_min": round(60.0 * transitions / total, 3) if total > 0 else None,
        "mean_intent_effort": round(statistics.fmean(float(r["input_effort"]) for r in rows), 4)
        if n else None,
    }


def validation(rows: Sequence[Mapping[str, Any]], design: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The operator model against what the cited papers measured (and what the parameter
    file fixes by construction)."""
    out: list[dict[str, Any]] = []
    mine = [r for r in rows if r["controller"] == "direct" and r["operator"] == "joystick"]
    if mine:
        extras = cell_extras(mine)
        out.append({
            "quantity": "share of task time spent switching modes, direct × joystick",
            "model": extras["mode_switch_share"], "cited": HERLANT_SWITCH_SHARE,
            "source": "Herlant, Holladay & Srinivasa, HRI 2016 (JACO, able-bodied users)",
            "kind": "emergent (the switch time per switch is drawn; the share follows from "
                    "how often the operator switches)"})
    people = design.get("participants", {})

    def med(op: str, key: str, item: int | None = None) -> float | None:
        vals = []
        for p in people.get(op, {}).values():
            v = p.get(key)
            if v is None:
                continue
            vals.append(float(v[item]) if item is not None else float(v))
        return round(statistics.median(vals), 4) if vals else None

    rows_spec = [
        ("median reaction time (s), joystick participants", "joystick", "reaction_s", None,
         "0.15-0.30", "Wolpert, Ghahramani & Jordan, Science 1995"),
        ("median BCI decoder noise (fraction of full scale)", "bci", "decoder_sigma", None,
         "0.2-0.6", "Collinger et al., Lancet 2013; Wodlinger et al., J Neural Eng 2015"),
        ("median depth / lateral perception error, joystick participants", "joystick",
         "perception_sigma_m", None, "about 2", "McIntyre, Stratta & Lacquaniti, "
         "J Neurophysiol 1997"),
        ("median tremor band (Hz), tremor participants", "tremor", "tremor_band_hz", 0,
         "4-12", "Deuschl, Bain & Brin, Mov Disord 1998"),
    ]
    for label, op, key, item, cited, source in rows_spec:
        if op not in people:
            continue
        if key == "perception_sigma_m":
            ratios = [p[key][1] / p[key][0] for p in people[op].values() if p[key][0] > 0]
            value = round(statistics.median(ratios), 3) if ratios else None
        else:
            value = med(op, key, item)
        out.append({"quantity": label, "model": value, "cited": cited, "source": source,
                    "kind": "by construction (drawn from the parameter file)"})
    return out


def study_outputs(outcome: EvalOutcome, baselines: Sequence[str]) -> None:
    """Write the study's files and add its figures to the summary (see the module
    docstring)."""
    out = outcome.out
    rows = outcome.rows
    outcome.comparisons = comparisons(rows, outcome.trees, baselines, outcome.operators)
    (out / "comparisons.json").write_text(json.dumps(outcome.comparisons, indent=2) + "\n",
                                          encoding="utf-8")
    (out / "design.json").write_text(json.dumps(outcome.design, indent=2, default=list) + "\n",
                                     encoding="utf-8")
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((str(r["controller"]), str(r["operator"])), []).append(r)
    for s in outcome.summary:
        s.update(cell_extras(groups.get((s["controller"], s["operator"]), [])))
    (out / "summary.json").write_text(json.dumps(outcome.summary, indent=2) + "\n",
                                      encoding="utf-8")
    valid = validation(rows, outcome.design)
    (out / "validation.json").write_text(json.dumps(valid, indent=2) + "\n", encoding="utf-8")
    outcome.validation = valid
