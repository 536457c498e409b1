"""The mapping from a device's own axes and buttons to PHAST's six axes and named buttons.

A :class:`Mapping` says, for each of PHAST's axes ``ux uy uz wx wy wz`` (linear then angular,
world frame: x forward, y left, z up), which device axis drives it (``axes``, the *axis order*),
whether it is inverted (``invert``) and its gain (``scale``); how the device's rest noise is
removed (``deadzone``, radial over each group of axes in ``sticks``); the response curve
(``expo``); which device button plays each role (``buttons``: ``mode``, ``clutch``, ``stop``,
or any other name); and after how long a frozen reading counts as stuck (``stuck_s``, see
:mod:`phast.devices.base`).

The maths, applied to the driver's normalised values ``v`` (each clipped to [-1, 1]):

* **Deadzone (radial).** For a stick ``g`` (a group of device axes moved by one thumb or one
  cap) with magnitude ``n = |v_g|``: if ``n ≤ d`` the stick reads zero; otherwise its direction
  is kept and its magnitude becomes ``m = (min(n, 1) − d) / (1 − d)``, so the output starts at
  zero at the deadzone's edge (no jump) and reaches 1 at full deflection. An axis in no stick is
  its own group (``n = |v|``). Radial rather than per axis, so a diagonal push is not bent
  towards the axes.
* **Expo.** ``m ← (1 − e)·m + e·m³`` with ``e = expo`` in [0, 1]: finer control near the centre,
  full speed still at full deflection. The stick's components are ``v_g · m / n``.
* **Order, inversion, scale.** ``u_k = ±scale_k · s[axes_k]`` (minus when ``k`` is in
  ``invert``), clipped to [-1, 1]; an axis with no source (``""``) is 0.

Each device kind ships documented defaults (``phast devices --config KIND`` prints them as a
file to start from); a ``[device]`` TOML table overrides them (:mod:`phast.devices.config`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from phast.devices.errors import MappingError

AXIS_NAMES: tuple[str, ...] = ("ux", "uy", "uz", "wx", "wy", "wz")
"""PHAST's axes: linear x y z then angular x y z, world frame."""
BUTTON_ROLES: tuple[str, ...] = ("mode", "clutch", "stop")
"""The button roles the runtime acts on: ``mode`` switches translation/rotation in direct
teleoperation, ``clutch`` is a dead-man switch (no motion unless held), ``stop`` ends the
session. A mapping may name other buttons too; they are reported by name."""

DEFAULT_DEADZONE = 0.10
DEFAULT_STUCK_S = 5.0
MAX_SCALE = 4.0


