"""``phast eval``: simulated user studies of PHAST trees against baselines.

:func:`run_eval` (with :class:`EvalOptions`) runs a sweep and writes its outputs;
:func:`plan` and :func:`execute` are the pieces for other sweeps; :func:`run_spec` is the
trial function (one :class:`TrialSpec` in, one ``trials.csv`` row out); :func:`trial_seed`
derives seeds; :func:`wilson_interval` and :func:`summarize` are the statistics;
:class:`ResultStore` is the streamed, resumable ``trials.csv`` with its :class:`Columns`.
"""

from phast.eval.executors import ExecutorError, ProgressView, TrialFailed, execute
from phast.eval.outcome import EvalOptions, EvalOutcome
from phast.eval.stats import summarize, wilson_interval
from phast.eval.store import Columns, ResultStore, StoreError, read_rows
from phast.eval.sweep import EvalError, plan, run_eval, trace_spec
from phast.eval.trials import TrialFn, TrialSpec, result_row, run_spec, trial_seed

__all__ = [
    "Columns",
    "EvalError",
    "EvalOptions",
    "EvalOutcome",
    "ExecutorError",
    "ProgressView",
    "ResultStore",
    "StoreError",
    "TrialFailed",
    "TrialFn",
    "TrialSpec",
    "execute",
    "plan",
    "read_rows",
    "result_row",
    "run_eval",
    "run_spec",
    "summarize",
    "trace_spec",
    "trial_seed",
    "wilson_interval",
]
