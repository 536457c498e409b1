"""Tick time of PHAST against py_trees and BehaviorTree.CPP (behaviortreepy), docs/design.md §9.

    python benchmarks/tick.py                 # a table
    python benchmarks/tick.py --json          # one JSON object: {"IMPL:TREE": {...}, ...}
    python benchmarks/tick.py --impl phast --tree pour --ticks 50000

Trees (identical in every engine, with the same leaf callables):

``bare``
    A Fallback of three Sequences of two Conditions and one Action each, trivial leaves; the
    first two Sequences fail on their second Condition, the third succeeds.
``pour``
    ``activities/pour_paper.xml`` with the palette's leaves on a fixed world state: the bottle
    0.15 m from the cup and tilted 45° towards it, the input pushing towards the cup. The
    phase ``translate`` fails on its second Condition and ``rotate_base`` runs its RotateAbout.

Each tick is timed on its own with ``time.perf_counter_ns`` after a warm-up; the median and
the 99th percentile are reported in microseconds.
"""

from __future__ import annotations

import argparse
import json
import sys

from _common import CASES, ENGINES, IMPLS, TREES, Case, summarize, time_ticks
from phast.bt.status import Status

TARGETS = {"phast:bare": (2.5, None), "phast:pour": (15.0, 40.0)}
DEFAULT_TICKS = 20000
DEFAULT_PY_TREES_TICKS = 5000


def _names(text: str, allowed: tuple[str, ...], what: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown {what} {', '.join(bad) or '(none)'}; choose from {', '.join(allowed)}"
        )
    return names


def check_case(case: Case) -> None:
    """The engines agree on the composed pose, and the pour state is the one described."""
    poses = {impl: ENGINES[impl](case)[1]() for impl in IMPLS}
    reference = poses["phast"]
    for impl, pose in poses.items():
        if pose != reference:
            raise SystemExit(f"{impl} composed {pose} on {case.name}, phast {reference}")
    if case.name == "pour":
        tree = case.phast()
        t = tree.tick(case.u, case.dt)
        status = {n.name: s for n, s in zip(tree.nodes, t.statuses, strict=True)}
        ok = (tree.phase_name(t.active) == "rotate_base"
              and status["near_cup"] == Status.SUCCESS
              and status["not_too_close"] == Status.FAILURE
              and status["rotate_about_base"] == Status.SUCCESS
              and t.pose != case.world.pose_of("bottle"))
        if not ok:
            raise SystemExit("the pour benchmark state no longer activates rotate_base as described")


def run(impls: list[str], trees: list[str], ticks: int, py_trees_ticks: int,
        warmup: int | None) -> dict[str, dict[str, float | int]]:
    results = {}
    for tree in trees:
        case = CASES[tree]()
        check_case(case)
        for impl in impls:
            n = py_trees_ticks if impl == "py_trees" else ticks
            tick, _ = ENGINES[impl](case)
            w = warmup if warmup is not None else max(100, n // 10)
            results[f"{impl}:{tree}"] = summarize(time_ticks(tick, n, w))
    return results


def table(results: dict[str, dict[str, float | int]]) -> str:
    lines = [f"{'impl':<16}{'tree':<7}{'median µs':>11}{'p99 µs':>10}{'ticks':>8}  target"]
    for key, r in results.items():
        impl, tree = key.split(":")
        target = ""
        if key in TARGETS:
            med, p99 = TARGETS[key]
            ok = r["median_us"] <= med and (p99 is None or r["p99_us"] <= p99)
            target = f"median ≤ {med:g}" + (f", p99 ≤ {p99:g}" if p99 else "")
            target += "  ok" if ok else "  MISSED"
        lines.append(f"{impl:<16}{tree:<7}{r['median_us']:>11.2f}{r['p99_us']:>10.2f}"
                     f"{r['ticks']:>8}  {target}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--impl", type=lambda s: _names(s, IMPLS, "impl"), default=list(IMPLS),
                        help=f"comma-separated engines (default: {','.join(IMPLS)})")
    parser.add_argument("--tree", type=lambda s: _names(s, TREES, "tree"), default=list(TREES),
                        help=f"comma-separated trees (default: {','.join(TREES)})")
    parser.add_argument("--ticks", type=int, default=DEFAULT_TICKS,
                        help=f"timed ticks per engine and tree (default {DEFAULT_TICKS})")
    parser.add_argument("--py-trees-ticks", type=int, default=None,
                        help=f"timed ticks for py_trees (default: the smaller of --ticks and "
                             f"{DEFAULT_PY_TREES_TICKS}; it is ~100x slower)")
    parser.add_argument("--warmup", type=int, default=None,
                        help="untimed ticks before timing (default: a tenth of the ticks)")
    args = parser.parse_args(argv)
    if args.ticks < 1 or (args.py_trees_ticks is not None and args.py_trees_ticks < 1):
        parser.error("tick counts must be positive")
    py_trees_ticks = (args.py_trees_ticks if args.py_trees_ticks is not None
                      else min(args.ticks, DEFAULT_PY_TREES_TICKS))
    results = run(args.impl, args.tree, args.ticks, py_trees_ticks, args.warmup)
    if args.json:
        print(json.dumps(results))
    else:
        print(table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
