"""Latency of the ROS 2 bridge: an end-effector target published → received by another node.

    python benchmarks/ros2_latency.py              # a table
    python benchmarks/ros2_latency.py --json
    python benchmarks/ros2_latency.py --rates 100,500,1000 --duration 5 --mode client

A Zenoh router runs on 127.0.0.1 (in this process); a second process runs a node subscribed to
``/phast/ee_target`` (``geometry_msgs/msg/PoseStamped``), as the arm's driver or
``phast sim-node`` would. This process publishes targets at each rate for ``--duration``
seconds on absolute deadlines. Each target's header stamp is taken just before it is encoded;
the receiver takes the time when its callback has the decoded, checked value. Both clocks are
this machine's ``time.time_ns()``. Reported per rate: median, 99th percentile and maximum in
microseconds, and how many of the published targets arrived. ``--mode peer`` (the default,
rmw_zenoh's) sends over the direct peer-to-peer link; ``--mode client`` through the router.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import threading
import time

from phast.geometry import Pose
from phast.interop.ros2 import (
    POSE_STAMPED,
    Received,
    Ros2Node,
    StampedPose,
    ZenohRouter,
    free_loopback_endpoint,
)

TOPIC = "/phast/ee_target"


def receiver(endpoint: str, mode: str) -> int:
    """The other node: prints ``ready``, then one latency (ns) per line until stdin closes."""
    lock = threading.Lock()
    lines: list[str] = []

    def on_target(r: Received[StampedPose]) -> None:
        latency = time.time_ns() - r.value.stamp_ns
        with lock:
            lines.append(str(latency))

    with Ros2Node("latency_probe", endpoint=endpoint, mode=mode) as node:
        node.require_router(10.0)
        node.subscription(TOPIC, POSE_STAMPED, on_target)
        print("ready", flush=True)
        sys.stdin.read()  # until the publisher is done
        time.sleep(0.2)
        with lock:
            print("\n".join(lines), flush=True)
    return 0


def _percentile(sorted_values: list[float], q: float) -> float:
    return sorted_values[max(0, math.ceil(q * len(sorted_values)) - 1)]


def measure(node: Ros2Node, endpoint: str, mode: str, rate_hz: float, duration_s: float) -> dict:
    probe = subprocess.Popen([sys.executable, __file__, "--receiver", endpoint, "--mode", mode],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert probe.stdout is not None and probe.stdin is not None
    if probe.stdout.readline().strip() != "ready":
        raise RuntimeError("the receiving node did not start")
    pub = node.publisher(TOPIC, POSE_STAMPED)
    time.sleep(0.5)  # discovery: the receiver's subscription reaches this session
    period_s = 1.0 / rate_hz
    count = int(rate_hz * duration_s)
    start = time.perf_counter()
    for k in range(count):
        deadline = start + k * period_s
        delay = deadline - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        x = 0.4 + 0.1 * math.sin(k * period_s)
        pub.publish(StampedPose("world", time.time_ns(), Pose((x, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0))))
    out, _ = probe.communicate(timeout=30)
    pub.close()
    latencies_us = sorted(int(v) / 1000.0 for v in out.split())
    if not latencies_us:
        raise RuntimeError("no target arrived")
    return {
        "rate_hz": rate_hz, "mode": mode, "published": count, "received": len(latencies_us),
        "latency_us": {"median": round(_percentile(latencies_us, 0.5), 1),
                       "p99": round(_percentile(latencies_us, 0.99), 1),
                       "max": round(latencies_us[-1], 1)},
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rates", default="100,500")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--mode", choices=("peer", "client"), default="peer")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--receiver", metavar="ENDPOINT", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.receiver:
        return receiver(args.receiver, args.mode)
    endpoint = free_loopback_endpoint()
    with ZenohRouter([endpoint]), Ros2Node("phast_latency", endpoint=endpoint, mode=args.mode) as node:
        node.require_router(10.0)
        rows = [measure(node, endpoint, args.mode, float(r), args.duration) for r in args.rates.split(",")]
    if args.json:
        print(json.dumps({f"{r['rate_hz']:g}Hz": r for r in rows}, indent=2))
        return 0
    print(f"{'rate':>7s} {'mode':>6s} {'sent':>6s} {'got':>6s} {'median µs':>10s} {'p99 µs':>8s} "
          f"{'max µs':>8s}")
    for r in rows:
        lat = r["latency_us"]
        print(f"{r['rate_hz']:6g}Hz {r['mode']:>6s} {r['published']:6d} {r['received']:6d} "
              f"{lat['median']:10.1f} {lat['p99']:8.1f} {lat['max']:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
