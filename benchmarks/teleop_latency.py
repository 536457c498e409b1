"""Latency of teleoperation: from the device's sample to the command sent to the robot.

    python benchmarks/teleop_latency.py              # a table
    python benchmarks/teleop_latency.py --json
    python benchmarks/teleop_latency.py --rates 100,500,1000 --duration 20

A gamepad (SDL's virtual joystick, read through the same SDL calls as a USB gamepad) drives the
corrected pouring tree in the kinematic world through ``phast teleop``'s loop: real time on the
deadline clock, the input stage, the watchdog, the tree, the safety stage. A second thread moves
the stick at random moments (3 to 9 tick periods apart), as a hand would. Reported, in
microseconds (median, 99th percentile, maximum):

* ``sample_to_command_us``: from the moment the tick polls the device to the moment the command
  that sample produced is handed to the robot — what PHAST adds;
* ``event_to_command_us``: from the moment the stick moved to that command — the above plus
  the wait for the next tick (up to one period: the tick rate bounds it, not the code);

and the loop's missed deadlines and lateness. Target: ``sample_to_command_us`` p99 ≤ 2000 µs at
500 Hz on an idle machine.
"""

from __future__ import annotations

import argparse
import bisect
import dataclasses
import json
import math
import random
import sys
import threading
import time
from pathlib import Path

from phast.baselines import load_controller
from phast.devices import open_device
from phast.devices.source import DeviceSource
from phast.devices.virtual import VirtualGamepad
from phast.scene import load_scene
from phast.sim.kinematic import KinematicRobot
from phast.teleop import run_teleop

LONG_TARGET_ML = 500.0
"""A target near the most the default cup holds (503 ml; a scene asking for more is refused),
so that the trial runs long: per-tick costs are measured over thousands of ticks."""

ROOT = Path(__file__).resolve().parents[1]


class TimedSource(DeviceSource):
    """Notes when each tick polls the device, and what the stick read."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.read_ns: list[int] = []
        self.values: list[float] = []

    def read(self, t):
        self.read_ns.append(time.perf_counter_ns())
        out = super().read(t)
        self.values.append(out[0][1][0] if out and out[0][1] else math.nan)
        return out


class TimedRobot(KinematicRobot):
    """Notes when each command arrives."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.command_ns: list[int] = []

    def command(self, ee_pose):
        self.command_ns.append(time.perf_counter_ns())
        super().command(ee_pose)


def _q(values: list[float]) -> dict[str, float]:
    if not values:
        return {"median": math.nan, "p99": math.nan, "max": math.nan}
    s = sorted(values)
    return {"median": round(s[len(s) // 2], 1),
            "p99": round(s[min(len(s) - 1, math.ceil(0.99 * len(s)) - 1)], 1),
            "max": round(s[-1], 1)}


def measure(rate: float, duration: float, seed: int) -> dict:
    scene = load_scene()
    scene = dataclasses.replace(scene, task_settings={**scene.task_settings,
                                                              "target_ml": LONG_TARGET_ML},
                                time_limit_s=duration)
    controller = load_controller(ROOT / "activities" / "pour.xml")
    with VirtualGamepad() as pad:
        pad.set_axis("lefty", -0.3)
        source = TimedSource(open_device("gamepad"))
        robot = TimedRobot(scene.robot)
        events: list[int] = []
        done = threading.Event()
        rng = random.Random(seed)

        def hand() -> None:
            period = 1.0 / rate
            i = 0
            while not done.is_set():
                time.sleep(rng.uniform(3.0, 9.0) * period)
                i += 1
                # A new deflection each time, between a slow and a fast push forward.
                pad.set_axis("lefty", -(0.3 + 0.4 * ((i * 0.618034) % 1.0)))
                events.append(time.perf_counter_ns())

        thread = threading.Thread(target=hand, daemon=True)
        thread.start()
        try:
            session = run_teleop(controller, source, scene=scene, rate_hz=rate,
                                 duration_s=duration, live=False, robot=robot)
        finally:
            done.set()
            thread.join()
            source.close()
    result = session.result
    n = min(len(source.read_ns), len(robot.command_ns))
    sample = [(robot.command_ns[k] - source.read_ns[k]) / 1000.0 for k in range(n)]
    event = []
    for k in range(1, n):
        if source.values[k] != source.values[k - 1]:
            j = bisect.bisect_left(events, source.read_ns[k]) - 1  # the last move before the poll
            if j >= 0:
                event.append((robot.command_ns[k] - events[j]) / 1000.0)
    return {
        "rate_hz": rate, "ticks": result.ticks, "moves_seen": len(event),
        "sample_to_command_us": _q(sample), "event_to_command_us": _q(event),
        "missed_deadlines": result.missed_deadlines, "lateness_us": result.lateness_us,
        "tick_us": result.tick_us,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rates", default="100,500")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = [measure(float(r), args.duration, args.seed) for r in args.rates.split(",")]
    if args.json:
        print(json.dumps({f"{r['rate_hz']:g}Hz": r for r in rows}, indent=2))
        return 0
    print(f"{'rate':>7s} {'ticks':>6s} {'sample→command µs':>18s} {'p99':>7s} {'max':>7s} "
          f"{'event→command µs':>17s} {'p99':>7s} {'missed':>7s}")
    for r in rows:
        s, e = r["sample_to_command_us"], r["event_to_command_us"]
        print(f"{r['rate_hz']:6g}Hz {r['ticks']:6d} {s['median']:18.1f} {s['p99']:7.1f} "
              f"{s['max']:7.1f} {e['median']:17.1f} {e['p99']:7.1f} {r['missed_deadlines']:7d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
