"""What a device is: something a person holds, read once per tick into a :class:`DeviceSample`.

Every device kind (a gamepad through SDL, a SpaceMouse through HID, the keyboard, and kinds
registered by others) subclasses :class:`Device` and implements one method, :meth:`Device._poll`,
which returns the driver's current reading as a :class:`RawReading` (or ``None`` when nothing
new arrived). :meth:`Device.read` turns that reading into a sample, the same way for every kind:

1. **Connection.** A reading with ``connected=False`` becomes a sample with ``connected=False``,
   zero axes and no buttons; the first one after a connected reading counts as a *dropout*
   (``DeviceStats.dropouts``), the first connected reading after it as a *reconnect*.
2. **Validation.** Every raw axis the mapping uses (and every axis of a stick it belongs to)
   must be finite and within ``±raw_limit`` (the kind's largest plausible driver value,
   :attr:`Device.raw_limit`); a reading that is not is **rejected**: the sample carries
   ``fault=Fault.REJECTED`` and zero axes, and ``DeviceStats.rejected`` counts it. Values between
   1 and ``raw_limit`` are clipped to ±1 (a stick pushed into its gate's corner).
3. **Mapping.** The valid reading goes through the kind's :class:`~phast.devices.mapping.Mapping`
   (deadzone, expo, axis order, inversion, scale; see :mod:`phast.devices.mapping`), which gives
   the six axes ``ux uy uz wx wy wz`` in [-1, 1] in the world frame (x forward, y left, z up) and
   the pressed buttons by name (``mode``, ``clutch``, ``stop``, ...).
4. **Stuck input.** A reading that has not changed at all for ``stuck_s`` seconds while an axis
   is deflected past the deadzone but not saturated is **stuck** (a wireless link that stalled
   keeps reporting its last values; a person's hand is never that still): the sample carries
   ``fault=Fault.STUCK`` and zero axes until the reading changes; ``DeviceStats.stuck`` counts
   such samples. Saturated axes are exempt: a person may hold a stick against its stop.

A sample whose ``ok`` is False must make the runtime hold the robot; the counters in
:meth:`Device.stats` are what a trial's summary shows.

A device is used from one thread: ``read()`` polls the driver (no background thread unless a
kind documents one) and is cheap enough to call at 500 Hz.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from types import TracebackType
from typing import Any, ClassVar, NamedTuple

from phast.devices.errors import DeviceError
from phast.devices.mapping import AXIS_NAMES, CompiledMapping, Mapping

Clock = Callable[[], float]
"""Monotonic seconds (``time.monotonic`` unless a test gives another)."""

ZERO_AXES: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
NO_BUTTONS: frozenset[str] = frozenset()

_SATURATED = 0.99
"""A normalised raw value at least this large counts as saturated (exempt from stuck checks)."""


class Fault(StrEnum):
    """Why a connected device's sample must not move the robot."""

    NONE = ""
    REJECTED = "rejected"
    """The driver gave a non-finite or out-of-range value."""
    STUCK = "stuck"
    """The reading froze while deflected (see the module docstring)."""


@dataclass(frozen=True, slots=True)
class DeviceSample:
    """One reading of a device after its mapping.

    ``t`` is monotonic seconds; ``axes`` are ``ux uy uz wx wy wz``, each in [-1, 1], in the
    world frame (x forward, y left, z up; linear then angular); ``buttons`` are the names of the
    mapped buttons held now. ``fault`` tells why a connected device's sample must not move the
    robot (its axes are then zero).
    """

    t: float
    axes: tuple[float, ...]
    buttons: frozenset[str]
    connected: bool
    fault: Fault = Fault.NONE

    @property
    def ok(self) -> bool:
        """Connected and without fault: the robot may move on it."""
        return self.connected and self.fault is Fault.NONE


