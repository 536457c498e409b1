"""Input interfaces: how a simulated operator's intent becomes the components of a sample.

An operator's :class:`~phast.tasks.base.Intent` is what it wants the controlled object to do,
in the world frame: a linear velocity ``v`` (m/s), a tilt rate ``tilt`` (rad/s; positive tips
the object's top towards the target), a small correcting rotation ``lean`` (rad/s,
world-frame rotation vector) and ``toward``, the horizontal unit vector from the object to the
target. An interface turns it into its three axes (normalised to [-1, 1]; full deflection is
what the operator expects to give the SCANs' nominal speeds,
:data:`~phast.palette.scans.NOMINAL_SPEED_M_S` and
:data:`~phast.palette.scans.NOMINAL_RATE_DEG_S`), and then into the sample the runtime
receives. (Real input devices are a separate matter: they produce samples themselves.)

:class:`AssistedInterface` (a 3-axis joystick for assisted controllers)
    The operator pushes where it wants the object to go, and, as such interfaces are taught
    (docs/design.md §5), pushes *towards the target* to pour and pulls back to stop:
    ``axes = v / v_full + (tilt / ω_full) · toward``. ``lean`` cannot be expressed.

:class:`ModalInterface` (a 3-axis joystick with a mode button: direct teleoperation)
    The axes command either translation (``v / v_full``) or rotation
    (``(tilt · (ẑ × toward) + lean) / ω_full``), never both; the sample has 6 components,
    the inactive half zero. The operator switches mode when the other mode's demand clearly
    dominates (by 1.5×, and at least 0.1 of full deflection). A switch takes
    :data:`SWITCH_TIME_S` with no motion input (the hand leaves the stick for the button);
    switches are counted. Mode switching is a large part of the effort of such interfaces:
    Herlant, Holladay and Srinivasa (HRI 2016) measured about 17 % of task time spent on it
    with the Kinova JACO joystick.
"""

from __future__ import annotations

import math

from phast.palette.scans import NOMINAL_RATE_DEG_S, NOMINAL_SPEED_M_S
from phast.tasks.base import Intent

_NOMINAL_RATE_RAD_S = math.radians(NOMINAL_RATE_DEG_S)
SWITCH_TIME_S = 0.5
"""Time a mode switch takes, without motion input."""

TRANSLATE, ROTATE = 0, 1


def _saturate(x: float, y: float, z: float) -> tuple[float, float, float]:
    n = math.sqrt(x * x + y * y + z * z)
    if n > 1.0:
        return (x / n, y / n, z / n)
    return (x, y, z)


class AssistedInterface:
    """3 axes; rotation intent is expressed as a push towards (or away from) the target."""

    dims = 3
    mode_switches = 0

    def __init__(self, speed_m_s: float = NOMINAL_SPEED_M_S,
                 rate_rad_s: float = _NOMINAL_RATE_RAD_S) -> None:
        self.k_v = 1.0 / speed_m_s
        self.k_w = 1.0 / rate_rad_s

    def reset(self) -> None:
        pass

    def axes(self, intent: Intent, t: float) -> tuple[float, float, float] | None:
        kv = self.k_v
        kt = intent.tilt * self.k_w
        h = intent.toward
        v = intent.v
        return _saturate(v[0] * kv + kt * h[0], v[1] * kv + kt * h[1], v[2] * kv)

    def sample(self, axes: tuple[float, float, float]) -> tuple[float, ...]:
        return axes


class ModalInterface:
    """3 axes and a mode button: translation or rotation at a time (see the module doc)."""

    dims = 6

    def __init__(self, speed_m_s: float = NOMINAL_SPEED_M_S,
                 rate_rad_s: float = _NOMINAL_RATE_RAD_S, switch_time_s: float = SWITCH_TIME_S,
                 dominance: float = 1.5, min_demand: float = 0.1) -> None:
        self.k_v = 1.0 / speed_m_s
        self.k_w = 1.0 / rate_rad_s
        self.switch_time_s = switch_time_s
        self.dominance = dominance
        self.min_demand = min_demand
        self.reset()

    def reset(self) -> None:
        self.mode = TRANSLATE
        self.mode_switches = 0
        self._switch_until = -math.inf
        self._next = TRANSLATE

    def axes(self, intent: Intent, t: float) -> tuple[float, float, float] | None:
        if t < self._switch_until:
            return None
        self.mode = self._next
        kv = self.k_v
        v = intent.v
        tv = (v[0] * kv, v[1] * kv, v[2] * kv)
        h = intent.toward
        kw = self.k_w
        lean = intent.lean
        # Tilt about ẑ × toward = (−h_y, h_x, 0) tips the top towards the target.
        rw = ((-h[1] * intent.tilt + lean[0]) * kw, (h[0] * intent.tilt + lean[1]) * kw,
              lean[2] * kw)
        dv = math.sqrt(tv[0] ** 2 + tv[1] ** 2 + tv[2] ** 2)
        dr = math.sqrt(rw[0] ** 2 + rw[1] ** 2 + rw[2] ** 2)
        other = dr if self.mode == TRANSLATE else dv
        here = dv if self.mode == TRANSLATE else dr
        if other > self.min_demand and other > self.dominance * here:
            self._next = ROTATE if self.mode == TRANSLATE else TRANSLATE
            self._switch_until = t + self.switch_time_s
            self.mode_switches += 1
            return None
        return _saturate(*(tv if self.mode == TRANSLATE else rw))

    def sample(self, axes: tuple[float, float, float]) -> tuple[float, ...]:
        if self.mode == TRANSLATE:
            return (axes[0], axes[1], axes[2], 0.0, 0.0, 0.0)
        return (0.0, 0.0, 0.0, axes[0], axes[1], axes[2])


def make_interface(interface: str) -> AssistedInterface | ModalInterface:
    """The interface an operator drives for a controller's ``interface``."""
    if interface == "assisted":
        return AssistedInterface()
    if interface == "modal":
        return ModalInterface()
    raise ValueError(f"unknown input interface {interface!r} (assisted, modal)")