@dataclass(frozen=True)
class Mapping:
    """How a device's axes and buttons become PHAST's (see the module docstring).

    ``axes`` holds six device axis names (``""``: that axis is not driven); ``invert`` PHAST axis
    names; ``sticks`` groups of device axis names for the radial deadzone; ``scale`` six gains;
    ``buttons`` ``(role, device button)`` pairs (a role may have several buttons). ``where`` says
    where the mapping came from, for error messages.
    """

    axes: tuple[str, ...]
    invert: frozenset[str] = frozenset()
    deadzone: float = DEFAULT_DEADZONE
    sticks: tuple[tuple[str, ...], ...] = ()
    expo: float = 0.0
    scale: tuple[float, ...] = (1.0,) * 6
    buttons: tuple[tuple[str, str], ...] = ()
    stuck_s: float = DEFAULT_STUCK_S
    where: str = field(default="mapping", compare=False)

    def __post_init__(self) -> None:
        # Accept lists and a single gain from Python callers; store the canonical forms.
        set_ = object.__setattr__
        set_(self, "axes", tuple(self.axes))
        set_(self, "invert", frozenset(self.invert))
        set_(self, "sticks", tuple(tuple(s) for s in self.sticks))
        if isinstance(self.scale, int | float):
            set_(self, "scale", scale_tuple(self.scale))
        else:
            set_(self, "scale", tuple(self.scale))
        if isinstance(self.buttons, dict):
            set_(self, "buttons", tuple((r, s) for r, ss in self.buttons.items()
                                        for s in ((ss,) if isinstance(ss, str) else ss)))
        else:
            set_(self, "buttons", tuple(tuple(b) for b in self.buttons))
        check_mapping(self)

    def button(self, role: str) -> str:
        """The (first) device button that plays ``role`` (``""`` when none does)."""
        for name, source in self.buttons:
            if name == role:
                return source
        return ""

    def buttons_for(self, role: str) -> tuple[str, ...]:
        """Every device button that plays ``role``."""
        return tuple(source for name, source in self.buttons if name == role)

    def with_changes(self, **changes: Any) -> Mapping:
        """A copy with some fields changed (validated like a new mapping)."""
        return replace(self, **changes)

    def with_button(self, role: str, *sources: str) -> Mapping:
        """A copy in which ``sources`` (and only they) play ``role``; none removes the role."""
        rest = tuple((n, s) for n, s in self.buttons if n != role)
        return replace(self, buttons=rest + tuple((role, s) for s in sources if s))

    def compile(self, device_axes: Sequence[str], device_buttons: Sequence[str],
                device: str = "the device") -> CompiledMapping:
        """Resolve names to indices for a device with these axes and buttons.

        Raises :class:`MappingError` naming the key when the device lacks an axis or button.
        """
        axis_index = {name: i for i, name in enumerate(device_axes)}
        index: list[int] = []
        for k, source in enumerate(self.axes):
            if not source:
                index.append(-1)
                continue
            if source not in axis_index:
                raise MappingError(self.where, f"axes[{k}] ({AXIS_NAMES[k]})",
                                   f"{device} has no axis {source!r} (its axes: "
                                   f"{', '.join(device_axes) or 'none'})")
            index.append(axis_index[source])
        used = sorted({i for i in index if i >= 0})
        groups: list[tuple[int, ...]] = []
        grouped: set[int] = set()
        for g, stick in enumerate(self.sticks):
            if not any(axis_index.get(a, -1) in used for a in stick):
                continue
            members = []
            for a in stick:
                if a not in axis_index:
                    raise MappingError(self.where, f"sticks[{g}]",
                                       f"{device} has no axis {a!r} (its axes: {', '.join(device_axes)})")
                members.append(axis_index[a])
            groups.append(tuple(members))
            grouped.update(members)
        groups.extend((i,) for i in used if i not in grouped)
        button_index = {name: i for i, name in enumerate(device_buttons)}
        buttons: list[tuple[str, int]] = []
        for role, source in self.buttons:
            if source not in button_index:
                raise MappingError(self.where, f"buttons.{role}",
                                   f"{device} has no button {source!r} (its buttons: "
                                   f"{', '.join(device_buttons) or 'none'})")
            buttons.append((role, button_index[source]))
        gains = tuple(
            0.0 if i < 0 else (-1.0 if AXIS_NAMES[k] in self.invert else 1.0) * self.scale[k]
            for k, i in enumerate(index))
        return CompiledMapping(
            index=tuple(index), gain=gains, groups=tuple(groups), used=tuple(used),
            checked=tuple(sorted(grouped | set(used))), deadzone=self.deadzone, expo=self.expo,
            buttons=tuple(buttons), button_mask=sum(1 << b for _, b in buttons),
            stuck_s=self.stuck_s, n_axes=len(device_axes))


