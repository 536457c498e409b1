"""``phast eval``: the simulated user study (docs/design.md §6a).

``--trees`` and ``--operators`` take several values (``--trees a.xml b.xml``), may be
repeated, and accept commas; ``--baselines`` takes a comma-separated list (``direct,sct``; an
empty string for none). Exit status: 0 done, 1 an invalid tree or scene, 2 a usage error
(bad option, missing file, unreachable scheduler), 130 interrupted — never a traceback for a
user's mistake. SIGTERM and SIGHUP stop a sweep like Ctrl-C: workers stopped, finished trials
kept; workers whose sweep was killed outright end by themselves (:mod:`phast.eval.parent_watch`).
One sweep at a time writes to an output directory (:mod:`phast.eval.lock`).
"""

from __future__ import annotations

import json
import signal
import threading
from collections.abc import Sequence
from typing import Annotated, Any

import typer

from phast.baselines.registry import BASELINES
from phast.cli.common import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, MAX_SEED, fail, say, variadic
from phast.eval.executors import ExecutorError, TrialFailed
from phast.eval.outcome import (
    DEFAULT_BASELINES,
    DEFAULT_TRIALS,
    STUDY_BASELINES,
    STUDY_TRIALS,
    EvalOptions,
    default_trials,
)
from phast.eval.plan import SweepPlan
from phast.eval.sweep import DEFAULT_TREES, STUDY_TREES, EvalError, run_eval
from phast.eval.trials import BATCH, ENGINES
from phast.inputs.registry import PRESETS
from phast.robots.registry import simulation_names

COMMAND = variadic("--trees", "--operators")
"""The command class of ``phast eval`` (several values after ``--trees`` and ``--operators``)."""


def _split(values: Sequence[str] | None) -> list[str] | None:
    if values is None:
        return None
    return [v for item in values for v in item.split(",") if v]