@dataclass(frozen=True, slots=True)
class DeviceInfo:
    """What a device offers, as ``phast devices`` lists it.

    ``spec`` opens it again (``gamepad:0``); ``axes`` and ``buttons`` are the device's own names,
    the ones a ``[device]`` mapping refers to.
    """

    spec: str
    kind: str
    name: str
    axes: tuple[str, ...]
    buttons: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        return {"spec": self.spec, "kind": self.kind, "name": self.name,
                "axes": list(self.axes), "buttons": list(self.buttons)}


@dataclass(frozen=True, slots=True)
class DeviceStats:
    """A device's counters since it was opened (what a trial's summary shows).

    ``samples`` good samples delivered; ``rejected`` readings with non-finite or out-of-range
    values; ``stuck`` samples held back because the reading froze; ``dropouts`` times the device
    went away; ``reconnects`` times it came back; ``disconnected_reads`` reads while it was away;
    ``last_input_t`` the monotonic time the reading last changed (None: it never sent anything).
    """

    samples: int = 0
    rejected: int = 0
    stuck: int = 0
    dropouts: int = 0
    reconnects: int = 0
    disconnected_reads: int = 0
    last_input_t: float | None = None

    def to_json(self) -> dict[str, Any]:
        return {"samples": self.samples, "rejected": self.rejected, "stuck": self.stuck,
                "dropouts": self.dropouts, "reconnects": self.reconnects,
                "disconnected_reads": self.disconnected_reads, "last_input_t": self.last_input_t}


class RawReading(NamedTuple):
    """A driver's reading: axes in the device's order, normalised by the kind to about [-1, 1]
    (a value beyond ±1 up to :attr:`Device.raw_limit` is saturation); ``buttons`` a bit mask,
    bit ``i`` for the device's button ``i`` (the order of :attr:`DeviceInfo.buttons`); ``t`` the
    monotonic time of the reading, or None for "now"."""

    axes: Sequence[float]
    buttons: int
    connected: bool = True
    t: float | None = None


DISCONNECTED = RawReading((), 0, False)
"""The reading of a device that is not there."""