def check_mapping(m: Mapping) -> None:
    """Raise :class:`MappingError` if a field is out of its documented range."""
    w = m.where
    if len(m.axes) != 6 or not all(isinstance(a, str) for a in m.axes):
        raise MappingError(w, "axes", "needs six device axis names (\"\" for none), "
                           "for ux uy uz wx wy wz")
    bad = sorted(set(m.invert) - set(AXIS_NAMES))
    if bad:
        raise MappingError(w, "invert", f"unknown axis {bad[0]!r} (axes: {', '.join(AXIS_NAMES)})")
    if not (isinstance(m.deadzone, float | int) and 0.0 <= m.deadzone < 1.0):
        raise MappingError(w, "deadzone", f"{m.deadzone!r} is not in [0, 1)")
    if not (isinstance(m.expo, float | int) and 0.0 <= m.expo <= 1.0):
        raise MappingError(w, "expo", f"{m.expo!r} is not in [0, 1]")
    if len(m.scale) != 6 or not all(isinstance(s, float | int) and 0.0 < s <= MAX_SCALE
                                    for s in m.scale):
        raise MappingError(w, "scale", f"needs six gains in (0, {MAX_SCALE:g}] (or one for all)")
    if not (isinstance(m.stuck_s, float | int) and m.stuck_s >= 0.0 and math.isfinite(m.stuck_s)):
        raise MappingError(w, "stuck_s", f"{m.stuck_s!r} is not a duration ≥ 0 (0 turns it off)")
    seen: set[str] = set()
    for g, stick in enumerate(m.sticks):
        if not stick or not all(isinstance(a, str) and a for a in stick):
            raise MappingError(w, f"sticks[{g}]", "needs a list of device axis names")
        twice = seen.intersection(stick)
        if twice:
            raise MappingError(w, f"sticks[{g}]", f"axis {sorted(twice)[0]!r} is in two sticks")
        seen.update(stick)
    pairs: set[tuple[str, str]] = set()
    for role, source in m.buttons:
        if not role or not isinstance(source, str) or not source:
            raise MappingError(w, f"buttons.{role}", "needs a device button name")
        if (role, source) in pairs:
            raise MappingError(w, f"buttons.{role}", f"{source!r} is given twice")
        pairs.add((role, source))


@dataclass(frozen=True, slots=True)
class CompiledMapping:
    """A :class:`Mapping` resolved against one device: indices instead of names.

    ``index[k]`` is the device axis driving PHAST axis ``k`` (-1: none), ``gain[k]`` its signed
    scale; ``groups`` the deadzone groups (sticks, then single axes); ``used`` the device axes
    that drive something; ``checked`` those plus their sticks' other axes (the ones validated);
    ``buttons`` ``(role, device button index)``.
    """

    index: tuple[int, ...]
    gain: tuple[float, ...]
    groups: tuple[tuple[int, ...], ...]
    used: tuple[int, ...]
    checked: tuple[int, ...]
    deadzone: float
    expo: float
    buttons: tuple[tuple[str, int], ...]
    button_mask: int
    stuck_s: float
    n_axes: int

    def apply(self, values: Sequence[float]) -> tuple[float, ...]:
        """PHAST's six axes from valid driver values (see the module docstring)."""
        dz = self.deadzone
        e = self.expo
        shaped = dict.fromkeys(self.used, 0.0)
        for group in self.groups:
            if len(group) == 1:
                i = group[0]
                x = _clip(values[i])
                n = abs(x)
                if n > dz:
                    m = (min(n, 1.0) - dz) / (1.0 - dz)
                    if e:
                        m = (1.0 - e) * m + e * m * m * m
                    shaped[i] = x * (m / n)
                continue
            sq = 0.0
            for i in group:
                x = _clip(values[i])
                sq += x * x
            n = math.sqrt(sq)
            if n <= dz:
                continue
            m = (min(n, 1.0) - dz) / (1.0 - dz)
            if e:
                m = (1.0 - e) * m + e * m * m * m
            f = m / n
            for i in group:
                if i in shaped:
                    shaped[i] = _clip(values[i]) * f
        out = []
        for i, g in zip(self.index, self.gain, strict=True):
            if i < 0:
                out.append(0.0)
            else:
                out.append(_clip(g * shaped[i]) + 0.0)  # + 0.0: no −0.0
        return tuple(out)


def _clip(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else float(x))


def scale_tuple(scale: float | Iterable[float]) -> tuple[float, ...]:
    """One gain for all six axes, or six gains."""
    if isinstance(scale, int | float):
        return (float(scale),) * 6
    return tuple(scale)


__all__ = ["AXIS_NAMES", "BUTTON_ROLES", "CompiledMapping", "Mapping", "MappingError", "check_mapping",
           "scale_tuple"]
