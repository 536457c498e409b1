"""Compiled kernels: the closed loop of a kinematic trial for many trials at once (numba).

The batch evaluator (:mod:`phast.eval.batch`, docs/design.md §17) runs its trials here. The
arithmetic is :mod:`phast.arith`'s and :mod:`phast.geometry`'s, the functions the reference
engine calls, compiled when this package loads (:func:`phast.arith.register_marked`); what is
written here is how the batch holds and steps its trials: the loop (:mod:`~phast.kernels.loop`),
the interpreter of controllers as tables (:mod:`~phast.kernels.policy`; the shared-autonomy
baselines' input, :mod:`~phast.kernels.assist`; the nodes of a user's own, called through
their addresses, :mod:`~phast.kernels.user`), the arm and the stages on the trial's rows
(:mod:`~phast.kernels.robot`, :mod:`~phast.kernels.stages`). The loop is generic: a task joins
through the hooks of :mod:`phast.arith.tasks`, which it implements for its own record type.
Trials are rows of structured arrays (:mod:`~phast.kernels.records`); nothing here knows
Python objects. Everything here is compiled without numba's reference counts
(:mod:`~phast.kernels.compiled`).

Kernels are compiled once and cached on disk. Numba's cache notices a change to the file of
a cached function but not to the files of the functions it calls, so the cache lives in a
directory named after a digest of numba's version and of every module whose code the
kernels compile: this package's, and every module of ``phast`` that holds arithmetic marked
:func:`~phast.arith.jitable` or implements a kernel hook (:func:`compiled_sources`).
Changing any of them compiles afresh. It is under the
user's cache directory, else under the temporary directory (shared by the user's processes,
so that worker processes load what one of them compiled), else a fresh temporary directory.
``NUMBA_CACHE_DIR``, when set, is respected.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numba
from numba.core import config

from phast.arith import register_marked

_COMPILED_MARKS = (b"@jitable", b"register_jitable", b"implement_hooks", b"@overload",
                   b"@njit", b"@intrinsic", b"@kernel")
"""What makes a module's code part of the kernels (its text, for :func:`compiled_sources`)."""


def compiled_sources() -> list[Path]:
    """The source files whose code the kernels compile: this package's and every module of
    ``phast`` that marks arithmetic for them or implements their hooks."""
    here = Path(__file__).resolve().parent
    package = here.parent
    out = [*sorted(here.glob("*.py")), *sorted((package / "arith").glob("*.py"))]
    for path in sorted(package.rglob("*.py")):
        if path in out:
            continue
        text = path.read_bytes()
        if any(mark in text for mark in _COMPILED_MARKS):
            out.append(path)
    return out


def _digest() -> str:
    package = Path(__file__).resolve().parent.parent
    h = hashlib.sha256(numba.__version__.encode())
    for path in compiled_sources():
        h.update(str(path.relative_to(package)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _writable(path: str) -> bool:
    try:
        os.makedirs(path, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError:
        return False
    return True


def _cache_dir() -> str:
    """The user's cache directory, else one in the temporary directory that every process of
    this user shares, else a fresh one for this process."""
    name = f"numba-{_digest()}"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    for path in (os.path.join(base, "phast", name),
                 os.path.join(tempfile.gettempdir(), f"phast-{getattr(os, 'getuid', lambda: 0)()}-{name}")):
        if _writable(path):
            return path
    return tempfile.mkdtemp(prefix=f"phast-{name}-")


if not config.CACHE_DIR:  # type: ignore[attr-defined]
    config.CACHE_DIR = _cache_dir()  # type: ignore[attr-defined]


def cached() -> bool:
    """Whether the disk cache holds the compiled loop of these sources (a first run after an
    install or an update compiles it, which takes a minute or so)."""
    return any(Path(config.CACHE_DIR).rglob("*run_chunk*.nbi"))  # type: ignore[attr-defined]

register_marked()
