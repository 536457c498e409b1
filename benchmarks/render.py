"""Cost of one offscreen-rendered frame of the MuJoCo scene (640x480 by default).

    python benchmarks/render.py                      # a table
    python benchmarks/render.py --json
    python benchmarks/render.py --backend osmesa --frames 20 --save /tmp/frames

Renders the default scene at its start state with the default camera (arm, table, cup, bottle)
through :class:`phast.sim.render.SceneRenderer`. Reported: the first frame (OpenGL context and
MjrContext creation included) and the median / 95th percentile of the following frames, with
shadows and reflections off (the default) and on. ``--save DIR`` writes the frames as PNG; the
PNG encoding is timed separately. On a machine without GPU, EGL renders through Mesa's llvmpipe
software rasterizer.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from phast.images import write_png
from phast.scene import load_scene
from phast.sim import render
from phast.sim.mujoco_robot import MujocoRobot


def measure(robot: MujocoRobot, width: int, height: int, frames: int, backend: str | None,
            shadows: bool, save: Path | None) -> dict[str, float]:
    clock = time.perf_counter
    t0 = clock()
    r = render.SceneRenderer(robot.model, width, height, backend=backend, shadows=shadows,
                             reflections=shadows)
    first = r.render(robot.data)
    t_first = clock() - t0
    laps = []
    imgs = [first]
    for _ in range(frames):
        t = clock()
        imgs.append(r.render(robot.data))
        laps.append(clock() - t)
    r.close()
    out = {"first_frame_ms": round(1e3 * t_first, 1),
           "median_ms": round(1e3 * float(np.median(laps)), 2),
           "p95_ms": round(1e3 * float(np.percentile(laps, 95)), 2),
           "frames": frames, "backend": r.backend}
    if save is not None:
        t = clock()
        write_png(imgs[-1], save / f"render_{width}x{height}{'_shadows' if shadows else ''}.png")
        out["png_ms"] = round(1e3 * (clock() - t), 1)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--backend", choices=render.BACKENDS, default=None,
                    help="OpenGL backend (default: MUJOCO_GL, else egl without a display)")
    ap.add_argument("--save", type=Path, default=None, help="write the frames as PNG here")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    robot = MujocoRobot()
    robot.connect(load_scene().build_world())
    results = {}
    for shadows in (False, True):
        key = f"{args.width}x{args.height}{'+shadows' if shadows else ''}"
        results[key] = measure(robot, args.width, args.height, args.frames, args.backend,
                               shadows, args.save)
    robot.close()
    if args.json:
        print(json.dumps(results))
    else:
        print(f"backend {results[next(iter(results))]['backend']}  "
              f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r})")
        for key, r in results.items():
            print(f"{key:<22} first {r['first_frame_ms']:>7.1f} ms   median {r['median_ms']:>7.2f} ms"
                  f"   p95 {r['p95_ms']:>7.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
