"""Randomised pouring scenes for the study (docs/design.md §16, ``phast eval --scenes random:N``).

:func:`random_pour_scene` draws scene number ``index`` of a sweep started with ``seed`` from
the distributions below; the draw depends on ``(seed, index)`` alone (its own
:class:`numpy.random.SeedSequence` stream), so every controller, operator and participant of a
sweep meets the same scenes, and ``random:N`` is a prefix of ``random:N+1``.

Every scene is a ``pour_choice`` scene (pour into the cup meant, among one to three) built
from the base scene's table, arm, safety, input and liquid settings (the base scene file's
tables, else the default scene's) and validated like a scene file
(:func:`~phast.scene.scene_from_dict`) and by the task (``check_scene``); a draw that breaks a
rule below is drawn again (rejection sampling, at most :data:`MAX_ATTEMPTS` times).

The distributions (world frame: x forward from the robot's base, y left, z up; metres):

- **cups**: 1, 2 or 3, equally likely, named ``cup_a``, ``cup_b``, ``cup_c``; each an open
  cylinder of radius U(0.03, 0.05) and height U(0.08, 0.12) standing on the table at x in
  U(0.40, 0.80), y in U(−0.40, 0.40), at least 0.15 m apart (centre to centre). The cup
  meant is one of them, drawn uniformly (the task setting ``meant_goal``; the controllers are
  not told which). The others are distractors.
- **start**: the bottle upright, its centre at a horizontal distance from the meant cup's
  axis drawn from three bands — U(0.10, 0.15) with probability 0.2 (inside the trees'
  inner shell, where they tip), U(0.15, 0.30) with probability 0.2 (inside the approach
  shell), U(0.30, 0.75) with probability 0.6 — in a uniformly drawn direction, at a height
  U(0.20, 0.30) m above the table; the end effector inside the safety workspace, the bottle
  at least 0.02 m clear of every cup and obstacle, and the meant cup at least 20° (seen from
  the start) from every other cup, so that the input can tell them apart at all.
- **fill**: U(300, 830) ml in the default 847-ml bottle (the bottle stays the base scene's).
- **obstacle**: with probability 0.5, when the start is at least 0.35 m from the meant cup,
  a box ``obstacle`` of footprint U(0.04, 0.08) × U(0.04, 0.08) m and height U(0.08, 0.16) m
  on the straight line from the start to the meant cup, at U(0.40, 0.60) of the way, at
  least 0.06 m clear of every cup.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from phast.collision import ClearanceQuery
from phast.scene import Scene, SceneError, scene_from_dict
from phast.tasks.base import TaskError
from phast.tasks.collisions import lowest_z_m

MAX_ATTEMPTS = 2000
"""Draws tried for one scene before the randomiser gives up."""
_STREAM = 0x5CE9E
CUP_NAMES = ("cup_a", "cup_b", "cup_c")
START_BANDS = ((0.2, 0.10, 0.15), (0.2, 0.15, 0.30), (0.6, 0.30, 0.75))
"""(probability, low, high) of the start distance bands (m)."""
FILL_ML = (300.0, 830.0)
CUP_RADIUS_M = (0.03, 0.05)
CUP_HEIGHT_M = (0.08, 0.12)
CUP_X_M = (0.40, 0.80)
CUP_Y_M = (-0.40, 0.40)
CUP_SEPARATION_M = 0.15
START_Z_M = (0.20, 0.30)
MIN_ANGLE_DEG = 20.0
START_CLEARANCE_M = 0.02
OBSTACLE_P = 0.5


def _base_tables(base: Scene) -> dict[str, Any]:
    """The base scene file's tables (the default scene's when it has no file)."""
    path = Path(base.source) if base.source else None
    if path is not None and path.is_file() and path.suffix == ".toml":
        text = path.read_text(encoding="utf-8")
    else:
        text = resources.files("phast.data").joinpath("default_scene.toml").read_text(
            encoding="utf-8")
    data = tomllib.loads(text)
    out: dict[str, Any] = {k: data[k] for k in ("table", "robot", "safety", "input", "liquid",
                                                "grasp") if k in data}
    bottle = dict(data.get("bottle", {}))
    if not bottle:
        raise TaskError(f"{base.source or base.name}: the randomiser needs a [bottle] table")
    out["bottle"] = bottle
    out["time_limit_s"] = data.get("time_limit_s", base.time_limit_s)
    out["target_ml"] = data.get("target_ml", base.task_settings.get("target_ml", 150.0))
    out["max_spill_fraction"] = data.get("max_spill_fraction", 0.05)
    return out


def scene_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of scene ``index`` of a sweep with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, _STREAM,
                                                         int(index)]))


def random_pour_scene(base: Scene, seed: int, index: int) -> Scene:
    """Scene ``index`` of a sweep with ``seed`` (see the module docstring); raises
    :class:`~phast.tasks.base.TaskError` if no valid scene is found."""
    rng = scene_rng(seed, index)
    tables = _base_tables(base)
    for _ in range(MAX_ATTEMPTS):
        scene = _draw(rng, tables, seed, index)
        if scene is not None:
            return scene
    raise TaskError(f"no valid random scene {index} (seed {seed}) in {MAX_ATTEMPTS} draws")


def _draw(rng: np.random.Generator, tables: dict[str, Any], seed: int, index: int) -> Scene | None:
    n = int(rng.integers(1, 4))
    cups: list[tuple[float, float, float, float]] = []  # x, y, radius, height
    for _ in range(n):
        x, y = rng.uniform(*CUP_X_M), rng.uniform(*CUP_Y_M)
        r, h = rng.uniform(*CUP_RADIUS_M), rng.uniform(*CUP_HEIGHT_M)
        if any(math.hypot(x - c[0], y - c[1]) < CUP_SEPARATION_M for c in cups):
            return None
        cups.append((x, y, r, h))
    meant = int(rng.integers(0, n))
    u = rng.uniform()
    acc = 0.0
    lo, hi = START_BANDS[-1][1:]
    for p, a, b in START_BANDS:
        acc += p
        if u < acc:
            lo, hi = a, b
            break
    dist = rng.uniform(lo, hi)
    heading = rng.uniform(-math.pi, math.pi)
    gx, gy = cups[meant][0], cups[meant][1]
    sx, sy = gx + dist * math.cos(heading), gy + dist * math.sin(heading)
    sz = tables["table"].get("top_z_m", 0.0) + rng.uniform(*START_Z_M)
    fill = rng.uniform(*FILL_ML)
    for k, c in enumerate(cups):
        if k == meant:
            continue
        a1 = math.atan2(gy - sy, gx - sx)
        a2 = math.atan2(c[1] - sy, c[0] - sx)
        sep = abs((a1 - a2 + math.pi) % (2.0 * math.pi) - math.pi)
        if math.degrees(sep) < MIN_ANGLE_DEG:
            return None
    obstacle: tuple[float, float, float, float, float] | None = None
    want_obstacle = rng.uniform() < OBSTACLE_P
    size = (rng.uniform(0.04, 0.08), rng.uniform(0.04, 0.08), rng.uniform(0.08, 0.16))
    along = rng.uniform(0.40, 0.60)
    if want_obstacle and dist >= 0.35:
        ox, oy = sx + along * (gx - sx), sy + along * (gy - sy)
        if any(math.hypot(ox - c[0], oy - c[1]) - c[2] - 0.5 * math.hypot(size[0], size[1])
               < 0.06 for c in cups):
            return None
        obstacle = (ox, oy, *size)
    data: dict[str, Any] = {k: v for k, v in tables.items()}
    data.update({
        "name": f"random scene {index} (seed {seed})",
        "task": "pour_choice",
        "goals": list(CUP_NAMES[:n]),
    })
    data["bottle"] = {**tables["bottle"], "position_m": [sx, sy, sz], "fill_ml": fill}
    objects: dict[str, Any] = {}
    for name, c in zip(CUP_NAMES, cups, strict=False):
        objects[name] = {"shape": "cylinder", "open": True, "radius_m": c[2], "height_m": c[3],
                         "position_m": [c[0], c[1]]}
    if obstacle is not None:
        heading_deg = math.degrees(math.atan2(gy - sy, gx - sx))
        objects["obstacle"] = {"shape": "box", "size_m": list(obstacle[2:]),
                               "position_m": [obstacle[0], obstacle[1]],
                               "rpy_deg": [0.0, 0.0, heading_deg]}
    data["objects"] = objects
    try:
        scene = scene_from_dict(data, source=f"random:{index}")
    except SceneError:
        return None
    scene = dataclasses.replace(scene, task_settings={**scene.task_settings,
                                                      "meant_goal": float(meant)})
    from phast.tasks.registry import task_class  # the task's own validation (pour_choice)

    try:
        task_class(scene)
    except TaskError:
        return None
    if not _clear_at_start(scene):
        return None
    return scene


def _clear_at_start(scene: Scene) -> bool:
    """The bottle starts clear of the table, every cup and the obstacle."""
    assert scene.grasped is not None
    bottle = scene.object(scene.grasped)
    shape = bottle.cylinder()
    if lowest_z_m(bottle.pose, shape) - scene.table.top_z_m < START_CLEARANCE_M:
        return False
    for o in scene.obstacles():
        if o.shape is None:
            continue
        if ClearanceQuery(shape, o.shape)(bottle.pose, o.pose) < START_CLEARANCE_M:
            return False
    return True


def scene_summary(scene: Scene) -> dict[str, Any]:
    """What a random scene is, in numbers (the columns the study's figures group by)."""
    goals = scene.goals or ("cup",)
    meant = goals[int(scene.task_settings.get("meant_goal", 0))]
    assert scene.grasped is not None
    b = scene.object(scene.grasped)
    cup = scene.object(meant).pose.position
    start = b.pose.position
    return {"goals": len(goals), "meant": meant,
            "start_distance_m": round(math.hypot(start[0] - cup[0], start[1] - cup[1]), 4),
            "fill_ml": round(b.contents_ml, 1), "obstacle": int(scene.has("obstacle"))}
