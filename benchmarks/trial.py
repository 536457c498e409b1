"""Wall time of a 60-second closed-loop trial at 100 Hz in the kinematic world (no recording).

    python benchmarks/trial.py                # a table
    python benchmarks/trial.py --json         # one JSON object per case
    python benchmarks/trial.py --repeats 20 --rate 500

Every case runs the full duration: the scene's target is set out of reach, so the trial ends
at its time limit (60 s of simulated time, 6000 ticks at 100 Hz) whatever the controller does.
Cases cover the corrected tree with a quiet and a noisy operator, the paper's tree (no phase
active most of the time) and the direct baseline. Target: ≤ 0.3 s per trial.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

from phast.baselines import load_controller
from phast.runtime import TrialConfig, run_trial
from phast.scene import load_scene

LONG_TARGET_ML = 500.0
"""A target near the most the default cup holds (503 ml; a scene asking for more is refused),
so that the trial runs long: per-tick costs are measured over thousands of ticks."""

ROOT = Path(__file__).resolve().parents[1]
CASES = [
    ("pour", "ideal"),
    ("pour", "bci"),
    ("pour_paper", "joystick"),
    ("direct", "joystick"),
]
TARGET_S = 0.3


def controller(name: str):
    return load_controller(name if name == "direct" else ROOT / "activities" / f"{name}.xml")


def measure(tree: str, operator: str, repeats: int, rate: float, duration: float) -> dict:
    scene = load_scene()
    scene = dataclasses.replace(scene, task_settings={**scene.task_settings,
                                                              "target_ml": LONG_TARGET_ML},
                                time_limit_s=duration)
    ctrl = controller(tree)
    run_trial(TrialConfig(ctrl, scene, operator, seed=0, rate_hz=rate, duration_s=1.0))  # warm
    walls, ticks = [], 0
    for seed in range(repeats):
        config = TrialConfig(ctrl, scene, operator, seed=seed, rate_hz=rate, time_ticks=False)
        t0 = time.perf_counter()
        result = run_trial(config)
        walls.append(time.perf_counter() - t0)
        ticks = result.ticks
    median = statistics.median(walls)
    return {
        "tree": tree, "operator": operator, "rate_hz": rate, "duration_s": duration,
        "ticks": ticks, "repeats": repeats,
        "wall_s_median": round(median, 4), "wall_s_min": round(min(walls), 4),
        "wall_s_max": round(max(walls), 4),
        "us_per_tick": round(median / ticks * 1e6, 2),
        "realtime_factor": round(duration / median, 1),
        "target_s": TARGET_S, "meets_target": median <= TARGET_S,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = [measure(t, o, args.repeats, args.rate, args.duration) for t, o in CASES]
    if args.json:
        print(json.dumps({f"{r['tree']}:{r['operator']}": r for r in rows}, indent=2))
        return 0
    print(f"{'case':24s} {'ticks':>6s} {'median s':>9s} {'min s':>7s} {'max s':>7s} "
          f"{'µs/tick':>8s} {'× real time':>11s}")
    for r in rows:
        print(f"{r['tree'] + ':' + r['operator']:24s} {r['ticks']:6d} {r['wall_s_median']:9.3f} "
              f"{r['wall_s_min']:7.3f} {r['wall_s_max']:7.3f} {r['us_per_tick']:8.1f} "
              f"{r['realtime_factor']:11.0f}")
    print(f"target: ≤ {TARGET_S} s per 60-s trial at 100 Hz")
    return 0


if __name__ == "__main__":
    sys.exit(main())
