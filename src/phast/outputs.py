"""Where a command writes: output files and directories, checked before anything runs.

A command that is told to write somewhere (``--record FILE``, ``--report DIR``, ``--out DIR``)
checks the place first, so that nothing a person has is lost and no trial runs only to find
that its output cannot be written:

- an output is never one of the command's inputs (the tree, the scene, the replay file, the
  device configuration), compared by resolved path *and* by device and inode, so a symbolic
  or hard link to an input is caught too (:func:`same_file`);
- an existing regular file is refused unless the command was given ``--force``; a FIFO or a
  socket is refused (a recording is a file to seek in); a device (``/dev/null``) is accepted,
  and so is a kernel pseudo-file (``/proc``, ``/sys``): writing to one fails while the trial
  runs, with a clear error, and loses nothing;
- a directory is made if it is not there, and must be writable; a file where the directory
  should be is refused, and so is an input lying in it under a name the command writes.

Every refusal is an :class:`OutputError` naming the option and the path.
"""

from __future__ import annotations

import fnmatch
import os
import stat
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

PathLike = str | os.PathLike[str]
_PSEUDO_ROOTS = ("/proc", "/sys")


class OutputError(ValueError):
    """An output that must not or cannot be written (a usage error of the command)."""


def same_file(a: PathLike, b: PathLike) -> bool:
    """Whether ``a`` and ``b`` are one file: the same resolved path, or the same device and
    inode (a hard link, a symbolic link, a bind mount)."""
    try:
        if Path(a).resolve() == Path(b).resolve():
            return True
    except (OSError, RuntimeError):  # a symlink loop: compared by inode below, if it resolves
        pass
    try:
        sa, sb = os.stat(a), os.stat(b)
    except (OSError, ValueError):
        return False
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def _pseudo(st: os.stat_result) -> bool:
    """A file of a kernel pseudo-filesystem (its size says nothing; there is nothing to lose)."""
    for root in _PSEUDO_ROOTS:
        try:
            if os.stat(root).st_dev == st.st_dev:
                return True
        except OSError:
            continue
    return False


def _inputs(inputs: Mapping[str, PathLike | None]) -> list[tuple[str, PathLike]]:
    return [(what, p) for what, p in inputs.items() if p is not None and str(p)]


def check_output_file(path: PathLike, *, flag: str, inputs: Mapping[str, PathLike | None] = {},
                      force: bool = False) -> Path:
    """Check the output file ``path`` of option ``flag`` (see the module docstring); returns
    it. ``inputs`` names the command's input files (``{"the tree": "pour.xml"}``)."""
    p = Path(path)
    for what, inp in _inputs(inputs):
        if same_file(p, inp):
            raise OutputError(f"{flag} {path}: that is {what} ({inp}); an output never "
                              "overwrites an input")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"{flag} {path}: {exc.strerror or exc}") from None
    if st is None:
        if os.path.lexists(p):
            raise OutputError(f"{flag} {path}: a symbolic link to nothing; give a file")
        parent = p.resolve().parent
        if not parent.is_dir():
            raise OutputError(f"{flag} {path}: the directory {parent} does not exist")
        return p
    mode = st.st_mode
    if stat.S_ISDIR(mode):
        raise OutputError(f"{flag} {path}: is a directory; give a file")
    if stat.S_ISFIFO(mode) or stat.S_ISSOCK(mode):
        raise OutputError(f"{flag} {path}: is a {'FIFO' if stat.S_ISFIFO(mode) else 'socket'}; "
                          "give a regular file")
    if stat.S_ISREG(mode) and not force and not _pseudo(st):
        raise OutputError(f"{flag} {path}: the file exists; give --force to overwrite it")
    return p


def check_output_dir(path: PathLike, *, flag: str, inputs: Mapping[str, PathLike | None] = {},
                     writes: Iterable[str] = ()) -> Path:
    """Make the output directory ``path`` of option ``flag`` if needed and check that it can
    be written and that no input lies in it under a name the command writes (``writes``:
    glob patterns such as ``"*.png"``); returns it."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{flag} {path}: exists and is not a directory")
    patterns = tuple(writes)
    for what, inp in _inputs(inputs):
        ip = Path(inp)
        if same_file(ip, p):
            raise OutputError(f"{flag} {path}: that is {what}")
        try:
            inside = p.exists() and same_file(ip.resolve().parent, p)
        except (OSError, RuntimeError):
            inside = False
        if inside and any(fnmatch.fnmatch(ip.name, pat) for pat in patterns):
            raise OutputError(f"{flag} {path}: it would overwrite {what} ({inp}); "
                              "give another directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".phast-", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{flag} {path}: cannot write there: {exc.strerror or exc}") from None
    return p
