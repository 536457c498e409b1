"""The batch engine of ``phast eval``: many kinematic trials stepped at once by compiled
kernels (:mod:`phast.kernels`), giving the reference engine's rows (docs/design.md §17; see
:mod:`phast.eval.batch.engine`).

:func:`run_batch` runs specs and returns a :class:`BatchRun` (rows in spec order, the
engine of each); :func:`unsupported_reason` says why a spec needs the reference engine;
:func:`compile_controller` and :class:`Program` are the controller compiler.
"""

from phast.eval.batch.engine import (
    BATCH,
    ENGINES,
    REFERENCE,
    BatchRun,
    run_batch,
    unsupported_reason,
)
from phast.eval.batch.program import BatchUnsupported, Layout, Program, compile_controller

__all__ = [
    "BATCH",
    "ENGINES",
    "REFERENCE",
    "BatchRun",
    "BatchUnsupported",
    "Layout",
    "Program",
    "compile_controller",
    "run_batch",
    "unsupported_reason",
]
