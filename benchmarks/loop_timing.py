"""Timing error of the real-time loop at 100 Hz and 500 Hz (absolute-deadline scheduling).

    python benchmarks/loop_timing.py              # a table
    python benchmarks/loop_timing.py --json
    python benchmarks/loop_timing.py --rates 100,250,500,1000 --duration 10

Each rate runs the corrected pouring tree in the kinematic world in real time for
``--duration`` seconds (the target set out of reach, so the loop runs to the end). Reported:
how late each tick started after its deadline (median, 99th percentile, maximum, in
microseconds), the number of missed deadlines (the previous tick's work overran) and the
compute time per tick. The deadlines are absolute (``t0 + k·dt``), so lateness never
accumulates: the last tick is as close to its deadline as the first.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from phast.baselines import load_controller
from phast.runtime import TrialConfig, run_trial
from phast.scene import load_scene

LONG_TARGET_ML = 500.0
"""A target near the most the default cup holds (503 ml; a scene asking for more is refused),
so that the trial runs long: per-tick costs are measured over thousands of ticks."""

ROOT = Path(__file__).resolve().parents[1]


def measure(rate: float, duration: float, operator: str) -> dict:
    scene = load_scene()
    scene = dataclasses.replace(scene, task_settings={**scene.task_settings,
                                                              "target_ml": LONG_TARGET_ML},
                                time_limit_s=duration)
    config = TrialConfig(load_controller(ROOT / "activities" / "pour.xml"), scene, operator,
                         rate_hz=rate, realtime=True)
    result = run_trial(config)
    return {
        "rate_hz": rate, "duration_s": duration, "ticks": result.ticks,
        "lateness_us": result.lateness_us, "missed_deadlines": result.missed_deadlines,
        "missed_fraction": round(result.missed_deadlines / result.ticks, 5),
        "tick_us": result.tick_us,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rates", default="100,500")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--operator", default="joystick")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = [measure(float(r), args.duration, args.operator) for r in args.rates.split(",")]
    if args.json:
        print(json.dumps({f"{r['rate_hz']:g}Hz": r for r in rows}, indent=2))
        return 0
    print(f"{'rate':>7s} {'ticks':>6s} {'late median µs':>15s} {'p99 µs':>8s} {'max µs':>8s} "
          f"{'missed':>7s} {'tick µs':>8s}")
    for r in rows:
        lat = r["lateness_us"]
        print(f"{r['rate_hz']:6g}Hz {r['ticks']:6d} {lat['median']:15.1f} {lat['p99']:8.1f} "
              f"{lat['max']:8.1f} {r['missed_deadlines']:7d} {r['tick_us']['median']:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
