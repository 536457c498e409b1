"""What a device kind is: how to open and list its devices, its options and its default mapping.

A kind is named in :data:`phast.devices.registry.DEVICES`; see there for adding one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from phast.devices.base import Device, DeviceInfo
from phast.devices.mapping import Mapping

Opener = Callable[..., Device]
"""``open(arg: str | None, mapping: Mapping, *, clock, **options) -> Device``."""
Lister = Callable[[], list[DeviceInfo]]
"""What of this kind is connected now (an empty list when nothing is; never raises)."""


@dataclass(frozen=True)
class KindOption:
    """An option a device kind takes: a keyword of ``open_device`` and, if ``in_file``, a key of
    ``[device.KIND]``."""

    name: str
    default: Any
    type: type
    help: str
    in_file: bool = True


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

    @property
    def forms(self) -> tuple[str, ...]:
        """How a spec of this kind is written (``gamepad``, ``gamepad:N``)."""
        if not self.arg:
            return (self.name,)
        return (self.name, f"{self.name}:{self.arg.split(':', 1)[0].split()[0]}")


__all__ = ["DeviceKind", "KindOption", "Lister", "Opener"]
