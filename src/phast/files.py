"""Reading the files a user names: regular files only, never more than a limit.

Every reader of a user's file — tree files and their includes, scenes, replay CSVs, device
configurations, robot settings, the studio's workspace — opens it through this module
(docs/robustness.md, "Files and input"):

- the file is opened with ``O_NONBLOCK`` (a FIFO with no writer does not block the open) and
  checked with ``fstat`` on the open descriptor: anything but a regular file (``/dev/zero``, a
  FIFO, a socket, a directory) is refused before a byte is read, so nothing can race the check;
- at most ``limit`` bytes are read: a file that is larger is refused, not truncated;
- every failure is a :class:`UserFileError` (an ``OSError`` subclass, so callers that already
  handle ``OSError`` keep working) whose message names the path and says what is wrong.

:func:`open_text` gives a text stream over the same checks, for files read line by line.
"""

from __future__ import annotations

import errno
import io
import os
import stat
import tomllib
from typing import Any

MIB = 1024 * 1024
DEFAULT_LIMIT_BYTES = 16 * MIB
"""The largest user file read whole unless a reader says otherwise."""


class UserFileError(OSError):
    """A user's file that cannot be read: the message names the path and the reason."""

    def __init__(self, path: str | os.PathLike[str], reason: str, code: int = errno.EINVAL) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(code, f"{self.path}: {reason}")
        self.strerror = reason

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}"


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _open_regular(path: str | os.PathLike[str]) -> tuple[int, int]:
    """An open descriptor on the regular file ``path`` and its size in bytes."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise UserFileError(path, "no such file", errno.ENOENT) from None
    except OSError as exc:
        raise UserFileError(path, f"cannot open: {exc.strerror or exc}",
                            exc.errno or errno.EIO) from None
    if not stat.S_ISREG(mode):  # refused before it is opened: a socket cannot be, a FIFO blocks
        raise UserFileError(path, f"is {_kind(mode)}; give a regular file")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) \
        | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise UserFileError(path, "no such file", errno.ENOENT) from None
    except IsADirectoryError:
        raise UserFileError(path, "is a directory, not a file", errno.EISDIR) from None
    except PermissionError:
        raise UserFileError(path, "permission denied", errno.EACCES) from None
    except OSError as exc:
        raise UserFileError(path, f"cannot open: {exc.strerror or exc}",
                            exc.errno or errno.EIO) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise UserFileError(path, f"is {_kind(info.st_mode)}; give a regular file")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    return fd, info.st_size


def _too_large(path: str | os.PathLike[str], size: int, limit: int) -> UserFileError:
    return UserFileError(path, f"is {size} bytes, over the limit of {limit} bytes",
                         errno.EFBIG)


def read_bytes(path: str | os.PathLike[str], limit: int = DEFAULT_LIMIT_BYTES) -> bytes:
    """The bytes of the regular file ``path``; raises :class:`UserFileError` for anything
    else, or when it holds more than ``limit`` bytes."""
    fd, size = _open_regular(path)
    with os.fdopen(fd, "rb") as f:
        if size > limit:
            raise _too_large(path, size, limit)
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise UserFileError(path, f"cannot read: {exc.strerror or exc}",
                                exc.errno or errno.EIO) from None
    if len(data) > limit:  # grew since fstat
        raise _too_large(path, len(data), limit)
    return data


def read_text(path: str | os.PathLike[str], limit: int = DEFAULT_LIMIT_BYTES,
              encoding: str = "utf-8") -> str:
    """:func:`read_bytes` decoded; a file that is not ``encoding`` is a
    :class:`UserFileError` too."""
    data = read_bytes(path, limit)
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise UserFileError(path, f"is not {encoding} text (byte {exc.start})") from None


def parse_toml(text: str, path: str | os.PathLike[str] = "<toml>") -> dict[str, Any]:
    """The tables of TOML ``text``; raises :class:`UserFileError` naming ``path`` for text that
    is not TOML, nests too deeply, or holds an integer too long to read."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserFileError(path, f"not valid TOML: {exc}") from None
    except RecursionError:
        raise UserFileError(path, "not valid TOML: arrays or tables nested too deeply") from None
    except ValueError as exc:  # e.g. an integer of thousands of digits
        raise UserFileError(path, f"not valid TOML: {exc}") from None


def read_toml(path: str | os.PathLike[str], limit: int = DEFAULT_LIMIT_BYTES) -> dict[str, Any]:
    """:func:`read_text` and :func:`parse_toml`: the tables of the TOML file ``path``."""
    return parse_toml(read_text(path, limit), path)


def open_text(path: str | os.PathLike[str], limit: int, encoding: str = "utf-8",
              newline: str | None = None) -> io.TextIOWrapper:
    """A text stream over the regular file ``path`` of at most ``limit`` bytes (checked when it
    is opened), for files read line by line. Decoding errors surface as ``UnicodeDecodeError``
    while reading."""
    fd, size = _open_regular(path)
    if size > limit:
        os.close(fd)
        raise _too_large(path, size, limit)
    return io.TextIOWrapper(os.fdopen(fd, "rb"), encoding=encoding, newline=newline)


def is_regular_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names a regular file (following links), without opening it."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def describe(path: str | os.PathLike[str]) -> str:
    """Why ``path`` is not a regular file: ``"no such file"``, ``"is a directory"``, ..."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "no such file"
    except (OSError, ValueError) as exc:
        return f"cannot read: {getattr(exc, 'strerror', None) or exc}"
    return "a regular file" if stat.S_ISREG(mode) else f"is {_kind(mode)}; give a regular file"


__all__ = ["DEFAULT_LIMIT_BYTES", "MIB", "UserFileError", "describe", "is_regular_file",
           "open_text", "parse_toml", "read_bytes", "read_text", "read_toml"]

