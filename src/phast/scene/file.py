"""Scene files (TOML): the table, the cup, the bottle in the gripper, the task's limits.

A scene file describes a :class:`~phast.scene.model.Scene` (docs/design.md §7). Top level:
``name``, ``task`` (default ``"pour"``), ``time_limit_s``, and the pouring task's
``target_ml`` and ``max_spill_fraction``. Tables: ``[table]`` (the support surface),
``[cup]`` (an open cylinder standing on the table), ``[bottle]`` (the grasped cylinder with a
neck, holding ``fill_ml``), ``[grasp]`` (the bottle's pose in the end-effector frame), and —
all optional, with the defaults of :mod:`phast.scene.model` — the kinematic arm's limits
``[robot]`` (its sub-tables ``[robot.NAME]`` are the settings of the robot ``NAME``, e.g.
``[robot.ros2]``, kept as they are in ``Scene.robot_settings`` and checked by that robot when
it is used), the safety bounds on every command ``[safety]`` (speeds and the workspace box),
the input stage's deadband and watchdog ``[input]``, and the liquid's discharge coefficient
``[liquid]``.

The default scene ships with the package (``phast/data/default_scene.toml``). A scene file is
validated completely: unknown keys, wrong types and out-of-range values are reported together,
each naming the file and the key.

Object frames: the **cup**'s origin is the centre of its opening (rim plane), so
``Distance(bottle, cup)`` measures to where the liquid must go; its body z axis is up. The
**bottle**'s origin is its centre; keypoints ``base`` (bottom centre) and ``neck`` (top
centre, the opening) lie on its body z axis.
"""

from __future__ import annotations

import errno
import math
from importlib import resources
from pathlib import Path
from typing import Any

from phast.files import MIB, UserFileError, parse_toml, read_text
from phast.geometry import IDENTITY_QUAT, Pose, pose_compose, pose_inverse, quat_mul
from phast.geometry import quat_from_axis_angle as _qaa
from phast.paths import PathCurve, PathError
from phast.scene.checks import geometry_problems
from phast.scene.model import (
    Cuboid,
    Cylinder,
    InputSettings,
    RobotLimits,
    SafetyLimits,
    Scene,
    SceneObject,
    Shape,
    Sphere,
    Table,
)
from phast.world import EE


class SceneError(ValueError):
    """A scene file that cannot be used; the message lists every problem, with file and key."""


MAX_SCENE_BYTES = 1 * MIB
"""The largest scene file read."""


# --- loading -------------------------------------------------------------------------------

_SCHEMA: dict[str, dict[str, tuple[str, float | None, float | None]]] = {
    "": {"name": ("str", None, None), "task": ("str", None, None),
         "time_limit_s": ("num", 1.0, 3600.0),
         "target_ml": ("num", 1.0, 10000.0), "max_spill_fraction": ("num", 0.0, 1.0),
         "grasped": ("str", None, None), "goals": ("strs", None, None),
         "place_tolerance_m": ("num", 0.001, 1.0)},
    "table": {"center_m": ("vec2", -5.0, 5.0), "size_m": ("vec2", 0.05, 10.0),
              "top_z_m": ("num", -2.0, 2.0)},
    "cup": {"position_m": ("vec2", -5.0, 5.0), "radius_m": ("num", 0.01, 0.5),
            "height_m": ("num", 0.01, 0.5)},
    "bottle": {"position_m": ("vec3", -5.0, 5.0), "radius_m": ("num", 0.01, 0.3),
               "height_m": ("num", 0.03, 1.0), "neck_radius_m": ("num", 0.002, 0.3),
               "fill_ml": ("num", 0.0, 20000.0)},
    "grasp": {"offset_m": ("vec3", -1.0, 1.0), "rpy_deg": ("vec3", -360.0, 360.0)},
    "robot": {"max_speed_m_s": ("num", 0.01, 10.0), "max_accel_m_s2": ("num", 0.01, 100.0),
              "max_rate_deg_s": ("num", 1.0, 3600.0),
              "max_ang_accel_deg_s2": ("num", 1.0, 36000.0)},
    "safety": {"max_speed_m_s": ("num", 0.001, 10.0), "max_rate_deg_s": ("num", 0.1, 3600.0),
               "workspace_min_m": ("vec3", -10.0, 10.0), "workspace_max_m": ("vec3", -10.0, 10.0)},
    "input": {"deadband": ("num", 0.0, 0.5), "timeout_s": ("num", 0.001, 60.0)},
    "liquid": {"discharge_coefficient": ("num", 0.05, 1.0)},
}
_OPTIONAL_SECTIONS = {"grasp", "robot", "safety", "input", "liquid", "cup", "bottle"}
_OPTIONAL = {("grasp", "offset_m"), ("grasp", "rpy_deg"), ("", "name"), ("", "task"),
             ("", "max_spill_fraction"), ("", "target_ml"), ("", "grasped"), ("", "goals"),
             ("", "place_tolerance_m")} | {
    (sec, key) for sec in _OPTIONAL_SECTIONS - {"grasp", "cup", "bottle"}
    for key in _SCHEMA[sec]}
