"""Throughput and memory of the batch engine's kernels: full 60 s trials per minute on 1 and 2
processes, and the peak memory of a 10,000-trial run.

    python benchmarks/batch_throughput.py                  # a table
    python benchmarks/batch_throughput.py --json           # one JSON object
    python benchmarks/batch_throughput.py --trials 50 --workers 1,2 --rss-trials 10000

The workload is ``phast eval``'s default mix — ``pour``, ``pour_paper``, ``direct`` and ``sct``
× every operator preset × ``--trials`` trial indices — run by
:func:`phast.eval.batch.run_batch`: in this process for 1 worker, split into equal
interleaved shares over spawned processes for more. Trials end when the cup is full, so
besides trials per minute the benchmark reports **full trials per minute**: simulated ticks
per minute over the 6,000 ticks of a 60 s trial at 100 Hz. ``wall_s`` includes starting the
workers (``worker_start_s``: a fresh interpreter importing the engine and loading its
compiled kernels from the cache); ``steady_full_trials_per_min`` counts only the time the
workers spent running trials. ``rss`` runs ``--rss-trials`` trials in a fresh process and
reports its peak resident memory next to the same process's after importing the engine.
The machine's cores may be shared with other work; ``load`` is the 1-minute load average
before and after the measurement.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import resource
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

RATE_HZ = 100.0
FULL_TRIAL_TICKS = 6000.0


def workload(trials: int, seed: int) -> list:
    """The throughput benchmark's mix (``eval_throughput.workload``), imported when asked so
    that a worker's start includes importing the evaluator."""
    from eval_throughput import workload as mix

    return mix(trials, seed)


def _share(trials: int, seed: int, part: int, parts: int, t_spawn: float) -> dict[str, Any]:
    """A worker: import, build its share of the workload, run it; times from its start."""
    t_start = time.time()
    from phast.eval.batch import run_batch

    specs = workload(trials, seed)[part::parts]
    t_ready = time.time()
    run = run_batch(specs)
    t_done = time.time()
    return {"start_s": t_ready - t_spawn, "run_s": t_done - t_ready, "trials": len(specs),
            "ticks": sum(r["time_s"] for r in run.rows) * RATE_HZ,
            "batch": run.batch_count, "import_s": t_ready - t_start,
            "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def measure(trials: int, seed: int, workers: int) -> dict[str, Any]:
    t0 = time.time()
    if workers == 1:
        shares = [_share(trials, seed, 0, 1, t0)]
    else:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            futures = [pool.submit(_share, trials, seed, k, workers, t0) for k in range(workers)]
            shares = [f.result() for f in futures]
    wall = time.time() - t0
    count = sum(s["trials"] for s in shares)
    ticks = sum(s["ticks"] for s in shares)
    run = max(s["run_s"] for s in shares)
    return {
        "workers": workers,
        "trials": count,
        "batch_trials": sum(s["batch"] for s in shares),
        "wall_s": round(wall, 3),
        "worker_start_s": round(max(s["start_s"] for s in shares), 3),
        "trials_per_min": round(60.0 * count / wall, 1),
        "full_trials_per_min": round(60.0 * ticks / FULL_TRIAL_TICKS / wall, 1),
        "steady_full_trials_per_min": round(60.0 * ticks / FULL_TRIAL_TICKS / run, 1),
        "mean_trial_s": round(ticks / RATE_HZ / count, 2),
        "peak_rss_mb": round(max(s["rss_mb"] for s in shares), 1),
    }


_RSS_CHILD = """
import json, resource, sys, time
from phast.eval.batch import run_batch
sys.path.insert(0, {bench!r})
from batch_throughput import workload
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
specs = workload({per_cell}, 1)[:{trials}]
t0 = time.time()
run = run_batch(specs)
print(json.dumps({{"trials": len(specs), "batch_trials": run.batch_count,
                   "wall_s": round(time.time() - t0, 2), "after_import_mb": round(base, 1),
                   "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                                        / 1024.0, 1)}}))
"""


def rss(trials: int) -> dict[str, Any]:
    per_cell = -(-trials // 20)
    code = _RSS_CHILD.format(bench=str(Path(__file__).parent), per_cell=per_cell, trials=trials)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=100,
                   help="trial indices per controller × operator (default 100: 2,000 trials)")
    p.add_argument("--workers", default="1,2", help="process counts to measure (default 1,2)")
    p.add_argument("--rss-trials", type=int, default=10_000,
                   help="trials of the memory run (0: skip it)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    try:
        counts = [int(w) for w in args.workers.split(",") if w]
    except ValueError:
        p.error(f"--workers: {args.workers!r} is not a list of numbers")
    if args.trials < 1 or not counts or min(counts) < 1 or args.rss_trials < 0:
        p.error("--trials and every worker count must be at least 1")
    from phast.eval.batch import run_batch

    run_batch(workload(1, args.seed)[:4])  # compile (or load) the kernels once
    load0 = os.getloadavg()[0]
    results = {str(w): measure(args.trials, args.seed, w) for w in counts}
    out: dict[str, Any] = {"cpu_count": os.cpu_count(), "rate_hz": RATE_HZ,
                           "workers": results}
    if args.rss_trials:
        out["rss"] = rss(args.rss_trials)
    out["load"] = [round(load0, 2), round(os.getloadavg()[0], 2)]
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"batch engine, pour/pour_paper/direct/sct × all presets, {os.cpu_count()} cores, "
          f"load {out['load'][0]} → {out['load'][1]}")
    print(f"{'workers':>7} {'trials':>7} {'wall s':>7} {'start s':>8} {'trials/min':>11} "
          f"{'full/min':>9} {'steady full/min':>16} {'RSS MB':>7}")
    for r in results.values():
        print(f"{r['workers']:>7} {r['trials']:>7} {r['wall_s']:>7.2f} {r['worker_start_s']:>8.2f} "
              f"{r['trials_per_min']:>11.0f} {r['full_trials_per_min']:>9.0f} "
              f"{r['steady_full_trials_per_min']:>16.0f} {r['peak_rss_mb']:>7.0f}")
    if "rss" in out:
        m = out["rss"]
        print(f"{m['trials']} trials in one process: peak RSS {m['peak_rss_mb']:.0f} MB "
              f"({m['after_import_mb']:.0f} MB after importing), {m['wall_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