class Device(ABC):
    """Base of every device kind (see the module docstring for what :meth:`read` does).

    A subclass sets :attr:`info` (through ``super().__init__``), implements :meth:`_poll` and,
    if it holds resources, :meth:`_close`. When a different physical device takes over (a
    gamepad plugged in after another was unplugged) it calls :meth:`_rebind` with the new info.
    """

    kind: ClassVar[str] = ""
    raw_limit: ClassVar[float] = 1.0
    """The largest plausible magnitude of a normalised raw value; beyond it a reading is
    rejected."""

    def __init__(self, info: DeviceInfo, mapping: Mapping, *, clock: Clock = time.monotonic) -> None:
        self.info = info
        self.mapping = mapping
        self.clock = clock
        self.notes: list[str] = []
        """Things the user should know about this device (shown by the command line)."""
        self._compiled: CompiledMapping = mapping.compile(info.axes, info.buttons, device=info.name)
        self._closed = False
        self._connected = True
        self._samples = 0
        self._rejected = 0
        self._stuck = 0
        self._dropouts = 0
        self._reconnects = 0
        self._disconnected_reads = 0
        self._last_axes: Sequence[float] | None = None
        self._last_buttons = -1
        self._changed_t = -math.inf
        self._last_input_t: float | None = None
        self._button_sets: dict[int, frozenset[str]] = {}

    # -- what a kind implements ---------------------------------------------------------------

    @abstractmethod
    def _poll(self) -> RawReading | None:
        """The driver's current reading, :data:`DISCONNECTED`, or None when nothing is new."""

    def _close(self) -> None:  # noqa: B027 (a kind without resources needs no override)
        """Release the driver's resources (called once)."""

    # -- helpers for kinds --------------------------------------------------------------------

    @property
    def used_axes(self) -> tuple[int, ...]:
        """Indices of the device axes the mapping reads (a kind may read only these)."""
        return self._compiled.checked

    @property
    def used_buttons(self) -> tuple[int, ...]:
        """Indices of the device buttons the mapping reads (a kind may read only these)."""
        return tuple(bit for _, bit in self._compiled.buttons)

    def _rebind(self, info: DeviceInfo, mapping: Mapping | None = None) -> None:
        """Another physical device of this kind takes over; recompile the mapping (or the new
        ``mapping``) for it.

        Raises :class:`~phast.devices.mapping.MappingError` if the mapping does not fit it.
        """
        mapping = self.mapping if mapping is None else mapping
        compiled = mapping.compile(info.axes, info.buttons, device=info.name)
        self.info = info
        self.mapping = mapping
        self._compiled = compiled
        self._button_sets = {}
        self._last_axes = None

    # -- the public API -----------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        """Whether the last read found the device there."""
        return self._connected

    def read(self) -> DeviceSample | None:
        """The device's sample now, or None when nothing new arrived (see the module docstring)."""
        if self._closed:
            raise DeviceError(f"{self.info.spec} is closed")
        raw = self._poll()
        if raw is None:
            return None
        t = self.clock() if raw.t is None else raw.t
        if not raw.connected:
            if self._connected:
                self._connected = False
                self._dropouts += 1
            self._disconnected_reads += 1
            return DeviceSample(t, ZERO_AXES, NO_BUTTONS, False)
        if not self._connected:
            self._connected = True
            self._reconnects += 1
            self._last_axes = None
        cm = self._compiled
        values = raw.axes
        limit = self.raw_limit
        try:
            for i in cm.checked:
                v = values[i]
                if not -limit <= v <= limit:  # False for NaN too
                    self._rejected += 1
                    return DeviceSample(t, ZERO_AXES, self._pressed(raw.buttons), True, Fault.REJECTED)
        except (IndexError, TypeError):
            self._rejected += 1
            return DeviceSample(t, ZERO_AXES, NO_BUTTONS, True, Fault.REJECTED)
        buttons = self._pressed(raw.buttons)
        axes = cm.apply(values)
        if values != self._last_axes or raw.buttons != self._last_buttons:
            self._last_axes = values
            self._last_buttons = raw.buttons
            self._changed_t = t
            self._last_input_t = t
        elif cm.stuck_s > 0.0 and t - self._changed_t > cm.stuck_s and self._deflected(values):
            self._stuck += 1
            return DeviceSample(t, ZERO_AXES, buttons, True, Fault.STUCK)
        self._samples += 1
        return DeviceSample(t, axes, buttons, True)

    def stats(self) -> DeviceStats:
        """The counters since the device was opened."""
        return DeviceStats(self._samples, self._rejected, self._stuck, self._dropouts,
                           self._reconnects, self._disconnected_reads, self._last_input_t)

    def close(self) -> None:
        """Release the device (idempotent)."""
        if not self._closed:
            self._closed = True
            self._close()

    def __enter__(self) -> Device:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- internals ----------------------------------------------------------------------------

    def _pressed(self, mask: int) -> frozenset[str]:
        key = mask & self._compiled.button_mask
        got = self._button_sets.get(key)
        if got is None:
            got = frozenset(name for name, bit in self._compiled.buttons if mask >> bit & 1)
            self._button_sets[key] = got
        return got

    def _deflected(self, values: Sequence[float]) -> bool:
        """Some used axis is past the deadzone but not saturated (a frozen reading is suspect)."""
        dz = self._compiled.deadzone
        return any(dz < abs(values[i]) < _SATURATED for i in self._compiled.used)


__all__ = [
    "AXIS_NAMES",
    "DISCONNECTED",
    "NO_BUTTONS",
    "ZERO_AXES",
    "Clock",
    "Device",
    "DeviceError",
    "DeviceInfo",
    "DeviceSample",
    "DeviceStats",
    "Fault",
    "RawReading",
]
