"""The liquid in the bottle: when it leaves, how fast, and where it lands (docs/design.md §7).

The model is independent of how the bottle moves: each step takes the bottle's pose (from the
kinematic world, the MuJoCo simulation or a real robot's tracker), the period ``dt`` and the
cup's geometry, and moves volume from the bottle to the cup or to the table.

Bottle
    A closed cylinder of radius ``R`` and height ``H`` whose only opening is a circle of
    radius ``r_n`` (the neck) centred in the top face. The bottle's body z axis is its axis;
    its origin is the centre of the cylinder, so the base centre is at ``(0, 0, -H/2)``.

Free surface
    The liquid's surface is a horizontal plane. For a tilt ``θ`` (angle between the axis and
    world vertical) and a volume ``V``, its height ``h_s(θ, V)`` above the base centre solves
    ``V = ∫∫_disk L(x, y) dx dy``, where ``L`` is the wetted length of the axial column through
    ``(x, y)``: a point at axial height ``z`` and transverse offset ``x`` (along the direction
    the top leans) lies at world height ``z cos θ − x sin θ`` above the base centre, so the
    column is wet where that is below ``h_s``. The integral over ``x`` uses Gauss–Chebyshev
    quadrature (the chord weight ``2√(R² − x²)`` is its weight function); ``h_s`` is tabulated
    once per bottle shape over ``θ`` (0.5° steps) and ``V`` (1/256 of the capacity) and
    interpolated bilinearly at run time.

Outflow
    The lowest point of the neck's rim (the *lip*) is at height
    ``h_lip(θ) = H cos θ − r_n sin θ``. Liquid leaves once the surface stands above the lip:
    the head is ``Δh = h_s − h_lip``; the tilt at which ``Δh = 0`` is the *critical tilt* that
    the fill allows (larger for a less full bottle; 0° for a full one). The rate follows
    Torricelli's law for an orifice, ``Q = C_d · π r_n² · √(2 g Δh)``, with the discharge
    coefficient ``C_d`` of a sharp-edged orifice (0.6 by default). Simplifications, on
    purpose: the head is measured to the lip, not to the centroid of the wetted part of the
    opening (so a barely wetted neck pours slightly too fast), and the air that must enter
    through the same opening (the "glug") is ignored (a real bottle pours somewhat slower).

Stream
    The liquid leaves at the lip with Torricelli's speed ``v = √(2 g Δh)`` along the bottle's
    axis and falls ballistically: ``p(t) = p_lip + v t − ½ g t² ẑ``. It is *poured* when it
    crosses the plane of the cup's rim inside the rim circle; when the lip is below the rim
    plane it is poured only if the lip is inside the cup; otherwise it is *spilled*. The time
    the stream spends in the air (about 0.1 s) is neglected: volume lands in the step it
    leaves. Liquid beyond the cup's capacity overflows and counts as spilled.

Units: SI inside (m, m³, s); the state reports millilitres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from phast.geometry import Pose, Vec3, pose_transform_point, quat_up

GRAVITY_M_S2 = 9.81
ML_PER_M3 = 1e6
_TILT_STEP_DEG = 0.5
_N_TILT = round(180.0 / _TILT_STEP_DEG) + 1
_N_VOLUME = 257  # volume grid: capacity / 256 steps
_N_LEVEL = 513  # surface levels per tilt used to invert V(h)


class LiquidError(ValueError):
    """A bottle or cup that the liquid model cannot use (non-positive sizes, overfull)."""


@dataclass(frozen=True, slots=True)
class BottleShape:
    """The bottle's cylinder: radius, height and the radius of the opening at the neck (m)."""

    radius_m: float
    height_m: float
    neck_radius_m: float

    def __post_init__(self) -> None:
        if not (self.radius_m > 0 and self.height_m > 0 and self.neck_radius_m > 0):
            raise LiquidError("bottle radius, height and neck radius must be positive")
        if self.neck_radius_m > self.radius_m:
            raise LiquidError("the neck radius cannot exceed the bottle radius")

    @property
    def capacity_m3(self) -> float:
        return math.pi * self.radius_m**2 * self.height_m

    @property
    def capacity_ml(self) -> float:
        return self.capacity_m3 * ML_PER_M3


