"""Scene files (TOML): the table, the cup, the bottle in the gripper, the task's limits.

A scene file describes a :class:`~phast.scene.model.Scene` (docs/design.md §7). Top level:
``name``, ``task`` (default ``"pour"``), ``time_limit_s``, and the pouring task's
``target_ml`` and ``max_spill_fraction``. Tables: ``[table]`` (the support surface),
``[cup]`` (an open cylinder standing on the table), ``[bottle]`` (the grasped cylinder with a
neck, holding ``fill_ml``), ``[grasp]`` (the bottle's pose in the end-effector frame), and —
all optional, with the defaults of :mod:`phast.scene.model` — the kinematic arm's limits
``[robot]``, the safety bounds on every command ``[safety]`` (speeds and the workspace box),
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

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from phast.geometry import IDENTITY_QUAT, Pose, pose_compose, pose_inverse, quat_mul
from phast.geometry import quat_from_axis_angle as _qaa
from phast.scene.model import (
    Cylinder,
    InputSettings,
    RobotLimits,
    SafetyLimits,
    Scene,
    SceneObject,
    Table,
)


class SceneError(ValueError):
    """A scene file that cannot be used; the message lists every problem, with file and key."""


# --- loading -------------------------------------------------------------------------------

_SCHEMA: dict[str, dict[str, tuple[str, float | None, float | None]]] = {
    "": {"name": ("str", None, None), "task": ("str", None, None),
         "time_limit_s": ("num", 1.0, 3600.0),
         "target_ml": ("num", 1.0, 10000.0), "max_spill_fraction": ("num", 0.0, 1.0)},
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
_OPTIONAL_SECTIONS = {"grasp", "robot", "safety", "input", "liquid"}
_OPTIONAL = {("grasp", "offset_m"), ("grasp", "rpy_deg"), ("", "name"), ("", "task"),
             ("", "max_spill_fraction")} | {
    (sec, key) for sec in _OPTIONAL_SECTIONS - {"grasp"} for key in _SCHEMA[sec]}


def _check(kind: str, lo: float | None, hi: float | None, value: Any) -> str | None:
    def num_ok(v: Any) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    if kind == "str":
        return None if isinstance(value, str) else "must be a string"
    n = {"num": 0, "vec2": 2, "vec3": 3}[kind]
    items = [value] if n == 0 else value
    if n and (not isinstance(value, list) or len(value) != n):
        return f"must be a list of {n} numbers"
    for v in items:
        if not num_ok(v):
            return "must be a finite number" if n == 0 else f"must be a list of {n} finite numbers"
        if lo is not None and hi is not None and not lo <= v <= hi:
            return f"is {v}, outside [{lo:g}, {hi:g}]"
    return None


def load_scene(path: str | Path | None = None) -> Scene:
    """Load and validate a scene file (default: the packaged default scene)."""
    if path is None:
        text = resources.files("phast.data").joinpath("default_scene.toml").read_text("utf-8")
        source = "default scene"
    else:
        source = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise SceneError(f"{source}: no such scene file") from None
        except (OSError, UnicodeError) as exc:
            raise SceneError(f"{source}: cannot read: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{source}: not valid TOML: {exc}") from None
    return scene_from_dict(data, source)


def scene_from_dict(data: dict[str, Any], source: str = "<scene>") -> Scene:
    """A validated :class:`Scene` from the tables of a scene file (``source`` names it)."""
    problems: list[str] = []
    for key in data:
        if key not in _SCHEMA and not isinstance(data[key], dict) and key not in _SCHEMA[""]:
            problems.append(f"unknown key {key!r}")
        elif isinstance(data[key], dict) and key not in _SCHEMA:
            problems.append(f"unknown table [{key}]")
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
    if problems:
        raise SceneError(f"{source}: " + "; ".join(problems))
    b = data["bottle"]
    c = data["cup"]
    t = data["table"]
    g = data.get("grasp", {})
    radius, height, neck = float(b["radius_m"]), float(b["height_m"]), float(b["neck_radius_m"])
    fill = float(b["fill_ml"])
    shape = Cylinder(radius, height, -0.5 * height, neck)
    if neck > radius:
        problems.append("[bottle] neck_radius_m is larger than radius_m")
    if fill > shape.capacity_ml:
        problems.append(f"[bottle] fill_ml {fill:g} is more than the bottle holds "
                        f"({shape.capacity_ml:.0f} ml)")
    if problems:
        raise SceneError(f"{source}: " + "; ".join(problems))
    robot = _section(RobotLimits, data.get("robot", {}))
    safety = _section(SafetyLimits, data.get("safety", {}))
    inputs = _section(InputSettings, data.get("input", {}))
    lo, hi = safety.workspace_min_m, safety.workspace_max_m
    if any(a >= b for a, b in zip(lo, hi, strict=True)):
        problems.append("[safety] workspace_min_m must be below workspace_max_m on every axis")
    rpy = [math.radians(float(v)) for v in g.get("rpy_deg", [0.0, 0.0, 0.0])]
    q = quat_mul(_qaa((0.0, 0.0, 1.0), rpy[2]),
                 quat_mul(_qaa((0.0, 1.0, 0.0), rpy[1]), _qaa((1.0, 0.0, 0.0), rpy[0])))
    offset = Pose(tuple(map(float, g.get("offset_m", [0.0, 0.0, 0.0]))), q)  # type: ignore[arg-type]
    bottle_pose = Pose(tuple(map(float, b["position_m"])), IDENTITY_QUAT)  # type: ignore[arg-type]
    ee = pose_compose(bottle_pose, pose_inverse(offset)).position
    if not problems and not all(a <= v <= b for a, v, b in zip(lo, ee, hi, strict=True)):
        problems.append(
            f"the end effector starts at ({ee[0]:.3f}, {ee[1]:.3f}, {ee[2]:.3f}) m, outside the "
            "[safety] workspace box"
        )
    if problems:
        raise SceneError(f"{source}: " + "; ".join(problems))
    table = Table(tuple(map(float, t["center_m"])), tuple(map(float, t["size_m"])),  # type: ignore[arg-type]
                  float(t["top_z_m"]))
    half = 0.5 * height
    bottle = SceneObject(
        "bottle", bottle_pose, shape,
        keypoints={"base": (0.0, 0.0, -half), "neck": (0.0, 0.0, half), "centre": (0.0, 0.0, 0.0)},
        fill_ml=fill,
    )
    cup_r, cup_h = float(c["radius_m"]), float(c["height_m"])
    cx, cy = (float(v) for v in c["position_m"])
    cup = SceneObject(
        "cup", Pose((cx, cy, table.top_z_m + cup_h), IDENTITY_QUAT),
        Cylinder(cup_r, cup_h, -cup_h, cup_r),
        keypoints={"rim": (0.0, 0.0, 0.0), "bottom": (0.0, 0.0, -cup_h)},
    )
    liquid = data.get("liquid", {})
    return Scene(
        name=str(data.get("name", Path(source).stem)),
        time_limit_s=float(data["time_limit_s"]),
        table=table,
        objects=(bottle, cup),
        grasped="bottle",
        grasp_offset=offset,
        task=str(data.get("task", "pour")),
        task_settings={
            "target_ml": float(data["target_ml"]),
            "max_spill_fraction": float(data.get("max_spill_fraction", 0.05)),
            "discharge_coefficient": float(liquid.get("discharge_coefficient", 0.6)),
        },
        source=source,
        robot=robot,
        safety=safety,
        input=inputs,
    )


def _section(cls: Any, table: dict[str, Any]) -> Any:
    """A settings dataclass from a validated table: given keys override the defaults."""
    values = {k: (tuple(float(x) for x in v) if isinstance(v, list) else float(v))
              for k, v in table.items()}
    return cls(**values)
