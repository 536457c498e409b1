"""A fake hidapi library for SpaceMouse tests.

pyspacemouse reads a SpaceMouse through ``easyhid``, a cffi binding that calls hidapi's C
functions (``hid_enumerate``, ``hid_open_path``, ``hid_read``, ...) on the module-level object
``easyhid.easyhid.hidapi``. :class:`FakeHidapi` replaces that object with one that implements
the same functions over in-memory devices, built with easyhid's own ``ffi`` so that easyhid's
and pyspacemouse's code run unchanged: enumeration, opening, report decoding, axis conventions.

:class:`FakeSpaceMouse` is one such device; it queues HID input reports as the real device
sends them (channel 1: x y z, channel 2: rx ry rz, as little-endian int16 counts in the HID
convention; channel 3: the button bytes).
"""

from __future__ import annotations

import struct
from collections import deque
from typing import Any

import easyhid.easyhid as easyhid_module

ffi = easyhid_module.ffi

SPACENAVIGATOR = (0x046D, 0xC626)
"""Vendor and product id of a 3Dconnexion SpaceNavigator (buttons LEFT and RIGHT)."""


class FakeSpaceMouse:
    """A SpaceMouse on the fake HID bus."""

    def __init__(self, ids: tuple[int, int] = SPACENAVIGATOR, path: str = "/dev/hidraw-fake0",
                 product: str = "SpaceNavigator", report_size: int = 7) -> None:
        self.vendor_id, self.product_id = ids
        self.path = path
        self.product = product
        self.report_size = report_size
        self.plugged = True
        self.openable = True
        self.reports: deque[bytes] = deque()
        self.open_count = 0

    def _report(self, channel: int, payload: bytes) -> None:
        data = bytes([channel]) + payload
        self.reports.append(data.ljust(self.report_size, b"\0"))

    def move(self, x: int = 0, y: int = 0, z: int = 0) -> None:
        """A translation report, in HID counts (+x right, +y toward the user, +z down)."""
        self._report(1, struct.pack("<hhh", x, y, z))

    def rotate(self, rx: int = 0, ry: int = 0, rz: int = 0) -> None:
        """A rotation report, in HID counts (about the HID axes)."""
        self._report(2, struct.pack("<hhh", rx, ry, rz))

    def press(self, mask: int) -> None:
        """A button report: bit 0 LEFT, bit 1 RIGHT on a SpaceNavigator."""
        self._report(3, bytes([mask]))


class _Handle:
    def __init__(self, device: FakeSpaceMouse) -> None:
        self.device = device


class FakeHidapi:
    """The hidapi functions easyhid calls, over :class:`FakeSpaceMouse` devices."""

    def __init__(self, *devices: FakeSpaceMouse) -> None:
        self.devices = list(devices)
        self._keep: list[Any] = []

    def hid_init(self) -> int:
        return 0

    def hid_exit(self) -> int:
        return 0

    def hid_enumerate(self, vendor_id: int, product_id: int) -> Any:
        head = ffi.NULL
        for dev in reversed(self.devices):
            if not dev.plugged:
                continue
            if vendor_id and dev.vendor_id != vendor_id:
                continue
            if product_id and dev.product_id != product_id:
                continue
            info = ffi.new("struct hid_device_info *")
            path = ffi.new("char[]", dev.path.encode())
            product = ffi.new("wchar_t[]", dev.product)
            maker = ffi.new("wchar_t[]", "3Dconnexion")
            serial = ffi.new("wchar_t[]", "")
            info.path = path
            info.vendor_id = dev.vendor_id
            info.product_id = dev.product_id
            info.product_string = product
            info.manufacturer_string = maker
            info.serial_number = serial
            info.release_number = 0x0100
            info.usage_page = 1
            info.usage = 8
            info.interface_number = 0
            info.next = head
            self._keep += [info, path, product, maker, serial]
            head = info
        return head

    def hid_free_enumeration(self, devs: Any) -> None:
        pass

    def hid_open_path(self, path: bytes) -> Any:
        for dev in self.devices:
            if dev.plugged and dev.path.encode() == bytes(path) and dev.openable:
                dev.open_count += 1
                return _Handle(dev)
        return ffi.NULL

    def hid_set_nonblocking(self, handle: _Handle, nonblock: int) -> int:
        return 0

    def hid_read(self, handle: _Handle, buf: Any, length: int) -> int:
        dev = handle.device
        if not dev.plugged:
            return -1
        if not dev.reports:
            return 0
        data = dev.reports.popleft()[:length]
        ffi.memmove(buf, data, len(data))
        return len(data)

    def hid_read_timeout(self, handle: _Handle, buf: Any, length: int, ms: int) -> int:
        if buf == ffi.NULL:
            return 0 if handle.device.plugged else -1
        return self.hid_read(handle, buf, length)

    def hid_write(self, handle: _Handle, data: Any, length: int) -> int:
        return length

    def hid_close(self, handle: _Handle) -> None:
        pass


class NoHidapi:
    """What easyhid gets when the hidapi library is not installed: a library without its symbols."""

    def __getattr__(self, name: str) -> Any:
        raise AttributeError(f"function/symbol {name!r} not found in library")