_COLLECTIONS = {"objects", "paths"}
"""Tables of tables: ``[objects.NAME]`` and ``[paths.NAME]``."""

_OBJECT_FIELDS: dict[str, tuple[str, float | None, float | None]] = {
    "shape": ("str", None, None), "position_m": ("vec23", -5.0, 5.0),
    "rpy_deg": ("vec3", -360.0, 360.0), "obstacle": ("bool", None, None),
    "fill_ml": ("num", 0.0, 20000.0), "keypoints": ("table", None, None),
}
_SHAPE_FIELDS: dict[str, dict[str, tuple[str, float | None, float | None]]] = {
    "cylinder": {"radius_m": ("num", 0.005, 1.0), "height_m": ("num", 0.005, 2.0),
                 "open": ("bool", None, None), "neck_radius_m": ("num", 0.002, 1.0)},
    "box": {"size_m": ("vec3", 0.005, 5.0)},
    "sphere": {"radius_m": ("num", 0.005, 2.0)},
}
_SHAPE_REQUIRED = {"cylinder": ("radius_m", "height_m"), "box": ("size_m",),
                   "sphere": ("radius_m",)}
_PATH_FIELDS: dict[str, tuple[str, float | None, float | None]] = {
    "waypoints_m": ("list", None, None), "smooth": ("bool", None, None),
    "step_m": ("num", 0.001, 0.1),
}


def _check(kind: str, lo: float | None, hi: float | None, value: Any) -> str | None:
    def num_ok(v: Any) -> bool:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return False
        if isinstance(v, int):  # TOML integers are unbounded; a float holds up to ~1.8e308
            return abs(v) < 10**300
        return math.isfinite(v)

    if kind == "str":
        return None if isinstance(value, str) else "must be a string"
    if kind == "bool":
        return None if isinstance(value, bool) else "must be true or false"
    if kind == "strs":
        ok = isinstance(value, list) and all(isinstance(v, str) for v in value)
        return None if ok else "must be a list of names"
    if kind == "table":
        return None if isinstance(value, dict) else "must be a table"
    if kind == "list":
        return None if isinstance(value, list) else "must be a list"
    if kind == "vec23":
        kind = "vec3" if isinstance(value, list) and len(value) == 3 else "vec2"
    n = {"num": 0, "vec2": 2, "vec3": 3}[kind]
    items = [value] if n == 0 else value
    if n and (not isinstance(value, list) or len(value) != n):
        return f"must be a list of {n} numbers"
    for v in items:
        if isinstance(v, int) and not isinstance(v, bool) and not num_ok(v):
            return f"is an integer of {v.bit_length()} bits, far outside [{lo:g}, {hi:g}]" \
                if lo is not None and hi is not None else "is too large a number"
        if not num_ok(v):
            return "must be a finite number" if n == 0 else f"must be a list of {n} finite numbers"
        if lo is not None and hi is not None and not lo <= v <= hi:
            return f"is {v}, outside [{lo:g}, {hi:g}]"
    return None


