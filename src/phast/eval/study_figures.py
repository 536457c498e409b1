"""The study's figures (docs/design.md §16; matplotlib, Agg; PNG files in the output directory).

``headline.png``
    collision-free success against the BCI participants' decoder noise (the fraction of full
    scale of their AR(1) decoding noise), a curve per controller, a panel per number of goals (pouring: cups);
    each panel's inset shows the paired differences (first tree − each baseline) in that panel
    with Newcombe's 95 % intervals. Participants are grouped in up to four bins of noise.
``time_to_success.png``
    Kaplan–Meier curves of the share of trials succeeded by time ``t`` (failures censored
    when they ended), a panel per operator.
``mode_switch_share.png``
    the share of task time spent switching modes, per controller and operator.
``chatter.png``
    phase transitions per minute, per controller and operator.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from phast.eval.analysis import NOT_OUTCOMES, cell_extras, comparisons
from phast.eval.figures import _style, controller_colours
from phast.eval.survival import km_curve

if TYPE_CHECKING:
    from phast.eval.outcome import EvalOutcome

NOISE_OPERATOR = "bci"
NOISE_KEY = "decoder_sigma"


def _shown(outcome: EvalOutcome) -> list[str]:
    return [c for c in outcome.controllers if c not in NOT_OUTCOMES]


def headline(outcome: EvalOutcome, path: Path) -> Path | None:
    """See the module docstring; ``None`` without BCI participants."""
    people = outcome.design.get("participants", {}).get(NOISE_OPERATOR, {})
    scenes = outcome.design.get("scenes", {})
    rows = [r for r in outcome.rows if r["operator"] == NOISE_OPERATOR]
    if not people or not rows:
        return None
    _style()
    noise = {name: float(p[NOISE_KEY]) for name, p in people.items()}
    ordered = sorted(noise, key=lambda n: noise[n])
    n_bins = min(4, len(ordered))
    bins = [ordered[round(i * len(ordered) / n_bins):round((i + 1) * len(ordered) / n_bins)]
            for i in range(n_bins)]
    counts = sorted({int(s.get("goals", 1)) for s in scenes.values()}) or [1]
    shown = _shown(outcome)
    colours = controller_colours(outcome.controllers)
    fig, axes = plt.subplots(1, len(counts), figsize=(4.6 * len(counts), 4.2), sharey=True,
                             squeeze=False)
    for ax, k in zip(axes[0], counts, strict=True):
        mine = [r for r in rows if int(scenes.get(str(r["scene"]), {}).get("goals", 1)) == k]
        for c in shown:
            xs, ys = [], []
            for b in bins:
                got = [bool(r["success"]) for r in mine
                       if r["controller"] == c and r["participant"] in b]
                if got:
                    xs.append(float(np.mean([noise[n] for n in b])))
                    ys.append(sum(got) / len(got))
            style = "-" if c in outcome.trees else "--"
            ax.plot(xs, ys, style, marker="o", ms=4, color=colours[c], label=c,
                    lw=2.2 if c in outcome.trees else 1.4)
        n_scenes = len({r["scene"] for r in mine})
        ax.set_title(f"{k} goal{'s' if k > 1 else ''} to choose from ({n_scenes} scenes)")
        ax.set_xlabel("BCI decoder noise (fraction of full scale)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        if outcome.trees:
            diffs = comparisons(mine, outcome.trees[:1], [b for b in shown
                                                          if b not in outcome.trees],
                                [NOISE_OPERATOR])
            if diffs:
                inset = ax.inset_axes((0.57, 0.62, 0.4, 0.34))
                for i, d in enumerate(diffs):
                    lo, hi = d["diff_ci95"]
                    inset.errorbar(d["diff"], i, xerr=[[d["diff"] - lo], [hi - d["diff"]]],
                                   fmt="o", ms=3, color=colours[d["b"]], capsize=2)
                inset.axvline(0.0, color="#444", lw=0.8)
                inset.set_yticks(range(len(diffs)), [d["b"] for d in diffs], fontsize=6)
                inset.set_xlim(-1.0, 1.0)
                inset.tick_params(axis="x", labelsize=6)
                inset.set_title(f"{outcome.trees[0]} − baseline", fontsize=7)
    axes[0][0].set_ylabel("collision-free success (share of trials)")
    axes[0][-1].legend(loc="lower left", fontsize=7, ncol=2)
    fig.suptitle("Collision-free success against BCI noise, virtual BCI participants")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def time_to_success(outcome: EvalOutcome, path: Path) -> Path:
    _style()
    ops = outcome.operators
    colours = controller_colours(outcome.controllers)
    fig, axes = plt.subplots(1, len(ops), figsize=(4.2 * len(ops), 3.6), sharey=True,
                             squeeze=False)
    limit = max((float(r["time_s"]) for r in outcome.rows), default=60.0)
    for ax, op in zip(axes[0], ops, strict=True):
        for c in _shown(outcome):
            g = [r for r in outcome.rows if r["controller"] == c and r["operator"] == op]
            if not g:
                continue
            q, done = km_curve([float(r["time_s"]) for r in g], [bool(r["success"]) for r in g])
            xs = np.concatenate([[0.0], q, [limit]])
            ys = np.concatenate([[0.0], done, [done[-1] if len(done) else 0.0]])
            ax.step(xs, ys, where="post", color=colours[c], label=c,
                    lw=2.0 if c in outcome.trees else 1.2)
        ax.axhline(0.5, color="#999", lw=0.7, ls=":")
        ax.set_title(op)
        ax.set_xlabel("time (s)")
        ax.set_ylim(0.0, 1.0)
    axes[0][0].set_ylabel("succeeded by t (Kaplan–Meier)")
    axes[0][-1].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _bars(outcome: EvalOutcome, path: Path, key: str, ylabel: str, title: str,
          reference: tuple[float, str] | None = None) -> Path:
    _style()
    cs, ops = _shown(outcome), outcome.operators
    colours = controller_colours(outcome.controllers)
    cells: Mapping[tuple[str, str], Any] = {
        (c, o): cell_extras([r for r in outcome.rows if r["controller"] == c
                             and r["operator"] == o]) for c in cs for o in ops}
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(ops) * len(cs) * 0.4 + 2), 3.6))
    width = 0.8 / max(1, len(cs))
    for i, c in enumerate(cs):
        ys = [cells[(c, o)].get(key) or 0.0 for o in ops]
        ax.bar(np.arange(len(ops)) + (i - (len(cs) - 1) / 2) * width, ys, width,
               color=colours[c], label=c)
    if reference is not None:
        ax.axhline(reference[0], color="#444", ls="--", lw=1.0)
        ax.text(len(ops) - 0.5, reference[0], reference[1], fontsize=7, ha="right",
                va="bottom")
    ax.set_xticks(range(len(ops)), ops)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def draw_study(outcome: EvalOutcome) -> list[Path]:
    """Every study figure that has data, in the output directory."""
    out = outcome.out
    paths: list[Path | None] = [
        headline(outcome, out / "headline.png"),
        time_to_success(outcome, out / "time_to_success.png"),
        _bars(outcome, out / "mode_switch_share.png", "mode_switch_share",
              "share of task time", "Time spent switching modes",
              (0.174, "Herlant et al. 2016: 17.4 %")),
        _bars(outcome, out / "chatter.png", "transitions_per_min",
              "phase transitions per minute", "Chatter"),
    ]
    return [p for p in paths if p is not None]

