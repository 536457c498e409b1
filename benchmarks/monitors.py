"""What the recorder and the live monitors cost per tick (docs/design.md §14).

    python benchmarks/monitors.py             # a table
    python benchmarks/monitors.py --json      # one JSON object per case

Each case times one observer's ``on_tick`` (and, for the recorder, the messages it builds and
writes) over a full-length trial in the kinematic world and a shorter one in MuJoCo, where the
recorder also writes every body's frame and the joint states. ``groot2`` is the Groot2
observer with no client connected (the server thread idles) and with a client polling the
status at 50 Hz. Figures are microseconds per tick (median and p99 over the trial's ticks).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from phast.baselines import load_controller
from phast.runtime import TrialConfig, run_trial
from phast.runtime.observer import Observer, RunningTrial

ROOT = Path(__file__).resolve().parents[1]


class Timed(Observer):
    """Times another observer's ``on_tick``."""

    def __init__(self, inner: Observer) -> None:
        self.inner = inner
        self.ns: list[int] = []

    def on_start(self, trial: RunningTrial) -> None:
        self.inner.on_start(trial)

    def on_tick(self, trial: RunningTrial) -> None:
        t0 = time.perf_counter_ns()
        self.inner.on_tick(trial)
        self.ns.append(time.perf_counter_ns() - t0)

    def on_event(self, trial: RunningTrial, kind: str, data: dict[str, Any]) -> None:
        self.inner.on_event(trial, kind, data)

    def on_end(self, trial: RunningTrial, result: Any) -> None:
        self.inner.on_end(trial, result)

    def close(self) -> None:
        self.inner.close()


def _poller(port: int, stop: threading.Event) -> None:
    from btview.client import Groot2Client

    client = Groot2Client(port=port, timeout_ms=1000)
    try:
        while not stop.is_set():
            client.poll()
            time.sleep(0.02)
    finally:
        client.close()


def case(name: str, sim: str, duration_s: float, tmp: Path) -> dict[str, Any]:
    from phast.interop.groot2.observer import Groot2Observer
    from phast.observers.recorder import Recorder

    stop = threading.Event()
    poller = None
    if name == "recorder":
        inner: Observer = Recorder(tmp / f"{sim}.mcap")
    else:
        g = Groot2Observer(0)
        inner = g
        if name == "groot2+client":
            poller = threading.Thread(target=_poller, args=(g.port, stop), daemon=True)
    timed = Timed(inner)
    config = TrialConfig(load_controller(ROOT / "activities" / "pour.xml"), operator="joystick",
                         sim=sim, duration_s=duration_s, time_ticks=False)
    if poller is not None:
        poller.start()
    try:
        run_trial(config, observers=[timed])
    finally:
        stop.set()
        if poller is not None:
            poller.join()
    us = sorted(v / 1000 for v in timed.ns)
    return {"observer": name, "sim": sim, "ticks": len(us),
            "us_median": round(statistics.median(us), 1),
            "us_p99": round(us[min(len(us) - 1, int(0.99 * len(us)))], 1)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="one JSON object per case")
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, sim, duration in (("recorder", "kinematic", 20.0), ("recorder", "mujoco", 5.0),
                                    ("groot2", "kinematic", 20.0),
                                    ("groot2+client", "kinematic", 20.0)):
            rows.append(case(name, sim, duration, Path(tmp)))
    for row in rows:
        if args.json:
            print(json.dumps(row))
        else:
            print(f"{row['observer']:14s} {row['sim']:9s} {row['ticks']:5d} ticks: "
                  f"{row['us_median']:7.1f} µs median, {row['us_p99']:7.1f} µs p99 per tick")
    return 0


if __name__ == "__main__":
    sys.exit(main())
