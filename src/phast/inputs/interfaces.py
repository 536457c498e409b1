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

:class:`ModalInterface` (a 3-axis joystick with a mode button: direct teleoperation; the
``modal`` interface, ``modal-hand`` with rotation in the hand's frame like the JACO's, and
``modal-auto``, whose mode the system switches: Herlant, Holladay & Srinivasa, HRI 2016)
    The axes command either translation (``v / v_full``) or rotation
    (``(tilt · (ẑ × toward) + lean) / ω_full``), never both; the sample has 6 components,
    the inactive half zero. The operator switches mode when the other mode's demand clearly
    dominates (by 1.5×, and at least 0.1 of full deflection). A switch takes
    :data:`SWITCH_TIME_S` with no motion input (the hand leaves the stick for the button);
    switches are counted. Mode switching is a large part of the effort of such interfaces:
    Herlant, Holladay and Srinivasa (HRI 2016) measured about 17 % of task time spent on it
    with the Kinova JACO joystick. A virtual participant's switches take a lognormal time,
    sometimes do not take (``wrong_mode_p``: the operator switches again) and sometimes
    happen unmeant (:meth:`ModalInterface.spurious`); the draws come from the operator
    (:meth:`ModalInterface.set_draws`). With ``modal-hand`` the rotation axes are about the
    controlled object's own axes (the operator turns its world-frame wish into them). With
    ``modal-auto`` the system switches at the moment the operator would want it, at once,
    never wrongly (an optimistic model of automatic mode switching: a perfect predictor);
    those switches are not the operator's and are not counted.

:class:`SixAxisInterface` (``six``: simultaneous 6-D velocity, the standard of intracortical
BCIs, Collinger et al., Lancet 2013)
    Translation ``v / v_full`` and rotation ``(tilt · (ẑ × toward) + lean) / ω_full`` at once,
    each saturated to unit length; no modes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from phast.geometry import Quat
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
    mode = TRANSLATE
    switch_s = 0.0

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
                 dominance: float = 1.5, min_demand: float = 0.1, *,
                 orientation: Callable[[], Quat] | None = None, auto: bool = False) -> None:
        self.k_v = 1.0 / speed_m_s
        self.k_w = 1.0 / rate_rad_s
        self.switch_time_s = switch_time_s
        self.dominance = dominance
        self.min_demand = min_demand
        self.orientation = orientation
        self.auto = auto
        self._durations: Sequence[float] = ()
        self._wrong: Sequence[bool] = ()
        self.reset()

    def reset(self) -> None:
        self.mode = TRANSLATE
        self.mode_switches = 0
        self.auto_switches = 0
        self.spurious_switches = 0
        self.switch_s = 0.0
        self._switch_until = -math.inf
        self._next = TRANSLATE
        self._i = 0

    def set_draws(self, durations: Sequence[float], wrong: Sequence[bool]) -> None:
        """The durations (s) of the trial's switches, in order, and whether each fails to take
        (used in turn; when they run out, the fixed ``switch_time_s`` and no failures)."""
        self._durations = durations
        self._wrong = wrong

    def spurious(self, t: float) -> None:
        """An unmeant switch at ``t`` (a false press or a misdecoded click): the mode flips at
        once; the operator notices when it next wants motion."""
        if t < self._switch_until:
            return
        self._next = self.mode = ROTATE if self.mode == TRANSLATE else TRANSLATE
        self.spurious_switches += 1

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
        if self.orientation is not None:
            rw = _to_body(self.orientation(), rw)
        dv = math.sqrt(tv[0] ** 2 + tv[1] ** 2 + tv[2] ** 2)
        dr = math.sqrt(rw[0] ** 2 + rw[1] ** 2 + rw[2] ** 2)
        other = dr if self.mode == TRANSLATE else dv
        here = dv if self.mode == TRANSLATE else dr
        if other > self.min_demand and other > self.dominance * here:
            target = ROTATE if self.mode == TRANSLATE else TRANSLATE
            if self.auto:
                self.mode = self._next = target
                self.auto_switches += 1
            else:
                i = self._i
                self._i = i + 1
                took = not (i < len(self._wrong) and self._wrong[i])
                duration = self._durations[i] if i < len(self._durations) else self.switch_time_s
                self._next = target if took else self.mode
                self._switch_until = t + duration
                self.switch_s += duration
                self.mode_switches += 1
                return None
        return _saturate(*(tv if self.mode == TRANSLATE else rw))

    def sample(self, axes: tuple[float, float, float]) -> tuple[float, ...]:
        if self.mode == TRANSLATE:
            return (axes[0], axes[1], axes[2], 0.0, 0.0, 0.0)
        return (0.0, 0.0, 0.0, axes[0], axes[1], axes[2])


