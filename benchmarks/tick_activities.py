"""Cost of one tick of the activities beyond pouring, on a fixed world state.

    python benchmarks/tick_activities.py          # a table
    python benchmarks/tick_activities.py --json   # {"TREE": {"median_us", "p99_us", "ticks"}}

Each tree is compiled against its scene's start (``activities/NAME.toml``) and ticked with the
same input; the world does not move, so every tick does the same work: ``serve`` follows its
path and keeps clear of two obstacles (``FollowPath``, ``HoldUpright``, two ``KeepOut``, a
``PathProgress``), ``pour_choice`` updates its goal inference and keeps clear of three cups.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from phast.formats.btcpp import load_tree
from phast.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
TREES = ("serve", "pour_choice")


def measure(name: str, ticks: int) -> dict[str, float]:
    scene = load_scene(ROOT / "activities" / f"{name}.toml")
    tree = load_tree(ROOT / "activities" / f"{name}.xml").tree
    assert tree is not None
    compiled = tree.compile(scene.build_world())
    u = (0.3, -0.5, 0.1)
    for _ in range(200):
        compiled.tick(u, 0.01)
    perf = time.perf_counter_ns
    times = []
    for _ in range(ticks):
        t0 = perf()
        compiled.tick(u, 0.01)
        times.append(perf() - t0)
    times.sort()
    return {"median_us": round(times[len(times) // 2] / 1000, 3),
            "p99_us": round(times[int(0.99 * len(times))] / 1000, 3), "ticks": ticks}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ticks", type=int, default=5000)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = {name: measure(name, args.ticks) for name in TREES}
    if args.json:
        print(json.dumps(results))
        return
    for name, r in results.items():
        print(f"{name:12s} median {r['median_us']:7.2f} µs  p99 {r['p99_us']:7.2f} µs")


if __name__ == "__main__":
    main()