def scene_beside(tree: str | Path) -> Path | None:
    """The scene of a tree file when none is named: the TOML file of the same name beside it
    (``activities/serve.xml`` → ``activities/serve.toml``), if there is one."""
    candidate = Path(tree).with_suffix(".toml")
    return candidate if Path(tree).suffix.lower() == ".xml" and candidate.is_file() else None


def load_scene(path: str | Path | None = None) -> Scene:
    """Load and validate a scene file (default: the packaged default scene)."""
    if path is None:
        text = resources.files("phast.data").joinpath("default_scene.toml").read_text("utf-8")
        source = "default scene"
    else:
        source = str(path)
        try:
            text = read_text(path, MAX_SCENE_BYTES)
        except UserFileError as exc:
            if exc.errno == errno.ENOENT:
                raise SceneError(f"{source}: no such scene file") from None
            raise SceneError(str(exc)) from None
    try:
        data = parse_toml(text, source)
    except UserFileError as exc:
        raise SceneError(str(exc)) from None
    return scene_from_dict(data, source)


def _rpy_quat(rpy_deg: list[Any]) -> tuple[float, float, float, float]:
    rpy = [math.radians(float(v)) for v in rpy_deg]
    return quat_mul(_qaa((0.0, 0.0, 1.0), rpy[2]),
                    quat_mul(_qaa((0.0, 1.0, 0.0), rpy[1]), _qaa((1.0, 0.0, 0.0), rpy[0])))


def _check_fields(where: str, table: dict[str, Any],
                  fields: dict[str, tuple[str, float | None, float | None]],
                  required: set[str], problems: list[str]) -> None:
    for key in table:
        if key not in fields:
            close = [f for f in fields if f.split("_")[0] == key.split("_")[0]]
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            problems.append(f"{where} unknown key {key!r}{hint}")
    for key, (kind, lo, hi) in fields.items():
        if key not in table:
            if key in required:
                problems.append(f"{where} {key} is missing")
            continue
        msg = _check(kind, lo, hi, table[key])
        if msg:
            problems.append(f"{where} {key} {msg}")


def _object_problems(name: str, table: Any, problems: list[str]) -> bool:
    """Check one ``[objects.NAME]`` table; ``True`` when it can be built."""
    where = f"[objects.{name}]"
    if not isinstance(table, dict):
        problems.append(f"{where} must be a table")
        return False
    before = len(problems)
    if not name.isidentifier() or name == EE:
        problems.append(f"{where}: an object name must be an identifier other than {EE!r}")
    kind = table.get("shape")
    if kind not in _SHAPE_FIELDS:
        problems.append(f"{where} shape must be one of {', '.join(_SHAPE_FIELDS)}"
                        + ("" if kind is None else f", got {kind!r}"))
        return False
    fields = {**_OBJECT_FIELDS, **_SHAPE_FIELDS[kind]}
    required = {"shape", "position_m", *_SHAPE_REQUIRED[kind]}
    _check_fields(where, table, fields, required, problems)
    pos = table.get("position_m")
    if isinstance(pos, list) and len(pos) not in (2, 3):
        problems.append(f"{where} position_m must be [x, y] (standing on the table) or "
                        "[x, y, z] (its origin)")
    kps = table.get("keypoints", {})
    if not isinstance(kps, dict):
        problems.append(f"{where} keypoints must be a table of name = [x, y, z]")
    else:
        for kp, value in kps.items():
            msg = _check("vec3", -5.0, 5.0, value)
            if msg:
                problems.append(f"{where} keypoints.{kp} {msg}")
    if kind == "cylinder" and table.get("open") is True and "neck_radius_m" in table:
        problems.append(f"{where}: an open cylinder has no neck_radius_m")
    if kind == "cylinder" and len(problems) == before:
        r = float(table["radius_m"])
        if "neck_radius_m" in table and float(table["neck_radius_m"]) > r:
            problems.append(f"{where} neck_radius_m is larger than radius_m")
        cap = math.pi * r * r * float(table["height_m"]) * 1e6
        if float(table.get("fill_ml", 0.0)) > cap:
            problems.append(f"{where} fill_ml {float(table['fill_ml']):g} is more than it "
                            f"holds ({cap:.0f} ml)")
    elif "fill_ml" in table and kind != "cylinder":
        problems.append(f"{where} fill_ml: only a cylinder holds liquid")
    return len(problems) == before