class SixAxisInterface:
    """Simultaneous 6-D velocity: translation and rotation at once (see the module doc).

    The three noisy axes an operator model produces are the translation; the rotation is
    sent as meant, with the same relative noise applied by :meth:`sample` (the decoder's
    noise is per axis and the operator adds it to the first three; the rotation axes get the
    same noise pattern scaled by their own magnitude, so no dimension is noise-free)."""

    dims = 6
    mode = TRANSLATE
    mode_switches = 0
    switch_s = 0.0

    def __init__(self, speed_m_s: float = NOMINAL_SPEED_M_S,
                 rate_rad_s: float = _NOMINAL_RATE_RAD_S) -> None:
        self.k_v = 1.0 / speed_m_s
        self.k_w = 1.0 / rate_rad_s
        self._rw = (0.0, 0.0, 0.0)
        self._tv = (0.0, 0.0, 0.0)

    def reset(self) -> None:
        self._rw = (0.0, 0.0, 0.0)
        self._tv = (0.0, 0.0, 0.0)

    def axes(self, intent: Intent, t: float) -> tuple[float, float, float] | None:
        kv = self.k_v
        v = intent.v
        h = intent.toward
        kw = self.k_w
        lean = intent.lean
        self._tv = _saturate(v[0] * kv, v[1] * kv, v[2] * kv)
        self._rw = _saturate((-h[1] * intent.tilt + lean[0]) * kw,
                             (h[0] * intent.tilt + lean[1]) * kw, lean[2] * kw)
        # The noise is added to what is returned: the larger of the two commands, so that the
        # decoder's noise is in proportion whichever dominates.
        return self._tv if _norm(self._tv) >= _norm(self._rw) else self._rw

    def sample(self, axes: tuple[float, float, float]) -> tuple[float, ...]:
        tv, rw = self._tv, self._rw
        if _norm(tv) >= _norm(rw):
            e = (axes[0] - tv[0], axes[1] - tv[1], axes[2] - tv[2])
            return (axes[0], axes[1], axes[2], _clip(rw[0] + e[0]), _clip(rw[1] + e[1]),
                    _clip(rw[2] + e[2]))
        e = (axes[0] - rw[0], axes[1] - rw[1], axes[2] - rw[2])
        return (_clip(tv[0] + e[0]), _clip(tv[1] + e[1]), _clip(tv[2] + e[2]),
                axes[0], axes[1], axes[2])


def _norm(a: tuple[float, float, float]) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def _clip(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def _to_body(q: Quat, v: tuple[float, float, float]) -> tuple[float, float, float]:
    """``v`` (world frame) in the frame of orientation ``q``: ``R(q)ᵀ v``."""
    w, x, y, z = q
    # R^T v = rotate v by the conjugate quaternion.
    x, y, z = -x, -y, -z
    vx, vy, vz = v
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


InputInterface = AssistedInterface | ModalInterface | SixAxisInterface
INTERFACES = ("assisted", "modal", "modal-hand", "modal-auto", "six")
"""The input interfaces a controller may ask for (:attr:`phast.controller.Controller.interface`)."""


def make_interface(interface: str, orientation: Callable[[], Quat] | None = None) -> InputInterface:
    """The interface an operator drives for a controller's ``interface``; ``orientation``
    gives the controlled object's orientation now (for the hand-frame interfaces)."""
    if interface == "assisted":
        return AssistedInterface()
    if interface == "modal":
        return ModalInterface()
    if interface == "modal-hand":
        return ModalInterface(orientation=orientation)
    if interface == "modal-auto":
        return ModalInterface(orientation=orientation, auto=True)
    if interface == "six":
        return SixAxisInterface()
    raise ValueError(f"unknown input interface {interface!r} ({', '.join(INTERFACES)})")
