"""Where trials run: in this process, in local worker processes, or on a Dask cluster.

:func:`execute_units` hands each :class:`~phast.eval.work.WorkUnit` — a batch of trials for
the batch engine, one trial for the reference engine — to :func:`~phast.eval.work.run_unit`
and calls ``on_result`` in this process, in the order units *finish*, as soon as each does.
A unit is the unit of work everywhere: a worker process runs one unit at a time, a Dask task
is one unit. Only the units and their rows cross process boundaries; a trial's numbers
depend on its spec alone, so the executor and the worker count change the order rows
arrive in, never their content. :func:`execute` is the same for plain trials (each spec a
reference unit, one row per call of ``on_row``).

Local workers are started with the ``spawn`` method: a fresh interpreter per worker,
nothing inherited from this process (its threads, open files, the progress display), the
same on every platform. For the batch engine each worker loads the compiled kernels as it
starts (:func:`~phast.eval.work.load_batch_kernels`), while this process plans the units. At most a few
units per worker are in flight, so an interrupted sweep stops quickly and loses only the
units that were running.
"""

from __future__ import annotations

import math
import multiprocessing
import signal
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from functools import partial
from typing import Any

from phast.eval.trials import BATCH, TrialFn, TrialSpec, run_spec
from phast.eval.work import UnitResult, WorkUnit, load_batch_kernels, run_unit

RowSink = Callable[[dict[str, Any]], None]
UnitSink = Callable[[WorkUnit, UnitResult], None]
DASK_CONNECT_TIMEOUT_S = 10.0
"""How long to try reaching a Dask scheduler before giving up."""


class TrialFailed(RuntimeError):
    """A trial raised instead of returning a row (a bug, not a failed pour); for a batch,
    ``spec`` is its first trial and ``batch`` how many it holds."""

    def __init__(self, spec: TrialSpec, error: BaseException, batch: int = 1) -> None:
        what = (f"trial {spec.controller} × {spec.operator} #{spec.trial} (seed {spec.seed})"
                if batch == 1 else
                f"a batch of {batch} trials from {spec.controller} × {spec.operator} "
                f"#{spec.trial} (seed {spec.seed})")
        super().__init__(f"{what} raised {type(error).__name__}: {error}")
        self.spec = spec
        self.error = error
        self.batch = batch


class ExecutorError(RuntimeError):
    """The executor itself cannot run (a Dask scheduler that cannot be reached...)."""


def execute(specs: Sequence[TrialSpec], on_row: RowSink, *, workers: int = 1,
            dask: str | None = None, trial_fn: TrialFn = run_spec) -> int:
    """Run every spec on the reference engine; returns how many rows were delivered."""
    def each(unit: WorkUnit, result: UnitResult) -> None:
        for row in result.rows:
            on_row(row)

    units = [WorkUnit("reference", (s,)) for s in specs]
    return execute_units(units, each, workers=workers, dask=dask, trial_fn=trial_fn)


def execute_units(units: Sequence[WorkUnit], on_result: UnitSink, *, workers: int = 1,
                  dask: str | None = None, trial_fn: TrialFn = run_spec) -> int:
    """Run every unit; returns how many rows were delivered."""
    if not units:
        return 0
    fn = partial(run_unit, trial_fn=trial_fn)
    if dask is not None:
        return _dask(units, on_result, dask, fn)
    if workers <= 1:
        return _serial(units, on_result, fn)
    warm = any(u.engine == BATCH for u in units)
    return _processes(units, on_result, workers, fn, warm)


def _failed(unit: WorkUnit, exc: BaseException) -> TrialFailed:
    return TrialFailed(unit.specs[0], exc, len(unit.specs))


def _serial(units: Sequence[WorkUnit], on_result: UnitSink,
            fn: Callable[[WorkUnit], UnitResult]) -> int:
    done = 0
    for unit in units:
        try:
            result = fn(unit)
        except Exception as exc:
            raise _failed(unit, exc) from exc
        on_result(unit, result)
        done += len(result.rows)
    return done


