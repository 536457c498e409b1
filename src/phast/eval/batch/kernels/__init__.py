"""Numba kernels of the batch engine, compiled once and cached on disk.

Numba's cache notices a change to the file of a cached function but not to the files of
the functions it calls, so the kernels are cached in a directory named after a digest of
every kernel source file, the record layouts (:mod:`phast.eval.batch.layout`) and numba's
version: changing any of them compiles afresh.
``NUMBA_CACHE_DIR``, when set, is respected.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba
from numba.core import config


def _cache_dir() -> str:
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(numba.__version__.encode())
    for path in [*sorted(here.glob("*.py")), here.parent / "layout.py"]:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return os.path.join(base, "phast", f"numba-{digest.hexdigest()[:16]}")


_saved = config.CACHE_DIR  # type: ignore[attr-defined]
if not _saved:
    config.CACHE_DIR = _cache_dir()  # type: ignore[attr-defined]
try:
    from phast.eval.batch.kernels import loop  # noqa: F401  (compiles or loads the kernels)
finally:
    config.CACHE_DIR = _saved  # type: ignore[attr-defined]
