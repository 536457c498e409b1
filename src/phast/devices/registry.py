"""Device kinds by name: how ``open_device("gamepad:1")`` finds what to open.

A *spec* is ``KIND`` or ``KIND:ARG`` (``keyboard``, ``gamepad``, ``gamepad:1``, ``spacemouse``);
what ``ARG`` means is the kind's business (for gamepads and SpaceMice: the N-th connected,
counting from 0).

Adding a kind
-------------
Write a :class:`~phast.devices.base.Device` subclass that implements ``_poll()`` (return the
driver's reading as a :class:`~phast.devices.base.RawReading`, :data:`DISCONNECTED`, or None when
nothing is new) and register it with its defaults::

    from phast.devices import DeviceKind, Mapping, register_device_kind

    def open_joy(arg, mapping, *, clock=time.monotonic, topic="/joy"):
        return JoyDevice(arg, mapping, clock=clock, topic=topic)

    register_device_kind(DeviceKind(
        name="ros2-joy", open=open_joy, description="sensor_msgs/Joy from a ROS 2 topic",
        defaults=Mapping(axes=("axis1", "axis0", "axis4", "", "", ""),
                         sticks=(("axis0", "axis1"), ("axis3", "axis4")),
                         buttons=(("mode", "button0"),)),
        options=(KindOption("topic", "/joy", str, "the Joy topic"),),
    ))

Inside PHAST, the module that does this is imported by ``phast/devices/__init__.py``. Outside
it, a package declares an entry point in the group ``phast.devices`` naming either the
:class:`DeviceKind` or a function that registers kinds::

    [project.entry-points."phast.devices"]
    mydevice = "mypackage.mydevice:KIND"

The opener receives ``arg`` (the text after ``:``, or None), the :class:`Mapping` to use (the
kind's defaults, or what a ``[device]`` file made of them) and keyword options: ``clock`` (every
kind takes it) and the kind's declared :class:`KindOption` s, which a ``[device.KIND]`` table may
also set.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from phast.devices.base import Device, DeviceInfo
from phast.devices.errors import DeviceError
from phast.devices.mapping import Mapping

Opener = Callable[..., Device]
"""``open(arg: str | None, mapping: Mapping, *, clock, **options) -> Device``."""
Lister = Callable[[], list[DeviceInfo]]
"""What of this kind is connected now (an empty list when nothing is; never raises)."""

ENTRY_POINT_GROUP = "phast.devices"


@dataclass(frozen=True)
class KindOption:
    """An option a device kind takes: as a keyword of ``open_device`` or a key in
    ``[device.KIND]``."""

    name: str
    default: Any
    type: type
    help: str
    in_file: bool = True
    """Whether a ``[device.KIND]`` table may set it (False: a keyword for programs only)."""


@dataclass(frozen=True)
class DeviceKind:
    """A kind of device: how to open and list it, and its default mapping.

    ``arg`` documents what ``KIND:ARG`` means (empty: the kind takes no argument); ``extra`` the
    pip extra it needs, if any.
    """

    name: str
    open: Opener
    defaults: Mapping
    description: str
    list: Lister | None = None
    options: tuple[KindOption, ...] = ()
    arg: str = ""
    extra: str = ""

    def option(self, name: str) -> KindOption | None:
        for o in self.options:
            if o.name == name:
                return o
        return None


_KINDS: dict[str, DeviceKind] = {}
_PLUGIN_ERRORS: dict[str, str] = {}
_plugins_loaded = False


def register_device_kind(kind: DeviceKind, *, replace: bool = False) -> DeviceKind:
    """Make ``kind`` available to :func:`open_device` and :func:`list_devices`."""
    if not kind.name or ":" in kind.name or kind.name != kind.name.strip():
        raise ValueError(f"device kind name {kind.name!r} must be non-empty, without ':' or spaces")
    if kind.name in _KINDS and not replace:
        raise ValueError(f"device kind {kind.name!r} is already registered")
    _KINDS[kind.name] = kind
    return kind


def _load_plugins() -> None:
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
            if isinstance(obj, DeviceKind):
                if obj.name not in _KINDS:
                    register_device_kind(obj)
            elif callable(obj):
                obj()
        except Exception as exc:  # a broken plug-in must not break the built-in kinds
            _PLUGIN_ERRORS[ep.name] = f"{type(exc).__name__}: {exc}"


def device_kinds() -> tuple[DeviceKind, ...]:
    """Every registered kind, in registration order."""
    _load_plugins()
    return tuple(_KINDS.values())


def get_kind(name: str) -> DeviceKind:
    """The kind called ``name``; :class:`DeviceError` listing the known ones if there is none."""
    _load_plugins()
    kind = _KINDS.get(name)
    if kind is None:
        if name in _PLUGIN_ERRORS:
            raise DeviceError(f"device kind {name!r} failed to load: {_PLUGIN_ERRORS[name]}")
        raise DeviceError(f"unknown device {name!r}; known: {', '.join(spec_forms())}")
    return kind


def spec_forms() -> list[str]:
    """The spec forms of every kind, for help texts (``gamepad``, ``gamepad:N``, ...)."""
    forms = []
    for k in device_kinds():
        forms.append(k.name)
        if k.arg:
            forms.append(f"{k.name}:{k.arg.split(':', 1)[0].split()[0]}")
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

    Options: ``mapping`` (a :class:`Mapping` to use instead of the kind's defaults), ``config``
    (a TOML file whose ``[device]`` table overrides the defaults, see
    :mod:`phast.devices.config`), ``clock`` (monotonic seconds), and the kind's own options.
    Raises :class:`DeviceError` (a :class:`~phast.devices.errors.MappingError` for a bad mapping)
    with a message a user can act on.
    """
    kind, arg = parse_spec(spec)
    mapping = options.pop("mapping", None)
    config = options.pop("config", None)
    file_options: dict[str, Any] = {}
    if mapping is None:
        if config is not None:
            from phast.devices.config import load_device_config

            mapping, file_options = load_device_config(Path(config), kind)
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


__all__ = [
    "ENTRY_POINT_GROUP",
    "DeviceKind",
    "KindOption",
    "Lister",
    "Opener",
    "device_kinds",
    "get_kind",
    "list_devices",
    "open_device",
    "parse_spec",
    "register_device_kind",
    "spec_forms",
]
