"""The errors of the device layer: messages a user can act on, never a traceback."""

from __future__ import annotations


class DeviceError(RuntimeError):
    """A device that is missing, cannot be opened or has failed; the message says what to do."""


class MappingError(DeviceError):
    """A bad ``[device]`` mapping, located: the file (or "defaults of KIND") and the key."""

    def __init__(self, where: str, key: str, message: str) -> None:
        self.where = where
        self.key = key
        self.message = message
        super().__init__(f"{where}: {key}: {message}" if key else f"{where}: {message}")
