"""Device kinds by name: how ``open_device("gamepad:1")`` finds what to open.

A *spec* is ``KIND`` or ``KIND:ARG`` (``keyboard``, ``gamepad``, ``gamepad:1``, ``spacemouse``);
what ``ARG`` means is the kind's business (for gamepads and SpaceMice: the N-th connected,
counting from 0). :data:`DEVICES` names the kinds (a :class:`~phast.catalog.Catalog`, built-ins
named lazily, so that listing them imports no driver).

Adding a kind
-------------
Write a :class:`~phast.devices.base.Device` subclass that implements ``_poll()`` (return the
driver's reading as a :class:`~phast.devices.base.RawReading`, :data:`DISCONNECTED`, or None when
nothing is new), describe it with a :class:`~phast.devices.kind.DeviceKind` and name it in
:data:`DEVICES`::

    # mypackage/joy.py
    from phast.devices import DeviceKind, KindOption, Mapping

    def open_joy(arg, mapping, *, clock, topic="/joy"):
        return JoyDevice(arg, mapping, clock=clock, topic=topic)

    KIND = DeviceKind(
        name="ros2-joy", open=open_joy, description="sensor_msgs/Joy from a ROS 2 topic",
        defaults=Mapping(axes=("axis1", "axis0", "axis4", "", "", ""), invert={"uy"},
                         sticks=(("axis0", "axis1"), ("axis3", "axis4")),
                         buttons=(("mode", "button0"),), where="the defaults of ros2-joy"),
        options=(KindOption("topic", "/joy", str, "the Joy topic"),))

    # once, before devices are opened:
    from phast.devices import DEVICES
    DEVICES.add("ros2-joy", "mypackage.joy:KIND")

A kind that ships with PHAST is a module in ``phast/devices/`` and one line in the built-ins
below. The opener receives ``arg`` (the text after ``:``, or None), the
:class:`~phast.devices.mapping.Mapping` to use (the kind's defaults, or what a ``[device]``
file made of them) and keyword options: ``clock`` (every kind takes it) and the kind's declared
:class:`~phast.devices.kind.KindOption` s, which a ``[device.KIND]`` table may also set. The
kind's module should import its driver only when a device is opened or listed.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from phast.catalog import Catalog, EntryUnavailable, UnknownName
from phast.devices.base import Device, DeviceInfo
from phast.devices.config import load_device_config
from phast.devices.errors import DeviceError
from phast.devices.kind import DeviceKind
from phast.devices.mapping import Mapping

DEVICES: Catalog[DeviceKind] = Catalog("device", {
    "keyboard": "phast.devices.keyboard:KIND",
    "gamepad": "phast.devices.gamepad:KIND",
    "spacemouse": "phast.devices.spacemouse:KIND",
})
"""Device kind → its :class:`~phast.devices.kind.DeviceKind`."""


def get_kind(name: str) -> DeviceKind:
    """The kind called ``name``; :class:`DeviceError` listing the specs there are if none is."""
    try:
        kind = DEVICES.get(name)
    except UnknownName:
        close = DEVICES.suggest(name)
        hint = f"; did you mean {close!r}?" if close else ""
        raise DeviceError(f"unknown device {name!r} (devices: {', '.join(spec_forms())}){hint}") \
            from None
    except EntryUnavailable as exc:
        raise DeviceError(str(exc)) from None
    if not isinstance(kind, DeviceKind) or kind.name != name:
        raise DeviceError(f"the device kind registered as {name!r} is not a DeviceKind named so")
    return kind


def device_kinds() -> tuple[DeviceKind, ...]:
    """Every kind that can be loaded here, in the catalog's order."""
    kinds = []
    for name in DEVICES:
        try:
            kinds.append(get_kind(name))
        except DeviceError:
            continue
    return tuple(kinds)


def spec_forms() -> list[str]:
    """How device specs are written, every kind (``keyboard``, ``gamepad``, ``gamepad:N``, ...)."""
    forms: list[str] = []
    for name in DEVICES:
        try:
            forms.extend(DEVICES.get(name).forms)
        except Exception:  # a kind that cannot be loaded here is still a name
            forms.append(name)
    return forms


def parse_spec(spec: str) -> tuple[DeviceKind, str | None]:
    """``KIND[:ARG]`` → the kind and its argument."""
    if not isinstance(spec, str) or not spec.strip():
        raise DeviceError(f"empty device spec; use one of: {', '.join(spec_forms())}")
    name, sep, arg = spec.strip().partition(":")
    kind = get_kind(name)
    if sep and not kind.arg:
        raise DeviceError(f"device {name!r} takes no argument (got {spec!r})")
    if sep and not arg:
        raise DeviceError(f"{spec!r}: missing the argument after ':' ({kind.arg})")
    return kind, (arg if sep else None)


def open_device(spec: str, **options: Any) -> Device:
    """Open the device ``spec`` (``keyboard``, ``gamepad``, ``gamepad:N``, ``spacemouse``, ...).

    Options: ``mapping`` (a :class:`~phast.devices.mapping.Mapping` to use instead of the kind's
    defaults), ``config`` (a TOML file whose ``[device]`` table overrides the defaults, see
    :mod:`phast.devices.config`), ``clock`` (monotonic seconds), and the kind's own options.
    Raises :class:`DeviceError` (a :class:`~phast.devices.errors.MappingError` for a bad
    mapping) with a message a user can act on.
    """
    kind, arg = parse_spec(spec)
    mapping = options.pop("mapping", None)
    config = options.pop("config", None)
    file_options: dict[str, Any] = {}
    if mapping is None:
        if config is not None:
            mapping, file_options = load_device_config(Path(config), kind, DEVICES.names())
        else:
            mapping = kind.defaults
    elif config is not None:
        raise DeviceError("give either a mapping or a config file, not both")
    if not isinstance(mapping, Mapping):
        raise DeviceError(f"mapping must be a phast.devices.Mapping, not {type(mapping).__name__}")
    merged = {**file_options, **options}
    for key in merged:
        if key != "clock" and kind.option(key) is None:
            known = ", ".join(["clock", *(o.name for o in kind.options)])
            raise DeviceError(f"{kind.name} has no option {key!r} (options: {known})")
    merged.setdefault("clock", time.monotonic)
    return kind.open(arg, mapping, **merged)


def list_devices() -> list[DeviceInfo]:
    """What is connected now, over every kind that can tell (empty when nothing is).

    The keyboard is always there and is not listed.
    """
    found: list[DeviceInfo] = []
    for kind in device_kinds():
        if kind.list is None:
            continue
        try:
            found.extend(kind.list())
        except DeviceError:
            continue
    return found


__all__ = ["DEVICES", "device_kinds", "get_kind", "list_devices", "open_device", "parse_spec",
           "spec_forms"]