def _build_object(name: str, t: dict[str, Any], top_z: float) -> SceneObject:
    """A :class:`SceneObject` from a checked ``[objects.NAME]`` table (see the module doc)."""
    kind = t["shape"]
    shape: Shape
    if kind == "cylinder":
        r, h = float(t["radius_m"]), float(t["height_m"])
        if t.get("open", False):
            shape = Cylinder(r, h, -h, r)
            keypoints = {"rim": (0.0, 0.0, 0.0), "bottom": (0.0, 0.0, -h),
                         "centre": (0.0, 0.0, -0.5 * h)}
            above = h
        else:
            shape = Cylinder(r, h, -0.5 * h, float(t.get("neck_radius_m", 0.0)))
            keypoints = {"base": (0.0, 0.0, -0.5 * h), "top": (0.0, 0.0, 0.5 * h),
                         "centre": (0.0, 0.0, 0.0)}
            if shape.opening_radius_m > 0.0:
                keypoints["neck"] = (0.0, 0.0, 0.5 * h)
            above = 0.5 * h
    elif kind == "box":
        size = (float(t["size_m"][0]), float(t["size_m"][1]), float(t["size_m"][2]))
        shape = Cuboid(size)
        above = 0.5 * size[2]
        keypoints = {"centre": (0.0, 0.0, 0.0), "top": (0.0, 0.0, above)}
    else:
        shape = Sphere(float(t["radius_m"]))
        above = shape.radius_m
        keypoints = {"centre": (0.0, 0.0, 0.0), "top": (0.0, 0.0, above)}
    for kp, value in t.get("keypoints", {}).items():
        keypoints[kp] = (float(value[0]), float(value[1]), float(value[2]))
    pos = [float(v) for v in t["position_m"]]
    position = (pos[0], pos[1], pos[2] if len(pos) == 3 else top_z + above)
    quat = _rpy_quat(t.get("rpy_deg", [0.0, 0.0, 0.0]))
    return SceneObject(name, Pose(position, quat), shape, keypoints,
                       contents_ml=float(t.get("fill_ml", 0.0)),
                       obstacle=bool(t.get("obstacle", True)))


def _paths(data: dict[str, Any], problems: list[str]) -> tuple[PathCurve, ...]:
    tables = data.get("paths", {})
    if not isinstance(tables, dict):
        problems.append("paths must be tables [paths.NAME]")
        return ()
    out = []
    for name, t in tables.items():
        where = f"[paths.{name}]"
        if not isinstance(t, dict):
            problems.append(f"{where} must be a table")
            continue
        before = len(problems)
        _check_fields(where, t, _PATH_FIELDS, {"waypoints_m"}, problems)
        wps = t.get("waypoints_m")
        if not isinstance(wps, list) or len(wps) < 2:
            if "waypoints_m" in t:
                problems.append(f"{where} waypoints_m must be a list of at least two [x, y, z]")
            continue
        for k, w in enumerate(wps):
            msg = _check("vec3", -5.0, 5.0, w)
            if msg:
                problems.append(f"{where} waypoints_m[{k}] {msg}")
        if len(problems) > before:
            continue
        try:
            out.append(PathCurve.from_waypoints(
                name, wps, smooth=bool(t.get("smooth", True)), step_m=float(t.get("step_m", 0.01))))
        except PathError as exc:
            problems.append(f"{where} {exc}")
    return tuple(out)