def _table(summary: list[dict[str, Any]], columns: Sequence[Any]) -> str:
    shown = [c for c in columns if c.short]
    lines = [f"{'controller':<12} {'operator':<9} {'trials':>6} {'success':>8} "
             f"{'95% interval':>15} {'median s':>9} "
             + "".join(f"{c.short:>{len(c.short) + 1}} " for c in shown) + f"{'switches':>8}"]
    for s in summary:
        lo, hi = s["success_ci95"]
        med = "—" if s["median_time_s"] is None else f"{s['median_time_s']:.1f}"
        cells = "".join(
            f"{'—' if s.get(c.key) is None else format(s[c.key], f'.{c.digits}f'):>{len(c.short) + 1}} "
            for c in shown)
        lines.append(
            f"{s['controller']:<12} {s['operator']:<9} {s['trials']:>6} "
            f"{100 * s['success_rate']:>7.1f}% {100 * lo:>6.1f}–{100 * hi:>5.1f} % "
            f"{med:>9} {cells}{s['mean_mode_switches']:>8.2f}")
    return "\n".join(lines)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _stop_on_sigterm() -> Any:
    """SIGTERM stops a sweep like Ctrl-C: workers stopped, finished trials kept."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _interrupt)


def eval_(
    trees: Annotated[list[str] | None, typer.Option(
        "--trees", metavar="FILE...",
        help=f"PHAST tree files (default: {' '.join(DEFAULT_TREES)}; with --scenes random:N: "
        f"{' '.join(STUDY_TREES)})")] = None,
    baselines: Annotated[str | None, typer.Option(
        metavar="LIST", help=f"comma-separated baselines: {BASELINES.listing()} (default: "
        f"{','.join(DEFAULT_BASELINES)}; with --scenes random:N or --participants: "
        f"{','.join(STUDY_BASELINES)}; '' none)")] = None,
    operators: Annotated[list[str] | None, typer.Option(
        "--operators", metavar="PRESET...",
        help=f"operator presets (default: all: {' '.join(PRESETS.names())})")] = None,
    trials: Annotated[int | None, typer.Option(
        min=1, metavar="N", help=f"trials per controller × operator (default "
        f"{DEFAULT_TRIALS}); with --scenes random:N or --participants M, repetitions of each "
        f"scene × participant (default {STUDY_TRIALS}: N × M trials per cell)")] = None,
    sim: Annotated[str, typer.Option(help=f"simulation: {', '.join(simulation_names())}")] = "kinematic",
    seed: Annotated[int, typer.Option(
        min=0, max=MAX_SEED, metavar="S", help="base seed; trial i's seed is derived from it")] = 0,
    workers: Annotated[int | None, typer.Option(
        min=1, metavar="N",
        help="worker processes (default: one per core; 1 runs in this process)")] = None,
    dask: Annotated[str | None, typer.Option(
        metavar="ADDRESS", help="run the trials on the Dask scheduler at ADDRESS "
        "(tcp://host:port), or on a local Dask cluster of N worker processes (local, "
        "local:N)")] = None,
    out: Annotated[str, typer.Option(metavar="DIR", help="output directory")] = "eval-out",
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
    scene: Annotated[str | None, typer.Option(metavar="SCENE",
                                              help="scene file (default: shipped)")] = None,
    rate: Annotated[float, typer.Option(metavar="HZ", help="tick rate")] = 100.0,
    duration: Annotated[float | None, typer.Option(
        metavar="S", help="trial length (default: the scene's time limit)")] = None,
    no_figures: Annotated[bool, typer.Option("--no-figures",
                                             help="skip figures and the report")] = False,
    scenes: Annotated[str, typer.Option(
        metavar="default|random:N",
        help="the scene, or N randomised scenes drawn from the seed (every controller gets "
        "the same)")] = "default",
    participants: Annotated[int | None, typer.Option(
        min=1, metavar="M", help="M virtual participants per operator preset, drawn from "
        "the shipped participants.toml (default: the presets themselves)")] = None,
    engine: Annotated[str, typer.Option(
        metavar="ENGINE", help=f"{' or '.join(ENGINES)}: batch steps many kinematic trials at "
        "once in compiled kernels (trials it cannot run go to the reference engine); "
        "reference runs each trial alone. Both give the same rows.")] = BATCH,
    batch_size: Annotated[int | None, typer.Option(
        min=1, metavar="N", help="trials per batch (default: from the trial and worker "
        "counts)")] = None,
    main: Annotated[str | None, typer.Option(
        metavar="ID", help="the tree to use in files with several trees (default: "
        "main_tree_to_execute, else the only one)")] = None,
) -> None:
    """A simulated user study: every controller × operator preset × trial in the closed loop.

    Prints its plan first (the trial count and how it is made up, the engines, a rough
    time). Writes trials.csv, summary.json, figures and report.html to --out. Rerunning with
    the same --out runs only the trials not yet in trials.csv.
    """
    def show_plan(plan: SweepPlan) -> None:
        say(plan.text(), err=as_json)

    opts = EvalOptions(
        trees=_split(trees), main=main,
        baselines=(_split([baselines]) or []) if baselines is not None else list(
            STUDY_BASELINES if scenes != "default" or participants is not None
            else DEFAULT_BASELINES),
        operators=_split(operators),
        trials=trials if trials is not None else default_trials(scenes, participants),
        sim=sim, seed=seed, workers=workers,
        dask=dask, out=out, scene=scene, rate_hz=rate, duration_s=duration,
        figures=not no_figures, scenes=scenes, participants=participants, engine=engine,
        batch_size=batch_size, on_plan=show_plan,
    )
    if engine not in ENGINES:
        fail(f"--engine: unknown engine {engine!r} (choose from {', '.join(ENGINES)})",
             EXIT_USAGE)
    if operators is not None and not opts.operators:
        fail("--operators needs at least one preset", EXIT_USAGE)
    previous = _stop_on_sigterm()
    try:
        outcome = run_eval(opts)
    except EvalError as exc:
        fail(str(exc), exc.code)
    except ExecutorError as exc:
        fail(str(exc), EXIT_USAGE)
    except TrialFailed as exc:
        fail(f"{exc}; the trials that finished are in {out}/trials.csv")
    except KeyboardInterrupt:
        fail(f"interrupted; the trials that finished are in {out}/trials.csv — run the same "
             "command again to continue", EXIT_INTERRUPTED)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if as_json:
        print(json.dumps(outcome.summary, indent=2))
    else:
        views = outcome.task.views(outcome.scene)
        say(_table(outcome.summary, views.summary))
        done = f"{outcome.ran} trials run"
        if outcome.skipped:
            done += f", {outcome.skipped} already in {outcome.out / 'trials.csv'}"
        where = ", ".join(f"{n} on the {e} engine" for e, n in outcome.engines.items())
        if where:
            done += f" ({where})"
        say(f"{done}; results in {outcome.out}/ (summary.json, trials.csv)")
        for reason, n in outcome.fallbacks.items():
            say(f"note: {n} trials ran on the reference engine: {reason}")
        for note in outcome.notes:
            say(f"note: {note}")
        if not no_figures:
            what = "the study: hypotheses, comparisons, figures" if outcome.design \
                else "the figures and tables"
            say(f"report: {outcome.out / 'report.html'} ({what})")
    raise typer.Exit(EXIT_OK)
