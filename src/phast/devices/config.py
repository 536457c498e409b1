"""The ``[device]`` TOML table (``--device-config FILE``): a person's own device mapping.

Keys in ``[device]`` apply to every kind; keys in ``[device.KIND]`` (``[device.gamepad]``,
``[device.keyboard]``, ...) only to that kind and win over ``[device]``. Whatever a file leaves
out keeps the kind's default (``phast devices --config KIND`` prints the defaults as a file to
start from). The keys (meaning and maths in :mod:`phast.devices.mapping`):

=============  ==============================================================================
``axes``       six device axis names driving ``ux uy uz wx wy wz`` (``""``: not driven)
``invert``     PHAST axes to invert, e.g. ``["ux", "uy"]``
``deadzone``   in [0, 1), default 0.10; radial over each stick
``sticks``     groups of device axes sharing one radial deadzone, e.g. ``[["leftx", "lefty"]]``
``expo``       in [0, 1], default 0 (linear); more gives finer control near the centre
``scale``      a gain in (0, 4] for all axes, or six gains; the result is clipped to [-1, 1]
``stuck_s``    seconds a frozen, deflected reading may last before it counts as stuck (0: off)
``buttons``    a table: role = device button name, or a list of them (roles ``mode``,
               ``clutch``, ``stop``, or any name; ``""`` removes a default role)
=============  ==============================================================================

``[device.KIND]`` may also set the kind's own options (the keyboard's ``repeat_delay_s``, ...).

Every mistake is reported with the file and the key (``pad.toml: [device] deadzone: 1.5 is
not in [0, 1)``) as a :class:`~phast.devices.errors.MappingError`; names of device axes and
buttons are checked when the device is opened, against what it really has.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from phast.devices.errors import MappingError
from phast.devices.kind import DeviceKind
from phast.devices.mapping import AXIS_NAMES, MAX_SCALE, Mapping
from phast.files import MIB, UserFileError, read_toml

MAPPING_KEYS: tuple[str, ...] = ("axes", "invert", "deadzone", "sticks", "expo", "scale", "stuck_s",
                                 "buttons")


MAX_CONFIG_BYTES = 1 * MIB
"""The largest device configuration read."""


def load_device_config(path: Path, kind: DeviceKind,
                       kind_names: Iterable[str] = ()) -> tuple[Mapping, dict[str, Any]]:
    """The mapping for ``kind`` that the file ``path`` makes of its defaults, and the kind
    options it sets. ``kind_names`` are the names of every kind (their ``[device.KIND]`` tables
    are left alone)."""
    where = str(path)
    try:
        data = read_toml(path, MAX_CONFIG_BYTES)
    except UserFileError as exc:
        raise MappingError(where, "", exc.reason) from None
    table = data.get("device")
    if table is None:
        raise MappingError(where, "", "no [device] table (the mapping goes under [device])")
    if not isinstance(table, dict):
        raise MappingError(where, "device", "must be a table: [device]")
    kind_names = {*kind_names, kind.name}
    common: dict[str, Any] = {}
    for key, value in table.items():
        if key in kind_names:
            if not isinstance(value, dict):
                raise MappingError(where, f"[device] {key}", f"must be a table: [device.{key}]")
            continue
        if key not in MAPPING_KEYS:
            raise MappingError(where, f"[device] {key}", _unknown(key, [*MAPPING_KEYS, *sorted(kind_names)]))
        common[key] = value
    changes = _parse(common, where, "[device]")
    options: dict[str, Any] = {}
    own = table.get(kind.name)
    if own is not None:
        section = f"[device.{kind.name}]"
        mapped = {}
        for key, value in own.items():
            if key in MAPPING_KEYS:
                mapped[key] = value
                continue
            opt = kind.option(key)
            if opt is None or not opt.in_file:
                raise MappingError(where, f"{section} {key}", _unknown(
                    key, [*MAPPING_KEYS, *(o.name for o in kind.options if o.in_file)]))
            options[key] = _option_value(value, opt.type, where, f"{section} {key}")
        kind_changes = _parse(mapped, where, section)
        buttons = {**changes.pop("buttons", {}), **kind_changes.pop("buttons", {})}
        changes.update(kind_changes)
        if buttons:
            changes["buttons"] = buttons
    mapping = kind.defaults
    if "buttons" in changes:
        merged: dict[str, tuple[str, ...]] = {}
        for role, source in mapping.buttons:
            merged[role] = (*merged.get(role, ()), source)
        merged.update(changes.pop("buttons"))
        changes["buttons"] = tuple((r, s) for r, ss in merged.items() for s in ss)
    return mapping.with_changes(where=where, **changes), options


def _parse(table: dict[str, Any], where: str, section: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        loc = f"{section} {key}"
        if key == "axes":
            if not (isinstance(value, list) and len(value) == 6 and all(isinstance(a, str) for a in value)):
                raise MappingError(where, loc, "needs six device axis names, for ux uy uz wx wy wz "
                                   "(\"\" for an axis nothing drives)")
            out["axes"] = tuple(value)
        elif key == "invert":
            if not (isinstance(value, list) and all(isinstance(a, str) for a in value)):
                raise MappingError(where, loc, f"needs a list of axis names ({', '.join(AXIS_NAMES)})")
            for a in value:
                if a not in AXIS_NAMES:
                    raise MappingError(where, loc, f"{a!r} is not an axis ({', '.join(AXIS_NAMES)})")
            out["invert"] = frozenset(value)
        elif key == "deadzone":
            x = _number(value, where, loc)
            if not 0.0 <= x < 1.0:
                raise MappingError(where, loc, f"{value!r} is not in [0, 1)")
            out["deadzone"] = x
        elif key == "expo":
            x = _number(value, where, loc)
            if not 0.0 <= x <= 1.0:
                raise MappingError(where, loc, f"{value!r} is not in [0, 1]")
            out["expo"] = x
        elif key == "stuck_s":
            x = _number(value, where, loc)
            if not x >= 0.0:
                raise MappingError(where, loc, f"{value!r} is not a duration ≥ 0 (0 turns it off)")
            out["stuck_s"] = x
        elif key == "scale":
            gains = [value] if not isinstance(value, list) else value
            if isinstance(value, list) and len(value) != 6:
                raise MappingError(where, loc, "needs one gain, or six (ux uy uz wx wy wz)")
            xs = [_number(g, where, loc) for g in gains]
            for x in xs:
                if not 0.0 < x <= MAX_SCALE:
                    raise MappingError(where, loc, f"{x:g} is not in (0, {MAX_SCALE:g}]")
            out["scale"] = tuple(xs) if len(xs) == 6 else (xs[0],) * 6
        elif key == "sticks":
            if not (isinstance(value, list) and all(
                    isinstance(s, list) and s and all(isinstance(a, str) and a for a in s) for s in value)):
                raise MappingError(where, loc, "needs a list of lists of device axis names, "
                                   "e.g. [[\"leftx\", \"lefty\"]]")
            out["sticks"] = tuple(tuple(s) for s in value)
        elif key == "buttons":
            if not isinstance(value, dict):
                raise MappingError(where, loc, f"must be a table: {section[:-1]}.buttons]")
            roles: dict[str, tuple[str, ...]] = {}
            for role, source in value.items():
                names = [source] if isinstance(source, str) else source
                if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
                    raise MappingError(where, f"{section[:-1]}.buttons] {role}",
                                       "needs a device button name, or a list of them "
                                       "(\"\" to remove the role)")
                roles[role] = tuple(n for n in names if n)
            out["buttons"] = roles
    return out


def _number(value: Any, where: str, loc: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MappingError(where, loc, f"{value!r} is not a number")
    return float(value)


def _option_value(value: Any, typ: type, where: str, loc: str) -> Any:
    if typ is float:
        return _number(value, where, loc)
    if typ is bool and not isinstance(value, bool):
        raise MappingError(where, loc, f"{value!r} is not true or false")
    if not isinstance(value, typ):
        raise MappingError(where, loc, f"{value!r} is not a {typ.__name__}")
    return value


def _unknown(key: str, known: list[str]) -> str:
    close = difflib.get_close_matches(key, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown key{hint}; known: {', '.join(known)}"


def mapping_toml(kind: DeviceKind) -> str:
    """The kind's defaults as a ``[device.KIND]`` file to start from (every key commented)."""
    m = kind.defaults
    q = json.dumps
    lines = [
        f"# PHAST device mapping: the defaults of {kind.name!r} ({kind.description}).",
        "# Use it with: phast teleop TREE --device " + kind.name + " --device-config THIS_FILE",
        "# Axes: ux uy uz (linear) wx wy wz (angular), world frame: x forward, y left, z up.",
        f"[device.{kind.name}]",
        "# The device axis that drives each of ux uy uz wx wy wz (\"\" for none).",
        "axes = [" + ", ".join(q(a) for a in m.axes) + "]",
        "# PHAST axes to invert.",
        "invert = [" + ", ".join(q(a) for a in AXIS_NAMES if a in m.invert) + "]",
        "# Rest noise removed, as a fraction of full deflection (radial over each stick).",
        f"deadzone = {m.deadzone:g}",
        "# Device axes that share one radial deadzone (one thumb, one cap).",
        "sticks = [" + ", ".join("[" + ", ".join(q(a) for a in s) + "]" for s in m.sticks) + "]",
        "# Response curve: 0 linear, up to 1 for finer control near the centre.",
        f"expo = {m.expo:g}",
        "# Gain of each of ux uy uz wx wy wz (or one number for all); results are clipped to [-1, 1].",
        "scale = [" + ", ".join(f"{s:g}" for s in m.scale) + "]",
        "# Seconds a frozen, deflected reading may last before the robot holds (0: off).",
        f"stuck_s = {m.stuck_s:g}",
    ]
    for o in kind.options:
        if not o.in_file:
            continue
        if o.default is None:
            lines += [f"# {o.help} (not set by default)", f"# {o.name} = ..."]
            continue
        value = q(o.default) if isinstance(o.default, str) else (
            ("true" if o.default else "false") if isinstance(o.default, bool) else f"{o.default:g}")
        lines += [f"# {o.help}", f"{o.name} = {value}"]
    lines += [
        "",
        f"[device.{kind.name}.buttons]",
        "# mode: translation/rotation switch (direct teleoperation); clutch: hold to move;",
        "# stop: end the session. \"\" means no button plays the role.",
    ]
    roles: dict[str, list[str]] = {"mode": [], "clutch": [], "stop": []}
    for role, source in m.buttons:
        roles.setdefault(role, []).append(source)
    for role, sources in roles.items():
        value = q(sources[0] if sources else "") if len(sources) < 2 else (
            "[" + ", ".join(q(s) for s in sources) + "]")
        lines.append(f"{role} = {value}")
    return "\n".join(lines) + "\n"


__all__ = ["MAPPING_KEYS", "load_device_config", "mapping_toml"]
