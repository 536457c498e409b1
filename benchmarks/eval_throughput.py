"""Throughput of ``phast eval`` in the kinematic world: trials per minute per engine and worker
count (docs/design.md §9).

    python benchmarks/eval_throughput.py                 # a table
    python benchmarks/eval_throughput.py --json          # one JSON object
    python benchmarks/eval_throughput.py --trials 10 --batch-trials 200 --workers 1,2

``--json`` prints one object mapping ``"ENGINE:WORKERS"`` (ENGINE ∈ {reference, batch},
WORKERS ∈ {1, 2}) to ``{"trials_per_min", "full_trials_per_min", ...}``. The workload is the
default sweep's mix — ``pour``, ``pour_paper``, ``direct`` and ``sct`` × every operator preset
× trial indices (``--trials`` for the reference engine, ``--batch-trials`` for the batch
engine, which is too fast to time on the reference's workload) — cut into the same units and
run through the same executor as ``phast eval`` (worker processes for 2 or more, this process
for 1), with nothing written to disk. Trials end when the cup is full, so besides plain
trials per minute the benchmark reports **full trials per minute**: simulated ticks per
minute over the 6,000 ticks of a 60 s trial at 100 Hz — the figure the targets are about
(batch on two workers ≥ 10,000 and ≥ 15× the reference engine on two workers).

Wall times include starting the worker processes; ``worker_start_s`` is what one worker
takes on its own from being spawned to ready (for the batch engine: importing it and loading
the compiled kernels). ``load`` is the 1-minute load average before and after each run: the
machine's cores may be shared with other work; run it on a quiet machine for numbers to
compare.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from phast.eval import plan
from phast.eval.executors import _start_worker, execute_units
from phast.eval.sweep import resolve_baselines, resolve_operators, resolve_trees
from phast.eval.trials import BATCH, ENGINES, REFERENCE
from phast.eval.work import UnitResult, WorkUnit, load_batch_kernels, plan_units

ROOT = Path(__file__).resolve().parents[1]
RATE_HZ = 100.0
FULL_TRIAL_S = 60.0
TARGET_BATCH_FULL_PER_MIN = 10_000.0
TARGET_SPEEDUP = 15.0


def workload(trials: int, seed: int) -> list:
    trees = resolve_trees([str(ROOT / "activities" / "pour.xml"),
                           str(ROOT / "activities" / "pour_paper.xml")])
    controllers = [(n, c) for n, c, _ in trees] + resolve_baselines(["direct", "sct"])
    return plan(controllers, resolve_operators(None), trials, seed, rate_hz=RATE_HZ)


def worker_start_s(engine: str) -> float:
    """Seconds from spawning one worker to its first (empty) task being done."""
    ctx = multiprocessing.get_context("spawn")
    t0 = time.perf_counter()
    with ProcessPoolExecutor(1, mp_context=ctx, initializer=_start_worker,
                             initargs=(os.getpid(), engine == BATCH)) as pool:
        pool.submit(os.getpid).result()
    return time.perf_counter() - t0


def measure(specs: list, engine: str, workers: int) -> dict[str, Any]:
    sim_s = 0.0
    count = 0
    ran = {BATCH: 0, REFERENCE: 0}

    def sink(unit: WorkUnit, result: UnitResult) -> None:
        nonlocal sim_s, count
        for row in result.rows:
            sim_s += row["time_s"]
            count += 1
            ran[row["engine"]] += 1

    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    units = plan_units(specs, engine, workers=workers)
    execute_units(units.units, sink, workers=workers)
    wall = time.perf_counter() - t0
    ticks = sim_s * RATE_HZ
    return {
        "trials_per_min": round(60.0 * count / wall, 1),
        "full_trials_per_min": round(60.0 * ticks / (FULL_TRIAL_S * RATE_HZ) / wall, 1),
        "trials": count,
        "units": len(units.units),
        "on_batch_engine": ran[BATCH],
        "wall_s": round(wall, 3),
        "mean_trial_s": round(sim_s / count, 2) if count else 0.0,
        "load": [round(load0, 2), round(os.getloadavg()[0], 2)],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=10,
                   help="trial indices per cell for the reference engine (default 10: 200 trials)")
    p.add_argument("--batch-trials", type=int, default=250,
                   help="trial indices per cell for the batch engine (default 250: 5,000 trials)")
    p.add_argument("--workers", default="1,2", help="worker counts to measure (default 1,2)")
    p.add_argument("--engines", default=",".join(ENGINES),
                   help="engines to measure (default reference,batch)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    try:
        counts = [int(w) for w in args.workers.split(",") if w]
    except ValueError:
        p.error(f"--workers: {args.workers!r} is not a list of numbers")
    engines = [e for e in args.engines.split(",") if e]
    if [e for e in engines if e not in ENGINES]:
        p.error(f"--engines: choose from {', '.join(ENGINES)}")
    if min(args.trials, args.batch_trials) < 1 or not counts or min(counts) < 1:
        p.error("--trials, --batch-trials and every worker count must be at least 1")
    sizes = {REFERENCE: args.trials, BATCH: args.batch_trials}
    if BATCH in engines:
        load_batch_kernels()  # compile the kernels once (or load them) before any timing
    out: dict[str, dict[str, Any]] = {}
    for engine in engines:
        specs = workload(sizes[engine], args.seed)
        start = round(worker_start_s(engine), 3) if max(counts) > 1 else None
        for w in counts:
            entry = measure(specs, engine, w)
            if w > 1:
                entry["worker_start_s"] = start
            out[f"{engine}:{w}"] = entry
    for w in counts:
        ref, batch = out.get(f"{REFERENCE}:{w}"), out.get(f"{BATCH}:{w}")
        if ref and batch and ref["full_trials_per_min"] > 0:
            batch["speedup_vs_reference"] = round(batch["full_trials_per_min"]
                                                  / ref["full_trials_per_min"], 1)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"kinematic trials at {RATE_HZ:g} Hz (pour, pour_paper, direct, sct × all presets), "
          f"{os.cpu_count()} cores")
    print(f"{'engine:workers':>15} {'trials':>7} {'wall s':>7} {'trials/min':>11} "
          f"{'full/min':>9} {'speed-up':>9} {'start s':>8} {'load':>11}")
    for key, r in out.items():
        speed = f"{r['speedup_vs_reference']:.1f}×" if "speedup_vs_reference" in r else ""
        start = f"{r['worker_start_s']:.2f}" if r.get("worker_start_s") is not None else ""
        print(f"{key:>15} {r['trials']:>7} {r['wall_s']:>7.2f} {r['trials_per_min']:>11.0f} "
              f"{r['full_trials_per_min']:>9.0f} {speed:>9} {start:>8} "
              f"{r['load'][0]:>5.2f}→{r['load'][1]:<5.2f}")
    top = out.get(f"{BATCH}:2")
    if top is not None:
        ok = top["full_trials_per_min"] >= TARGET_BATCH_FULL_PER_MIN and \
            top.get("speedup_vs_reference", TARGET_SPEEDUP) >= TARGET_SPEEDUP
        print(f"target: batch:2 ≥ {TARGET_BATCH_FULL_PER_MIN:,.0f} full trials/min and ≥ "
              f"{TARGET_SPEEDUP:g}× reference:2 — {'met' if ok else 'not met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
