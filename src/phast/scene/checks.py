"""Whether a scene can be set up at all: where its objects stand, what they start inside.

A scene file whose every value is in range may still describe a scene no trial can start from
(docs/robustness.md, "Files and input"): a table top above the bottle, a bottle starting inside
the cup, a cup off the table or outside the workspace, a path the end effector cannot follow.
:func:`geometry_problems` names each such problem with the table and the key to change; the
scene file reports them with its other problems (:func:`phast.scene.file.scene_from_dict`).

The rules, with ``EPS_M`` (1 mm) of slack for rounding:

- an object other than the held one stands on the table: its origin lies over the table top
  and its lowest point is not below it;
- the held object starts above the table top (if it is over the table), clear of every other
  object (their boxes overlap only if their shapes do: checked exactly for upright
  cylinders, spheres and boxes, conservatively for tilted ones), and not directly above another
  object;
- the objects a task works with — the goals and pouring's ``[cup]`` — lie inside the
  workspace box in x and y (the end effector must reach over them);
- every waypoint of a path, held as the object is held at the start, puts the end effector
  inside the workspace box.

Bounding boxes are axis-aligned in the world frame, in metres.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from phast.geometry import Pose, Vec3, pose_compose, pose_inverse, quat_rotate
from phast.paths import PathCurve
from phast.scene.model import Cuboid, Cylinder, SafetyLimits, SceneObject, Sphere, Table

EPS_M = 1e-3
"""Slack for rounding in every comparison (m)."""

WorldBox = tuple[Vec3, Vec3]
"""An axis-aligned box: its lowest and highest corner (m, world frame)."""


def world_box(obj: SceneObject) -> WorldBox:
    """The axis-aligned box holding ``obj``'s shape at its start pose."""
    shape = obj.shape
    if shape is None:
        lo = hi = (0.0, 0.0, 0.0)
    elif isinstance(shape, Sphere):
        r = shape.radius_m
        lo, hi = (-r, -r, -r), (r, r, r)
    elif isinstance(shape, Cuboid):
        hx, hy, hz = (0.5 * s for s in shape.size_m)
        lo, hi = (-hx, -hy, -hz), (hx, hy, hz)
    else:
        r = shape.radius_m
        lo, hi = (-r, -r, shape.bottom_z_m), (r, r, shape.top_z_m)
    corners = [quat_rotate(obj.pose.quat, (x, y, z))
               for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    p = obj.pose.position
    low = tuple(p[k] + min(c[k] for c in corners) for k in range(3))
    high = tuple(p[k] + max(c[k] for c in corners) for k in range(3))
    return low, high  # type: ignore[return-value]


def _upright(obj: SceneObject) -> bool:
    up = quat_rotate(obj.pose.quat, (0.0, 0.0, 1.0))
    return up[2] > 1.0 - 1e-9


def _overlap(a: WorldBox, b: WorldBox) -> bool:
    return all(a[0][k] < b[1][k] - EPS_M and b[0][k] < a[1][k] - EPS_M for k in range(3))


def _footprint_radius(obj: SceneObject) -> float | None:
    """The radius of an upright round shape's footprint, ``None`` for others."""
    if isinstance(obj.shape, (Cylinder, Sphere)) and _upright(obj):
        return obj.shape.radius_m
    return None


def intersects(a: SceneObject, b: SceneObject) -> bool:
    """Whether the shapes of ``a`` and ``b`` overlap at their start poses (exact for upright
    round shapes against each other, by the boxes otherwise: a box may hold air)."""
    box_a, box_b = world_box(a), world_box(b)
    if not _overlap(box_a, box_b):
        return False
    ra, rb = _footprint_radius(a), _footprint_radius(b)
    if ra is not None and rb is not None:
        if isinstance(a.shape, Sphere) and isinstance(b.shape, Sphere):
            return math.dist(a.pose.position, b.pose.position) < ra + rb - EPS_M
        d = math.dist(a.pose.position[:2], b.pose.position[:2])
        return d < ra + rb - EPS_M
    return True


def _over(box: WorldBox, other: WorldBox) -> bool:
    """Whether ``box`` lies above ``other`` with overlapping footprints."""
    apart_xy = any(box[0][k] >= other[1][k] - EPS_M or other[0][k] >= box[1][k] - EPS_M
                   for k in (0, 1))
    return not apart_xy and box[0][2] >= other[1][2] - EPS_M


def _over_table(xy: Sequence[float], table: Table) -> bool:
    return all(abs(xy[k] - table.center_m[k]) <= 0.5 * table.size_m[k] + EPS_M for k in (0, 1))


def geometry_problems(objects: Sequence[SceneObject], where: Mapping[str, str], table: Table,
                      grasped: str, offset: Pose, safety: SafetyLimits,
                      paths: Sequence[PathCurve], targets: Sequence[str]) -> list[str]:
    """Every reason the scene cannot be set up, each naming the table and key (``where``:
    object name → its table, e.g. ``"[cup]"`` or ``"[objects.vase]"``)."""
    problems: list[str] = []
    top = table.top_z_m
    by_name = {o.name: o for o in objects}
    held = by_name[grasped]
    boxes = {o.name: world_box(o) for o in objects}
    lo, hi = safety.workspace_min_m, safety.workspace_max_m
    for obj in objects:
        box = boxes[obj.name]
        key = f"{where.get(obj.name, obj.name)} position_m"
        xy = obj.pose.position[:2]
        if obj.name != grasped and not _over_table(xy, table):
            problems.append(f"{key}: {obj.name!r} at ({xy[0]:.3f}, {xy[1]:.3f}) m is off the "
                            f"table (its top spans x {_span(table, 0)}, y {_span(table, 1)})")
            continue
        if box[0][2] < top - EPS_M and _over_table(xy, table):
            problems.append(f"{key}: the bottom of {obj.name!r} is at z = {box[0][2]:.3f} m, "
                            f"below the table top ([table] top_z_m = {top:g})")
    for obj in objects:
        if obj.name == grasped:
            continue
        if intersects(held, obj):
            problems.append(f"{where.get(grasped, grasped)} position_m: {grasped!r} starts "
                            f"inside {obj.name!r} (their shapes overlap); start it clear of it")
        elif _over(boxes[grasped], boxes[obj.name]):
            problems.append(f"{where.get(grasped, grasped)} position_m: {grasped!r} starts "
                            f"directly above {obj.name!r}; start it beside it")
    for name in targets:
        target = by_name.get(name)
        if target is None:
            continue
        x, y = target.pose.position[:2]
        if not (lo[0] - EPS_M <= x <= hi[0] + EPS_M and lo[1] - EPS_M <= y <= hi[1] + EPS_M):
            problems.append(f"{where.get(name, name)} position_m: {name!r} at ({x:.3f}, {y:.3f}) m "
                            "is outside the [safety] workspace box in x and y, so the arm "
                            "cannot reach over it")
    to_ee = pose_inverse(offset)
    for path in paths:
        for k, wp in enumerate(path.waypoints):
            ee = pose_compose(Pose(tuple(wp), held.pose.quat), to_ee).position  # type: ignore[arg-type]
            if not all(a - EPS_M <= v <= b + EPS_M for a, v, b in zip(lo, ee, hi, strict=True)):
                problems.append(f"[paths.{path.name}] waypoints_m[{k}]: holding {grasped!r} "
                                f"there puts the end effector at ({ee[0]:.3f}, {ee[1]:.3f}, "
                                f"{ee[2]:.3f}) m, outside the [safety] workspace box")
                break
    return problems


def _span(table: Table, k: int) -> str:
    c, h = table.center_m[k], 0.5 * table.size_m[k]
    return f"{c - h:.3f} to {c + h:.3f}"
