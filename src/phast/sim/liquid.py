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

from phast.arith.liquid import (
    LIQUID,
    LIQUID_STATE,
    MAX_OTHER_CUPS,
    N_TILT,
    N_VOLUME,
    TILT_STEP_DEG,
    lands_in,
    liquid_step,
    onset_deg,
    surface_height,
)
from phast.geometry import Pose, Vec3, pose_transform_point, quat_up

GRAVITY_M_S2 = 9.81
ML_PER_M3 = 1e6
_TILT_STEP_DEG = TILT_STEP_DEG
_N_TILT = N_TILT
_N_VOLUME = N_VOLUME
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


@lru_cache(maxsize=16)
def surface_table_flat(shape: BottleShape) -> list[float]:
    """The surface table, row-major (tilt × volume) in one list: what
    :func:`phast.arith.liquid.surface_height` reads (a copy is made per call site that
    writes nothing, so the cached list is shared)."""
    return [h for row in _surface_table(shape) for h in row]


def surface_height_m(shape: BottleShape, tilt_rad: float, volume_m3: float) -> float:
    """Height of the free surface above the base centre, from the tabulated geometry."""
    return surface_height(surface_table_flat(shape), 0, tilt_rad, volume_m3 / shape.capacity_m3)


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
def onset_table(shape: BottleShape) -> tuple[float, ...]:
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
    return onset_deg(onset_table(shape), 0, volume_ml, shape.capacity_ml)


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
    _, landed, x, y = lands_in(0.0, 0.0, plane_z, 0.0, 0.0, start[0], start[1], start[2],
                               velocity[0], velocity[1], velocity[2], gravity)
    return (x, y) if landed else None


# --- the model ------------------------------------------------------------------------------


class LiquidModel:
    """The liquid in one bottle and the cups it may land in, stepped with the bottle's pose.

    ``cup`` is the cup poured into; ``others`` are further cups (the ones not meant), whose
    volumes are counted apart; ``cup=None`` models a vessel carried with nothing to pour into
    (a full cup: its opening is its whole top, ``neck_radius_m = radius_m``), where whatever
    leaves it is spilled.

    The model owns its constants (:attr:`params`, a :data:`~phast.arith.liquid.LIQUID`
    record) and its state (:attr:`state`, a :data:`~phast.arith.liquid.LIQUID_STATE`
    record); :meth:`step` is :func:`phast.arith.liquid.liquid_step`, the batch kernels'
    arithmetic too. State after each step: ``in_bottle_ml``, ``poured_ml`` (in the cup),
    ``other_ml`` (in each of the other cups), ``spilled_ml`` (missed every cup or
    overflowed), ``flow_ml_s`` (leaving the bottle this step), ``head_m`` (surface above the
    lip; negative while nothing pours), ``tilt_deg``, ``landing`` (where the stream crosses
    the rim plane, or ``None``) and ``into_cup``.
    """

    __slots__ = ("base_offset", "cup", "discharge_coefficient", "gravity", "others", "params",
                 "shape", "state", "table")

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
        if len(others) > MAX_OTHER_CUPS:
            raise LiquidError(f"the liquid counts at most {MAX_OTHER_CUPS} other cups, got "
                              f"{len(others)}")
        self.shape = shape
        self.cup = cup
        self.discharge_coefficient = discharge_coefficient
        self.gravity = gravity
        self.base_offset: Vec3 = base_offset if base_offset is not None else (
            0.0, 0.0, -0.5 * shape.height_m)
        self.others = others
        self.table = surface_table_flat(shape)
        cap = shape.capacity_m3
        p = LIQUID.new(
            bottle_h=shape.height_m, neck_r=shape.neck_radius_m, capacity_m3=cap,
            outflow_k=discharge_coefficient * math.pi * shape.neck_radius_m**2,
            base_offset=list(self.base_offset), gravity=gravity, surface_at=0,
            has_cup=int(cup is not None), n_others=len(others))
        if cup is not None:
            p.cup_rim = list(cup.rim_centre)
            p.cup_r = cup.radius_m
            p.cup_h = cup.height_m
            p.cup_capacity_ml = cup.capacity_ml
        for i, other in enumerate(others):
            p.other_rim[i] = list(other.rim_centre)
            p.other_r[i] = other.radius_m
            p.other_h[i] = other.height_m
            p.other_capacity_ml[i] = other.capacity_ml
        self.params = p
        volume = min(fill_ml / ML_PER_M3, cap)
        # Upright until told otherwise (:meth:`look`).
        self.state = LIQUID_STATE.new(
            volume_m3=volume, in_bottle_ml=volume * ML_PER_M3,
            head_m=volume / (math.pi * shape.radius_m**2) - shape.height_m)

    def look(self, bottle_pose: Pose) -> None:
        """Update ``tilt_deg`` and ``head_m`` for the bottle at ``bottle_pose``; nothing flows."""
        liquid_step(self.params, self.state, bottle_pose, 0.0, self.table)

    def step(self, bottle_pose: Pose, dt: float) -> None:
        """Advance by ``dt`` seconds with the bottle at ``bottle_pose`` (world frame)."""
        liquid_step(self.params, self.state, bottle_pose, dt, self.table)

    # --- the state, by name -------------------------------------------------------------
    @property
    def volume_m3(self) -> float:
        return float(self.state.volume_m3)

    @property
    def in_bottle_ml(self) -> float:
        return float(self.state.in_bottle_ml)

    @property
    def poured_ml(self) -> float:
        return float(self.state.poured_ml)

    @property
    def spilled_ml(self) -> float:
        return float(self.state.spilled_ml)

    @property
    def left_ml(self) -> float:
        return float(self.state.left_ml)

    @property
    def flow_ml_s(self) -> float:
        return float(self.state.flow_ml_s)

    @property
    def head_m(self) -> float:
        return float(self.state.head_m)

    @property
    def tilt_deg(self) -> float:
        return float(self.state.tilt_deg)

    @property
    def into_cup(self) -> bool:
        return bool(self.state.into_cup)

    @property
    def landing(self) -> tuple[float, float] | None:
        s = self.state
        return (float(s.landing[0]), float(s.landing[1])) if s.has_landing else None

    @property
    def other_ml(self) -> list[float]:
        return [float(v) for v in self.state.other_ml[:len(self.others)]]

    def snapshot(self) -> dict[str, float | bool | list[float] | None]:
        """The state as plain data (recordings, reports)."""
        return {
            "in_bottle_ml": self.in_bottle_ml,
            "poured_ml": self.poured_ml,
            "spilled_ml": self.spilled_ml,
            **({"other_ml": self.other_ml} if self.others else {}),
            "flow_ml_s": self.flow_ml_s,
            "head_m": self.head_m,
            "tilt_deg": self.tilt_deg,
            "into_cup": self.into_cup,
            "landing": None if self.landing is None else list(self.landing),
        }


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