def _start_worker(warm: bool) -> None:
    """Workers leave Ctrl-C to the main process, which stops the sweep cleanly; for the
    batch engine they load the kernels before their first unit."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if warm:
        load_batch_kernels()


def _processes(units: Sequence[WorkUnit], on_result: UnitSink, workers: int,
               fn: Callable[[WorkUnit], UnitResult], warm: bool) -> int:
    ctx = multiprocessing.get_context("spawn")
    window = (2 if warm else 4) * workers
    done = 0
    pending: dict[Future[UnitResult], WorkUnit] = {}
    it = iter(units)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_start_worker,
                               initargs=(warm,))
    try:
        for unit in it:
            pending[pool.submit(fn, unit)] = unit
            if len(pending) >= window:
                break
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                unit = pending.pop(fut)
                try:
                    result = fut.result()
                except Exception as exc:
                    raise _failed(unit, exc) from exc
                on_result(unit, result)
                done += len(result.rows)
            for unit in it:
                pending[pool.submit(fn, unit)] = unit
                if len(pending) >= window:
                    break
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown(wait=True)
    return done


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop at once: the units that are running are abandoned (they are not in the results,
    a rerun runs them). Workers still starting up would otherwise keep the process alive."""
    for proc in list(getattr(pool, "_processes", {}).values()):
        if proc.is_alive():
            proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _dask(units: Sequence[WorkUnit], on_result: UnitSink, address: str,
          fn: Callable[[WorkUnit], UnitResult]) -> int:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - dask is a declared dependency
        raise ExecutorError(f"--dask needs dask.distributed: {exc}") from None
    try:
        client = Client(address, timeout=f"{DASK_CONNECT_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ExecutorError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        threads = sum(client.nthreads().values()) or 1
        window = max(16, 4 * threads) if units[0].engine != BATCH else max(4, 2 * threads)
        it = iter(units)
        owner: dict[Any, WorkUnit] = {}

        def submit(unit: WorkUnit) -> Any:
            fut = client.submit(fn, unit, pure=False)
            owner[fut.key] = unit
            return fut

        first = [submit(u) for _, u in zip(range(window), it, strict=False)]
        queue = as_completed(first, loop=client.loop)
        done = 0
        for fut in queue:
            unit = owner.pop(fut.key)
            try:
                result = fut.result()
            except Exception as exc:
                raise _failed(unit, exc) from exc
            on_result(unit, result)
            done += len(result.rows)
            nxt = next(it, None)
            if nxt is not None:
                queue.add(submit(nxt))
        return done
    finally:
        client.close()


# --- progress ------------------------------------------------------------------------------

class ProgressView:
    """A rich progress bar on a terminal; plain lines (about every 5 % or 10 s) otherwise.

    Writes to standard error so that ``--json`` output on standard output stays clean.
    """

    def __init__(self, total: int, already: int = 0, *, live: bool | None = None,
                 stream: Any = None, label: str = "trials") -> None:
        self.total = total
        self.already = already
        self.count = 0
        self.successes = 0
        self.stream = stream if stream is not None else sys.stderr
        self.live = self.stream.isatty() if live is None else live
        self.label = label
        self._t0 = time.monotonic()
        self._last_print = -math.inf
        self._last_count = 0
        self._progress: Any = None
        self._task: Any = None

    def __enter__(self) -> ProgressView:
        if self.live and self.total:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._progress = Progress(
                TextColumn("[bold]eval"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TimeRemainingColumn(),
                console=Console(file=self.stream), transient=False,
            )
            self._progress.__enter__()
            self._task = self._progress.add_task("eval", total=self.total, rate="")
        elif self.total:
            self._say(f"eval: {self.total} {self.label} to run"
                      + (f" ({self.already} already in the results)" if self.already else ""))
        return self

    def _say(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    def _rate(self) -> str:
        dt = time.monotonic() - self._t0
        return f"{60.0 * self.count / dt:,.0f}/min" if dt > 0 and self.count else ""

    def update(self, row: dict[str, Any]) -> None:
        self.count += 1
        self.successes += bool(row.get("success"))
        if self._progress is not None:
            self._progress.update(self._task, advance=1, rate=self._rate())
            return
        now = time.monotonic()
        step = max(1, self.total // 20)
        if self.count == self.total or self.count - self._last_count >= step \
                or now - self._last_print >= 10.0:
            self._last_print = now
            self._last_count = self.count
            pct = 100.0 * self.count / self.total if self.total else 100.0
            self._say(f"eval: {self.count}/{self.total} {self.label} ({pct:.0f} %), "
                      f"{now - self._t0:.1f} s, {self._rate()}")

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.__exit__(None, None, None)
            self._progress = None
