"""The studio's workspace: the directory whose tree files the page lists, opens and saves.

Every path the page sends is relative to the workspace and checked before anything is read or
written (docs/design.md §13): a path that is empty, absolute, has a ``..`` or a hidden
(``.name``) part, holds a control character or a backslash, does not end in ``.xml``, or
resolves — through a symlink — to a place outside the workspace is refused with a
:class:`WorkspaceError`, and nothing is written. A save writes a temporary file in the
target's directory and renames it over the target (``os.replace``), so a reader sees the old
file or the new one, never a part of it, and a failed save leaves the old file as it was.
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path, PurePosixPath

from phast.files import UserFileError, read_text

MAX_TREE_BYTES = 2 * 1024 * 1024
"""The largest tree file the studio reads or writes (as the request bodies it takes)."""

SKIPPED_DIRS = frozenset({"node_modules", "__pycache__", "site-packages"})
"""Directories the listing does not enter (besides hidden ones)."""


class WorkspaceError(ValueError):
    """A path the workspace refuses, or a file it cannot read or write; the message says why."""


class Workspace:
    """The directory ``root`` (see the module docstring)."""

    def __init__(self, root: str | os.PathLike[str]) -> None:
        path = Path(root)
        if not path.is_dir():
            raise WorkspaceError(f"{root}: the workspace must be a directory")
        self.root = Path(os.path.realpath(path))

    def resolve(self, rel: str, suffix: str = ".xml") -> Path:
        """The file ``rel`` names inside the workspace; :class:`WorkspaceError` if it leaves
        the workspace or is not a ``suffix`` file."""
        if not rel or any(ord(c) < 32 for c in rel) or "\\" in rel:
            raise WorkspaceError(f"{rel!r}: not a workspace path")
        pure = PurePosixPath(rel)
        if pure.is_absolute() or rel.startswith("~"):
            raise WorkspaceError(f"{rel}: give a path relative to the workspace, not an "
                                 "absolute one")
        if any(part == ".." for part in pure.parts):
            raise WorkspaceError(f"{rel}: '..' leaves the workspace")
        if any(part.startswith(".") for part in pure.parts):
            raise WorkspaceError(f"{rel}: hidden files and directories are not workspace files")
        if pure.suffix != suffix:
            raise WorkspaceError(f"{rel}: the studio reads and writes only {suffix} files")
        target = self.root.joinpath(*pure.parts)
        real = Path(os.path.realpath(target))
        if not real.is_relative_to(self.root):
            raise WorkspaceError(f"{rel}: a symlink leads out of the workspace")
        if real.suffix != suffix:
            raise WorkspaceError(f"{rel}: a symlink leads to a file that is not {suffix}")
        return real

    def relative(self, path: Path) -> str:
        return path.relative_to(self.root).as_posix()

    def trees(self) -> list[str]:
        """The ``.xml`` files under the workspace, relative paths in sorted order (hidden and
        tool directories skipped, symlinks leading out left out)."""
        return self.files(".xml")

    def files(self, suffix: str) -> list[str]:
        found = []
        for dirpath, dirnames, filenames in os.walk(self.root):
            dirnames[:] = sorted(d for d in dirnames
                                 if not d.startswith(".") and d not in SKIPPED_DIRS)
            base = Path(dirpath)
            for name in filenames:
                if name.startswith(".") or not name.endswith(suffix):
                    continue
                rel = (base / name).relative_to(self.root).as_posix()
                try:
                    if self.resolve(rel, suffix).is_file():
                        found.append(rel)
                except WorkspaceError:
                    continue
        return sorted(found)

    def read(self, rel: str, suffix: str = ".xml") -> str:
        """The text of the workspace file ``rel``."""
        path = self.resolve(rel, suffix)
        try:
            return read_text(path, MAX_TREE_BYTES)
        except UserFileError as exc:
            if exc.errno == errno.ENOENT:
                raise FileNotFoundError(f"{rel}: no such file in the workspace") from None
            raise WorkspaceError(f"{rel}: {exc.reason}") from None

    def save(self, rel: str, text: str) -> Path:
        """Write ``text`` to the workspace file ``rel`` atomically (temporary file + rename);
        missing directories inside the workspace are made."""
        path = self.resolve(rel)
        data = text.encode("utf-8")
        if len(data) > MAX_TREE_BYTES:
            raise WorkspaceError(f"{rel}: larger than {MAX_TREE_BYTES // (1024 * 1024)} MiB")
        if path.is_dir():
            raise WorkspaceError(f"{rel}: is a directory")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        except OSError as exc:
            raise WorkspaceError(f"{rel}: cannot write: {exc.strerror or exc}") from None
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except OSError as exc:
            Path(tmp).unlink(missing_ok=True)
            raise WorkspaceError(f"{rel}: cannot write: {exc.strerror or exc}") from None
        return path
