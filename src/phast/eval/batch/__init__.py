"""The batch engine of ``phast eval``: many kinematic trials stepped at once by compiled
kernels (:mod:`phast.kernels`), giving the reference engine's rows (docs/design.md §17; see
:mod:`phast.eval.batch.engine`).

:func:`run_batch` runs specs and returns a :class:`BatchRun` (rows in spec order, the
engine of each); :func:`support` and :func:`unsupported_reason` say why specs need the
reference engine; :func:`warm_up` loads the kernels;
:func:`compile_controller` and :class:`Program` are the controller compiler.
"""

from phast.eval.batch.engine import BatchRun, run_batch, support, unsupported_reason, warm_up
from phast.eval.batch.program import BatchUnsupported, Layout, Program, compile_controller

__all__ = [
    "BatchRun",
    "BatchUnsupported",
    "Layout",
    "Program",
    "compile_controller",
    "run_batch",
    "support",
    "unsupported_reason",
    "warm_up",
]