@dataclass(frozen=True, slots=True)
class CupOpening:
    """The cup: ``rim_centre`` (world, m) is the centre of its opening; it stands upright."""

    rim_centre: Vec3
    radius_m: float
    height_m: float

    @property
    def capacity_ml(self) -> float:
        return math.pi * self.radius_m**2 * self.height_m * ML_PER_M3


# --- geometry of the free surface -----------------------------------------------------------


def _level_range(shape: BottleShape, tilt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest world height of the bottle's interior above the base centre."""
    r, h = shape.radius_m, shape.height_m
    s, c = np.sin(tilt), np.cos(tilt)
    low = np.minimum(0.0, h * c) - r * s
    high = np.maximum(0.0, h * c) + r * s
    return low, high


def volume_below_m3(shape: BottleShape, tilt_rad: np.ndarray | float,
                    level_m: np.ndarray | float) -> np.ndarray:
    """Volume of the bottle's interior below world height ``level_m`` above the base centre.

    Closed form, vectorised over broadcastable ``tilt_rad`` and ``level_m``. The column at
    transverse offset ``x`` is wet over an axial length that is linear in ``x`` between two
    offsets and constant (0 or ``H``) outside them, so the integral against the chord weight
    ``2√(R² − x²)`` needs only ``F0 = ∫√(R² − x²) dx`` and ``F1 = ∫x√(R² − x²) dx``.
    """
    r, h = shape.radius_m, shape.height_m
    tilt = np.asarray(tilt_rad, dtype=float)
    level = np.asarray(level_m, dtype=float)
    tilt, level = np.broadcast_arrays(tilt, level)
    s = np.sin(tilt)
    c = np.cos(tilt)
    r2 = r * r

    def f0(x: np.ndarray) -> np.ndarray:
        return 0.5 * (x * np.sqrt(np.maximum(r2 - x * x, 0.0)) + r2 * np.arcsin(x / r))

    def f1(x: np.ndarray) -> np.ndarray:
        return -(np.maximum(r2 - x * x, 0.0) ** 1.5) / 3.0

    full = f0(np.full_like(level, r))
    vertical = np.abs(c) < 1e-9
    s_safe = np.where(s > 1e-12, s, 1e-12)
    c_safe = np.where(vertical, 1.0, c)
    # Offsets where the wet length reaches 0 and H: z = (level + x s)/c is 0 and H.
    x_zero = np.clip(-level / s_safe, -r, r)
    x_top = np.clip((h * c - level) / s_safe, -r, r)
    # Upright (s = 0): a flat surface, handled exactly below.
    lo = np.minimum(x_zero, x_top)
    hi = np.maximum(x_zero, x_top)
    lin = (level / c_safe) * (f0(hi) - f0(lo)) + (s / c_safe) * (f1(hi) - f1(lo))
    # c > 0: wet length (level + x s)/c between x_zero and x_top, H beyond x_top.
    upright_side = lin + h * (full - f0(hi))
    # c < 0: wet length H − (level + x s)/c between x_top and x_zero, H beyond x_zero.
    inverted_side = h * (f0(hi) - f0(lo)) - lin + h * (full - f0(hi))
    sideways = h * (full - f0(np.clip(-level, -r, r)))
    area = np.where(vertical, sideways, np.where(c > 0, upright_side, inverted_side))
    flat = s < 1e-12
    if np.any(flat):
        # Exactly upright or upside down: V = π R² · (wet height).
        wet = np.where(c > 0, np.clip(level, 0.0, h), np.clip(h + level / np.where(c < 0, -c, 1.0),
                                                             0.0, h))
        area = np.where(flat, 0.5 * math.pi * r2 * wet, area)
    return 2.0 * area


@lru_cache(maxsize=16)
def _surface_table(shape: BottleShape) -> tuple[tuple[float, ...], ...]:
    """``h_s`` (m above the base centre) on the grid tilt × volume, as nested tuples."""
    tilts = np.radians(np.linspace(0.0, 180.0, _N_TILT))
    low, high = _level_range(shape, tilts)
    frac = np.linspace(0.0, 1.0, _N_LEVEL)
    levels = low[:, None] + (high - low)[:, None] * frac[None, :]
    vol = volume_below_m3(shape, tilts[:, None], levels)
    cap = shape.capacity_m3
    vol = np.maximum.accumulate(np.clip(vol, 0.0, cap), axis=1)
    vol[:, 0] = 0.0
    vol[:, -1] = cap
    targets = np.linspace(0.0, cap, _N_VOLUME)
    rows = []
    for i in range(_N_TILT):
        # Several levels can share a volume (flat ends): take the lowest level that holds it.
        v, idx = np.unique(vol[i], return_index=True)
        rows.append(tuple(np.interp(targets, v, levels[i][idx]).tolist()))
    return tuple(rows)


def surface_height_m(shape: BottleShape, tilt_rad: float, volume_m3: float) -> float:
    """Height of the free surface above the base centre, from the tabulated geometry."""
    table = _surface_table(shape)
    return _interp_surface(table, tilt_rad, volume_m3 / shape.capacity_m3)


def _interp_surface(table: tuple[tuple[float, ...], ...], tilt_rad: float, fill: float) -> float:
    fi = math.degrees(tilt_rad) / _TILT_STEP_DEG
    i = int(fi)
    if i >= _N_TILT - 1:
        i, a = _N_TILT - 2, 1.0
    else:
        a = fi - i
    fj = min(max(fill, 0.0), 1.0) * (_N_VOLUME - 1)
    j = int(fj)
    if j >= _N_VOLUME - 1:
        j, b = _N_VOLUME - 2, 1.0
    else:
        b = fj - j
    r0 = table[i]
    r1 = table[i + 1]
    h0 = r0[j] + b * (r0[j + 1] - r0[j])
    h1 = r1[j] + b * (r1[j + 1] - r1[j])
    return h0 + a * (h1 - h0)


def lip_height_m(shape: BottleShape, tilt_rad: float) -> float:
    """Height of the lowest point of the neck's rim above the base centre."""
    return shape.height_m * math.cos(tilt_rad) - shape.neck_radius_m * math.sin(tilt_rad)


def head_m(shape: BottleShape, tilt_rad: float, volume_m3: float) -> float:
    """Head of the free surface above the lip (negative: the liquid stays in)."""
    return surface_height_m(shape, tilt_rad, volume_m3) - lip_height_m(shape, tilt_rad)


def critical_tilt_deg(shape: BottleShape, volume_ml: float) -> float:
    """The tilt at which a bottle holding ``volume_ml`` starts to pour (degrees).

    Solved exactly (bisection on the quadrature, not the table): the volume below the lip's
    height equals the volume held.
    """
    v = volume_ml / ML_PER_M3
    if v >= shape.capacity_m3:
        return 0.0
    if v <= 0.0:
        return 180.0
    lo, hi = 0.0, math.pi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        below_lip = float(volume_below_m3(shape, mid, lip_height_m(shape, mid)))
        if below_lip > v:
            lo = mid  # the lip still holds more than the bottle has: no outflow yet
        else:
            hi = mid
    return math.degrees(0.5 * (lo + hi))


@lru_cache(maxsize=16)
def _onset_table(shape: BottleShape) -> tuple[float, ...]:
    """Critical tilt (deg) on the volume grid, from the surface table (for fast look-ups)."""
    table = np.asarray(_surface_table(shape))  # tilt × volume
    tilts = np.linspace(0.0, 180.0, _N_TILT)
    rad = np.radians(tilts)
    lip = shape.height_m * np.cos(rad) - shape.neck_radius_m * np.sin(rad)
    head = table - lip[:, None]
    out = []
    for j in range(_N_VOLUME):
        col = head[:, j]
        above = np.nonzero(col > 0.0)[0]
        if len(above) == 0:
            out.append(180.0)
            continue
        i = int(above[0])
        if i == 0:
            out.append(0.0)
            continue
        a, b = col[i - 1], col[i]
        out.append(float(tilts[i - 1] + (tilts[i] - tilts[i - 1]) * (-a) / (b - a)))
    return tuple(out)


def pour_onset_deg(shape: BottleShape, volume_ml: float) -> float:
    """:func:`critical_tilt_deg` from a table: fast, within a few tenths of a degree."""
    table = _onset_table(shape)
    f = min(max(volume_ml / shape.capacity_ml, 0.0), 1.0) * (_N_VOLUME - 1)
    j = min(int(f), _N_VOLUME - 2)
    return table[j] + (f - j) * (table[j + 1] - table[j])


def outflow_m3_s(head: float, neck_radius_m: float, discharge_coefficient: float = 0.6,
                 gravity: float = GRAVITY_M_S2) -> float:
    """Torricelli: ``C_d · π r_n² · √(2 g Δh)`` for a positive head, else 0 (m³/s)."""
    if head <= 0.0:
        return 0.0
    return discharge_coefficient * math.pi * neck_radius_m**2 * math.sqrt(2.0 * gravity * head)


def ballistic_landing(start: Vec3, velocity: Vec3, plane_z: float,
                      gravity: float = GRAVITY_M_S2) -> tuple[float, float] | None:
    """Where a particle thrown from ``start`` with ``velocity`` crosses ``z = plane_z`` going down.

    Solves ``z0 + v_z t − ½ g t² = plane_z`` for the positive root; ``None`` when ``start`` is
    below the plane (it never comes down through it).
    """
    drop = start[2] - plane_z
    if drop < 0.0:
        return None
    vz = velocity[2]
    t = (vz + math.sqrt(vz * vz + 2.0 * gravity * drop)) / gravity
    return (start[0] + velocity[0] * t, start[1] + velocity[1] * t)


# --- the model ------------------------------------------------------------------------------


class LiquidModel:
    """The liquid in one bottle and the cups it may land in, stepped with the bottle's pose.

    ``cup`` is the cup poured into; ``others`` are further cups (the ones not meant), whose
    volumes are counted apart; ``cup=None`` models a vessel carried with nothing to pour into
    (a full cup: its opening is its whole top, ``neck_radius_m = radius_m``), where whatever
    leaves it is spilled.

    State after each :meth:`step` (read the attributes): ``in_bottle_ml``, ``poured_ml`` (in
    the cup), ``other_ml`` (in each of the other cups), ``spilled_ml`` (missed every cup or
    overflowed), ``flow_ml_s`` (leaving the bottle this step), ``head_m`` (surface above the
    lip; negative while nothing pours), ``tilt_deg``, ``landing`` (where the stream crosses
    the rim plane, or ``None``) and ``into_cup``.
    """

    __slots__ = (
        "_cap",
        "_cup_cap_ml",
        "_k",
        "_table",
        "base_offset",
        "cup",
        "discharge_coefficient",
        "flow_ml_s",
        "gravity",
        "head_m",
        "in_bottle_ml",
        "into_cup",
        "landing",
        "left_ml",
        "other_ml",
        "others",
        "poured_ml",
        "shape",
        "spilled_ml",
        "tilt_deg",
        "volume_m3",
    )

    def __init__(self, shape: BottleShape, fill_ml: float, cup: CupOpening | None, *,
                 discharge_coefficient: float = 0.6, gravity: float = GRAVITY_M_S2,
                 base_offset: Vec3 | None = None, others: tuple[CupOpening, ...] = ()) -> None:
        if not 0.0 <= fill_ml <= shape.capacity_ml * (1 + 1e-9):
            raise LiquidError(f"fill {fill_ml:g} ml is outside [0, {shape.capacity_ml:.0f}] ml")
        for c in (cup, *others):
            if c is not None and (c.radius_m <= 0 or c.height_m <= 0):
                raise LiquidError("cup radius and height must be positive")
        if not 0.0 < discharge_coefficient <= 1.0:
            raise LiquidError("discharge coefficient must be in (0, 1]")
        self.shape = shape
        self.cup = cup
        self.discharge_coefficient = discharge_coefficient
        self.gravity = gravity
        self.base_offset: Vec3 = base_offset if base_offset is not None else (
            0.0, 0.0, -0.5 * shape.height_m)
        self._table = _surface_table(shape)
        self._cap = shape.capacity_m3
        self._k = discharge_coefficient * math.pi * shape.neck_radius_m**2
        self._cup_cap_ml = cup.capacity_ml if cup is not None else 0.0
        self.others = others
        self.other_ml = [0.0] * len(others)
        self.volume_m3 = min(fill_ml / ML_PER_M3, self._cap)
        self.in_bottle_ml = self.volume_m3 * ML_PER_M3
        self.poured_ml = 0.0
        self.spilled_ml = 0.0
        self.left_ml = 0.0
        self.flow_ml_s = 0.0
        # Upright until told otherwise (:meth:`look`).
        self.head_m = self.volume_m3 / (math.pi * shape.radius_m**2) - shape.height_m
        self.tilt_deg = 0.0
        self.landing: tuple[float, float] | None = None
        self.into_cup = False

    def look(self, bottle_pose: Pose) -> None:
        """Update ``tilt_deg`` and ``head_m`` for the bottle at ``bottle_pose``; nothing flows."""
        self.step(bottle_pose, 0.0)

    def step(self, bottle_pose: Pose, dt: float) -> None:
        """Advance by ``dt`` seconds with the bottle at ``bottle_pose`` (world frame)."""
        w, x, y, z = bottle_pose.quat
        # Bottle axis (body z) in the world.
        ax = 2.0 * (x * z + w * y)
        ay = 2.0 * (y * z - w * x)
        az = 1.0 - 2.0 * (x * x + y * y)
        az = 1.0 if az > 1.0 else (-1.0 if az < -1.0 else az)
        tilt = math.acos(az)
        self.tilt_deg = tilt * (180.0 / math.pi)
        shape = self.shape
        sin_t = math.sqrt(max(0.0, 1.0 - az * az))
        lip_h = shape.height_m * az - shape.neck_radius_m * sin_t
        if self.volume_m3 <= 0.0:
            self.head_m = -shape.height_m
        else:
            surf = _interp_surface(self._table, tilt, self.volume_m3 / self._cap)
            self.head_m = surf - lip_h
        if self.head_m <= 1e-7 or self.volume_m3 <= 0.0 or dt <= 0.0:
            self.flow_ml_s = 0.0
            self.landing = None
            self.into_cup = False
            return
        speed = math.sqrt(2.0 * self.gravity * self.head_m)
        q = self._k * speed
        dv = q * dt
        if dv > self.volume_m3:
            dv = self.volume_m3
        self.volume_m3 -= dv
        ml = dv * ML_PER_M3
        self.in_bottle_ml = self.volume_m3 * ML_PER_M3
        self.flow_ml_s = ml / dt
        self.left_ml += ml
        # Lip: neck centre plus r_n along the downhill direction in the neck's plane,
        # b = (−ẑ + (ẑ·a) a) / sin θ (upside down, any point of the rim is lowest).
        if sin_t > 1e-9:
            bx = az * ax / sin_t
            by = az * ay / sin_t
            bz = (az * az - 1.0) / sin_t
        else:
            bx = by = bz = 0.0
        base = self.base_offset
        p = bottle_pose.position
        # neck centre = origin + R(q)·(base + H·ẑ_body) = origin + R(q)·base + H·a
        tx = 2.0 * (y * base[2] - z * base[1])
        ty = 2.0 * (z * base[0] - x * base[2])
        tz = 2.0 * (x * base[1] - y * base[0])
        bw = (base[0] + w * tx + (y * tz - z * ty),
              base[1] + w * ty + (z * tx - x * tz),
              base[2] + w * tz + (x * ty - y * tx))
        hgt = shape.height_m
        rn = shape.neck_radius_m
        lip = (p[0] + bw[0] + hgt * ax + rn * bx,
               p[1] + bw[1] + hgt * ay + rn * by,
               p[2] + bw[2] + hgt * az + rn * bz)
        cup = self.cup
        if cup is None:
            self.landing = None
            self.into_cup = False
            self.spilled_ml += ml
            return
        vel = (speed * ax, speed * ay, speed * az)
        inside, land = _lands_in(cup, lip, vel, self.gravity)
        self.landing = land
        self.into_cup = inside
        if not inside and self.others:
            for i, other in enumerate(self.others):
                if _lands_in(other, lip, vel, self.gravity)[0]:
                    room = other.capacity_ml - self.other_ml[i]
                    self.other_ml[i] += min(ml, max(room, 0.0))
                    self.spilled_ml += ml - min(ml, max(room, 0.0))
                    return
        if inside:
            room = self._cup_cap_ml - self.poured_ml
            if ml <= room:
                self.poured_ml += ml
            else:
                self.poured_ml += max(room, 0.0)
                self.spilled_ml += ml - max(room, 0.0)
        else:
            self.spilled_ml += ml

    def snapshot(self) -> dict[str, float | bool | list[float] | None]:
        """The state as plain data (recordings, reports)."""
        return {
            "in_bottle_ml": self.in_bottle_ml,
            "poured_ml": self.poured_ml,
            "spilled_ml": self.spilled_ml,
            **({"other_ml": list(self.other_ml)} if self.others else {}),
            "flow_ml_s": self.flow_ml_s,
            "head_m": self.head_m,
            "tilt_deg": self.tilt_deg,
            "into_cup": self.into_cup,
            "landing": None if self.landing is None else list(self.landing),
        }


def _lands_in(cup: CupOpening, lip: Vec3, velocity: Vec3,
              gravity: float) -> tuple[bool, tuple[float, float] | None]:
    """Whether a stream leaving ``lip`` with ``velocity`` goes into ``cup``, and where it
    crosses the cup's rim plane (``None`` when the lip is below it)."""
    c = cup.rim_centre
    r2 = cup.radius_m * cup.radius_m
    land = ballistic_landing(lip, velocity, c[2], gravity)
    if land is not None:
        dx, dy = land[0] - c[0], land[1] - c[1]
        return dx * dx + dy * dy < r2, land
    dx, dy = lip[0] - c[0], lip[1] - c[1]
    return dx * dx + dy * dy < r2 and lip[2] > c[2] - cup.height_m, None


def stream_points(liquid: LiquidModel, bottle_pose: Pose, floor_z: float,
                  n: int = 16) -> list[Vec3]:
    """Points along the liquid's stream (ballistic, from the bottle's lip), for drawing.

    Empty when nothing flows. The stream leaves the lowest point of the neck along the
    bottle's axis at Torricelli's speed ``sqrt(2 g head)`` (the model's assumptions) and is
    followed down to the cup's rim plane when it goes into the cup, else to ``floor_z``.
    """
    if liquid.flow_ml_s <= 0.0 or liquid.head_m <= 0.0:
        return []
    a = quat_up(bottle_pose.quat)
    sin_t = math.sqrt(max(0.0, 1.0 - a[2] * a[2]))
    if sin_t > 1e-9:
        down = (a[2] * a[0] / sin_t, a[2] * a[1] / sin_t, (a[2] * a[2] - 1.0) / sin_t)
    else:
        down = (0.0, 0.0, 0.0)
    base = liquid.base_offset
    neck = pose_transform_point(bottle_pose,
                                (base[0], base[1], base[2] + liquid.shape.height_m))
    rn = liquid.shape.neck_radius_m
    lip = (neck[0] + rn * down[0], neck[1] + rn * down[1], neck[2] + rn * down[2])
    speed = math.sqrt(2.0 * liquid.gravity * liquid.head_m)
    v = (speed * a[0], speed * a[1], speed * a[2])
    cup = liquid.cup
    end_z = cup.rim_centre[2] - 0.01 if liquid.into_cup and cup is not None else floor_z
    drop = lip[2] - end_z
    if drop <= 0.0:
        return [lip]
    g = liquid.gravity
    t_end = (v[2] + math.sqrt(v[2] * v[2] + 2.0 * g * drop)) / g
    return [(lip[0] + v[0] * t, lip[1] + v[1] * t, lip[2] + v[2] * t - 0.5 * g * t * t)
            for t in (t_end * k / (n - 1) for k in range(n))]
