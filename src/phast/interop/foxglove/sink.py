"""The file foxglove-sdk's MCAP writer writes into: on disk, a readable MCAP at every moment.

foxglove-sdk writes a chunk as it fills: the chunk's header first, with a placeholder length
(all ones), then the compressed records, then it seeks back to fill the length in; the
summary and the footer come only when the writer is closed. A run killed mid-way (SIGKILL, a
crash, a power cut) would leave a file whose last chunk is open and which has no footer, and
mcap's standard reader (``mcap.reader.make_reader``, which looks for the footer first) reads
nothing of it.

:class:`RecordingFile` is the file-like object the writer is given instead of a path. What
the writer writes is kept in memory until it forms complete records — the open chunk stays
there — and then written out *with a provisional trailer after it*: a ``DataEnd`` record, a
``Footer`` without a summary (``summary_start = 0``) and the closing magic. The next commit
overwrites the trailer with the records that follow and a new trailer, in one write. So the
file on disk always ends in complete records and a footer: both of mcap's readers (the
seeking one falls back to reading linearly when there is no summary) read it to its last
commit, which the writer's :meth:`flush` makes (every half second of a run,
:class:`~phast.interop.foxglove.output.FoxgloveOutput`). When the writer closes, its own
summary and footer replace the provisional trailer and the file is cut to its length.

A write that fails (``ENOSPC`` on a full disk or ``/dev/full``, ``EIO`` on ``/proc/version``)
is kept in :attr:`RecordingFile.error`, and the trailer after the last commit is put back (a
write that failed part way may have overwritten it), so the file stays readable up to there.
No method raises: from then on writes are dropped, so that foxglove-sdk's writer neither
complains on every message nor fails a second time when it closes, and the owner
(:class:`~phast.interop.foxglove.output.FoxgloveOutput`) reports the error once.
"""

from __future__ import annotations

import os
import stat
import struct
from pathlib import Path

MAGIC = b"\x89MCAP0\r\n"
_OPEN = 0xFFFFFFFFFFFFFFFF  # the length of a chunk the writer has not finished
_FOOTER_OP = 0x02
_TRAILER = (struct.pack("<BQI", 0x0F, 4, 0)  # DataEnd, no data section CRC
            + struct.pack("<BQQQI", _FOOTER_OP, 20, 0, 0, 0)  # Footer, no summary
            + MAGIC)
_RECORD_HEAD = 9  # opcode (1 byte) and length (8 bytes, little-endian)
COMMIT_BYTES = 64 * 1024
"""Pending bytes after which a write tries to commit (a chunk the writer finished)."""


class RecordingFile:
    """A file for foxglove-sdk's MCAP writer that is a readable MCAP on disk at every moment
    (see the module docstring). Opening it truncates ``path`` (the caller checked that it
    may); raises :class:`OSError` if it cannot be opened."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._regular = stat.S_ISREG(os.fstat(self._fd).st_mode)
        self.error: OSError | None = None
        self._base = 0  # bytes on disk before the trailer (committed)
        self._pending = bytearray()  # what the writer wrote from _base on
        self._pos = 0  # the writer's position
        self._tried = 0  # len(_pending) at the last commit that found nothing to commit
        self._finished = False  # the writer's own footer and magic are committed
        self.committed_bytes = 0

    # --- what the writer calls ------------------------------------------------------------
    def write(self, data: bytes | bytearray) -> int:
        n = len(data)
        if self.error is not None:
            return n
        pos, base = self._pos, self._base
        view = memoryview(data)
        if pos < base:  # the writer goes back before the last commit: write it through
            head = view[:base - pos]
            self._pwrite(bytes(head), pos)
            if self.error is not None:
                return n
            view = view[len(head):]
            pos += len(head)
        if view:
            rel = pos - base
            pending = self._pending
            if rel > len(pending):
                pending.extend(bytes(rel - len(pending)))
            pending[rel:rel + len(view)] = view
        self._pos += n
        if len(self._pending) - self._tried >= COMMIT_BYTES:
            self._commit()
        return n

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        if whence == os.SEEK_SET:
            self._pos = offset
        elif whence == os.SEEK_CUR:
            self._pos += offset
        elif whence == os.SEEK_END:
            self._pos = self._base + len(self._pending) + offset
        else:
            raise ValueError(f"seek: whence {whence}")
        if self._pos < 0:
            raise ValueError("seek before the start of the file")
        return self._pos

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        self._commit()

    def seekable(self) -> bool:
        return True

    def writable(self) -> bool:
        return True

    # --- ours -----------------------------------------------------------------------------
    def _pwrite(self, data: bytes, offset: int) -> None:
        """Write ``data`` at ``offset``; a failure is kept in :attr:`error`, not raised."""
        try:
            while data:
                written = os.pwrite(self._fd, data, offset)
                if written <= 0:
                    raise OSError(5, "short write")
                data = data[written:]
                offset += written
        except OSError as exc:
            self.error = exc
            self._pending.clear()
            self._restore_trailer()

    def _restore_trailer(self) -> None:
        """After a failed write (perhaps cut part way), put the trailer back after the last
        commit: the file stays readable up to there. The bytes are already the file's, so
        this needs no new space."""
        if not self._regular:
            return
        try:
            os.pwrite(self._fd, _TRAILER, self._base)
            os.ftruncate(self._fd, self._base + len(_TRAILER))
        except OSError:
            pass

    def _complete(self) -> int:
        """How many pending bytes form complete records (the open chunk and a record cut by
        the writer's buffer are not)."""
        buf = self._pending
        size = len(buf)
        i = 0
        if self._base == 0:  # the file's opening magic
            if size < len(MAGIC):
                return 0
            i = len(MAGIC)
        while i + _RECORD_HEAD <= size:
            op, length = struct.unpack_from("<BQ", buf, i)
            if length == _OPEN or i + _RECORD_HEAD + length > size:
                break
            i += _RECORD_HEAD + length
            if op == _FOOTER_OP:  # the writer's own footer: the magic closes the file
                if i + len(MAGIC) <= size:
                    self._finished = True
                    return i + len(MAGIC)
                return i - _RECORD_HEAD - length
        return i

    def _commit(self) -> None:
        if self.error is not None or (self._finished and not self._pending):
            return
        n = self._complete()
        if n == 0:
            self._tried = len(self._pending)
            return
        data = bytes(self._pending[:n])
        self._pwrite(data if self._finished else data + _TRAILER, self._base)
        if self.error is not None:
            return
        self._base += n
        del self._pending[:n]
        self._tried = 0
        self.committed_bytes = self._base

    def close(self) -> None:
        """Commit what the writer wrote and close the file (idempotent). A file the writer
        closed is cut to its length; one it did not keep its last provisional trailer."""
        if self._fd < 0:
            return
        try:
            if self.error is None:
                self._commit()
                if self._finished and self._regular:
                    os.ftruncate(self._fd, self._base)
                    os.fsync(self._fd)
        except OSError as exc:
            self.error = self.error or exc
        finally:
            os.close(self._fd)
            self._fd = -1