def scene_from_dict(data: dict[str, Any], source: str = "<scene>") -> Scene:
    """A validated :class:`Scene` from the tables of a scene file (``source`` names it)."""
    problems: list[str] = []
    for key in data:
        if key in _COLLECTIONS:
            continue
        if key not in _SCHEMA and not isinstance(data[key], dict) and key not in _SCHEMA[""]:
            problems.append(f"unknown key {key!r}")
        elif isinstance(data[key], dict) and key not in _SCHEMA:
            problems.append(f"unknown table [{key}]")
    grasped_name = data.get("grasped")
    if "bottle" not in data and grasped_name is None:
        problems.append("missing table [bottle] (or a top-level grasped = \"NAME\" naming one "
                        "of the [objects])")
    for section, fields in _SCHEMA.items():
        table = data if section == "" else data.get(section)
        if table is None:
            if section not in _OPTIONAL_SECTIONS:
                problems.append(f"missing table [{section}]")
            continue
        if not isinstance(table, dict):
            problems.append(f"{section} must be a table")
            continue
        for key in table:
            if section == "robot" and isinstance(table[key], dict):
                continue  # [robot.NAME]: a robot's own settings
            if section and key not in fields:
                close = [f for f in fields if f.split("_")[0] == key.split("_")[0]]
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                problems.append(f"[{section}] unknown key {key!r}{hint}")
        for key, (kind, lo, hi) in fields.items():
            where = f"[{section}] {key}" if section else key
            if key not in table:
                if (section, key) not in _OPTIONAL:
                    problems.append(f"{where} is missing")
                continue
            msg = _check(kind, lo, hi, table[key])
            if msg:
                problems.append(f"{where} {msg}")
    object_tables = data.get("objects", {})
    if not isinstance(object_tables, dict):
        problems.append("objects must be tables [objects.NAME]")
        object_tables = {}
    buildable = [name for name, t in object_tables.items()
                 if _object_problems(name, t, problems)]
    for name in ("bottle", "cup"):
        if name in data and name in object_tables:
            problems.append(f"[objects.{name}] and [{name}] both name an object {name!r}")
    paths = _paths(data, problems)
    if problems:
        raise SceneError(f"{source}: " + "; ".join(problems))
    t = data["table"]
    table = Table(tuple(map(float, t["center_m"])), tuple(map(float, t["size_m"])),  # type: ignore[arg-type]
                  float(t["top_z_m"]))
    objects: list[SceneObject] = []
    if "bottle" in data:
        b = data["bottle"]
        radius, height = float(b["radius_m"]), float(b["height_m"])
        neck = float(b["neck_radius_m"])
        fill = float(b["fill_ml"])
        shape = Cylinder(radius, height, -0.5 * height, neck)
        if neck > radius:
            problems.append("[bottle] neck_radius_m is larger than radius_m")
        if fill > shape.capacity_ml:
            problems.append(f"[bottle] fill_ml {fill:g} is more than the bottle holds "
                            f"({shape.capacity_ml:.0f} ml)")
        half = 0.5 * height
        objects.append(SceneObject(
            "bottle", Pose(tuple(map(float, b["position_m"])), IDENTITY_QUAT),  # type: ignore[arg-type]
            shape,
            keypoints={"base": (0.0, 0.0, -half), "neck": (0.0, 0.0, half),
                       "centre": (0.0, 0.0, 0.0)},
            contents_ml=fill,
        ))
    if "cup" in data:
        c = data["cup"]
        cup_r, cup_h = float(c["radius_m"]), float(c["height_m"])
        cx, cy = (float(v) for v in c["position_m"])
        objects.append(SceneObject(
            "cup", Pose((cx, cy, table.top_z_m + cup_h), IDENTITY_QUAT),
            Cylinder(cup_r, cup_h, -cup_h, cup_r),
            keypoints={"rim": (0.0, 0.0, 0.0), "bottom": (0.0, 0.0, -cup_h)},
            obstacle=True,
        ))
    objects.extend(_build_object(name, object_tables[name], table.top_z_m) for name in buildable)
    names = [o.name for o in objects]
    grasped = str(grasped_name) if grasped_name is not None else "bottle"
    if grasped not in names:
        problems.append(f"grasped names {grasped!r}, which is no object of the scene "
                        f"(objects: {', '.join(names)})")
    goals = tuple(str(g) for g in data.get("goals", []))
    for goal in goals:
        if goal not in names:
            problems.append(f"goals names {goal!r}, which is no object of the scene "
                            f"(objects: {', '.join(names)})")
        elif goal == grasped:
            problems.append(f"goals names {goal!r}, the grasped object")
    if len(set(goals)) != len(goals):
        problems.append("goals names an object twice")
    if problems:
        raise SceneError(f"{source}: " + "; ".join(problems))
    robot_table = data.get("robot", {})
    robot = _section(RobotLimits, {k: v for k, v in robot_table.items() if not isinstance(v, dict)})
    robot_settings = {k: v for k, v in robot_table.items() if isinstance(v, dict)}
    safety = _section(SafetyLimits, data.get("safety", {}))
    inputs = _section(InputSettings, data.get("input", {}))
    lo, hi = safety.workspace_min_m, safety.workspace_max_m
    if any(a >= b for a, b in zip(lo, hi, strict=True)):
        problems.append("[safety] workspace_min_m must be below workspace_max_m on every axis")
    g = data.get("grasp", {})
    offset = Pose(tuple(map(float, g.get("offset_m", [0.0, 0.0, 0.0]))),  # type: ignore[arg-type]
                  _rpy_quat(g.get("rpy_deg", [0.0, 0.0, 0.0])))
    held = objects[names.index(grasped)]
    ee = pose_compose(held.pose, pose_inverse(offset)).position
    if not problems and not all(a <= v <= b for a, v, b in zip(lo, ee, hi, strict=True)):
        problems.append(
            f"the end effector starts at ({ee[0]:.3f}, {ee[1]:.3f}, {ee[2]:.3f}) m, outside the "
            "[safety] workspace box"
        )
    if not problems:
        tables = {"bottle": "[bottle]", "cup": "[cup]",
                  **{name: f"[objects.{name}]" for name in buildable}}
        targets = [*goals, *(["cup"] if "cup" in data else [])]
        problems.extend(geometry_problems(objects, tables, table, grasped, offset, safety, paths,
                                          targets))
    if problems:
        raise SceneError(f"{source}: " + "; ".join(problems))
    liquid = data.get("liquid", {})
    settings = {"target_ml": float(data["target_ml"])} if "target_ml" in data else {}
    settings["max_spill_fraction"] = float(data.get("max_spill_fraction", 0.05))
    settings["discharge_coefficient"] = float(liquid.get("discharge_coefficient", 0.6))
    if "place_tolerance_m" in data:
        settings["place_tolerance_m"] = float(data["place_tolerance_m"])
    return Scene(
        name=str(data.get("name", Path(source).stem)),
        time_limit_s=float(data["time_limit_s"]),
        table=table,
        objects=tuple(objects),
        grasped=grasped,
        grasp_offset=offset,
        task=str(data.get("task", "pour")),
        task_settings=settings,
        source=source,
        robot=robot,
        safety=safety,
        input=inputs,
        paths=paths,
        goals=goals,
        robot_settings=robot_settings,
    )


def _section(cls: Any, table: dict[str, Any]) -> Any:
    """A settings dataclass from a validated table: given keys override the defaults."""
    values = {k: (tuple(float(x) for x in v) if isinstance(v, list) else float(v))
              for k, v in table.items()}
    return cls(**values)
