"""Input devices a person holds: gamepads, SpaceMice, the keyboard, and kinds others add.

``open_device(spec, **options)`` opens one (``keyboard``, ``gamepad``, ``gamepad:N``,
``spacemouse``, ...); ``Device.read()`` returns a :class:`DeviceSample` (six axes in [-1, 1],
world frame, and the pressed buttons by name) or None when nothing is new; ``close()`` releases
it. A missing or failing device raises :class:`DeviceError`. How a sample is made and checked:
:mod:`phast.devices.base`; the mapping and its maths: :mod:`phast.devices.mapping`; the
``[device]`` file: :mod:`phast.devices.config`; adding a kind: :mod:`phast.devices.registry`;
a device as the input of a trial: :mod:`phast.devices.source` (docs/design.md §12).
"""

from phast.devices.base import (
    DISCONNECTED,
    Device,
    DeviceInfo,
    DeviceSample,
    DeviceStats,
    Fault,
    RawReading,
)
from phast.devices.config import load_device_config, mapping_toml
from phast.devices.errors import DeviceError, MappingError
from phast.devices.keyboard import KEYS, KeyboardDevice, keyboard_help
from phast.devices.kind import DeviceKind, KindOption
from phast.devices.mapping import AXIS_NAMES, BUTTON_ROLES, Mapping
from phast.devices.registry import (
    DEVICES,
    device_kinds,
    get_kind,
    list_devices,
    open_device,
    parse_spec,
    spec_forms,
)

__all__ = [
    "AXIS_NAMES",
    "BUTTON_ROLES",
    "DEVICES",
    "DISCONNECTED",
    "KEYS",
    "Device",
    "DeviceError",
    "DeviceInfo",
    "DeviceKind",
    "DeviceSample",
    "DeviceStats",
    "Fault",
    "KeyboardDevice",
    "KindOption",
    "Mapping",
    "MappingError",
    "RawReading",
    "device_kinds",
    "get_kind",
    "keyboard_help",
    "list_devices",
    "load_device_config",
    "mapping_toml",
    "open_device",
    "parse_spec",
    "spec_forms",
]
