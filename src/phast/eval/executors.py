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
units that were running, and units are taken from an iterable as workers free up (a
generator of a billion trials is never read ahead). Every worker ends with the process that
started it (:mod:`phast.eval.parent_watch`).
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from functools import partial
from typing import Any

from phast.eval.parent_watch import exit_with_parent, worker_init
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


def execute(specs: Iterable[TrialSpec], on_row: RowSink, *, workers: int = 1,
            dask: str | None = None, trial_fn: TrialFn = run_spec) -> int:
    """Run every spec on the reference engine (taken from ``specs`` as the workers free up);
    returns how many rows were delivered."""
    def each(unit: WorkUnit, result: UnitResult) -> None:
        for row in result.rows:
            on_row(row)

    units = (WorkUnit("reference", (s,)) for s in specs)
    return execute_units(units, each, workers=workers, dask=dask, trial_fn=trial_fn)


def execute_units(units: Iterable[WorkUnit], on_result: UnitSink, *, workers: int = 1,
                  dask: str | None = None, trial_fn: TrialFn = run_spec) -> int:
    """Run every unit (taken from ``units`` as the workers free up: a generator is never read
    ahead by more than a few units per worker); returns how many rows were delivered."""
    it = iter(units)
    first = next(it, None)
    if first is None:
        return 0
    todo = _chain(first, it)
    fn = partial(run_unit, trial_fn=trial_fn)
    warm = first.engine == BATCH
    if dask is not None:
        return _dask(todo, on_result, dask, fn, warm)
    if workers <= 1:
        return _serial(todo, on_result, fn)
    return _processes(todo, on_result, workers, fn, warm)


def _chain(first: WorkUnit, rest: Iterator[WorkUnit]) -> Iterator[WorkUnit]:
    yield first
    yield from rest


def _failed(unit: WorkUnit, exc: BaseException) -> TrialFailed:
    return TrialFailed(unit.specs[0], exc, len(unit.specs))


def _serial(units: Iterator[WorkUnit], on_result: UnitSink,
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


def _start_worker(parent_pid: int, warm: bool) -> None:
    """A local worker ends with the sweep and leaves Ctrl-C to it, which stops the sweep
    cleanly; for the batch engine it loads the kernels before its first unit."""
    worker_init(parent_pid)
    if warm:
        load_batch_kernels()


def _processes(units: Iterator[WorkUnit], on_result: UnitSink, workers: int,
               fn: Callable[[WorkUnit], UnitResult], warm: bool) -> int:
    ctx = multiprocessing.get_context("spawn")
    window = (2 if warm else 4) * workers
    done = 0
    pending: dict[Future[UnitResult], WorkUnit] = {}
    it = units
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_start_worker,
                               initargs=(os.getpid(), warm))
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


LOCAL = "local"
"""``--dask local`` (or ``local:N``, N workers): a Dask cluster of worker processes that this
process starts, and that ends with it."""


def dask_address_problem(address: str) -> str | None:
    """What is wrong with a ``--dask`` address, or ``None``: ``local``, ``local:N``, or a
    scheduler's ``[tcp://]HOST:PORT``."""
    if address == LOCAL:
        return None
    if address.startswith(LOCAL + ":"):
        n = address[len(LOCAL) + 1:]
        return None if n.isdigit() and 0 < int(n) <= 1024 else \
            f"local:N takes a number of workers (1-1024), not {n!r}"
    try:
        from distributed.comm.addressing import parse_address, parse_host_port
    except ImportError as exc:
        return f"needs dask.distributed ({exc})"
    try:
        scheme, location = parse_address(address, strict=False)
    except (ValueError, TypeError) as exc:
        return f"not a scheduler address ({exc}); give tcp://HOST:PORT or local"
    if scheme not in ("tcp", "tls", "inproc", "ws", "wss", "ucx"):
        return f"unknown protocol {scheme!r}; give tcp://HOST:PORT or local"
    if scheme in ("inproc", "ucx"):
        return None
    try:
        host, port = parse_host_port(location)
    except (ValueError, TypeError) as exc:
        return f"not a scheduler address ({exc}); give tcp://HOST:PORT or local"
    if not (host and 0 < int(port) < 65536):
        return "give tcp://HOST:PORT with a port in 1-65535, or local"
    return None


def _reach(address: str) -> None:
    """Fail fast, without Dask's client, if nothing listens at a TCP scheduler address."""
    from distributed.comm.addressing import parse_address, parse_host_port

    scheme, location = parse_address(address, strict=False)
    if scheme not in ("tcp", "tls"):
        return
    host, port = parse_host_port(location)
    import socket

    try:
        socket.create_connection((host, port), timeout=DASK_CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise ExecutorError(f"cannot reach the Dask scheduler at {address}: "
                            f"{exc.strerror or exc}") from None


def _quietly_collect() -> None:
    """Collect a Dask client that failed half-made now, without its late complaints."""
    import gc

    previous = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        gc.collect()
    finally:
        sys.unraisablehook = previous


def _client(address: str) -> tuple[Any, Any]:
    """A client of the scheduler at ``address`` and the local cluster it runs on (or
    ``None``)."""
    from distributed import Client, LocalCluster

    problem = dask_address_problem(address)
    if problem:
        raise ExecutorError(f"--dask {address}: {problem}")
    cluster = None
    try:
        if address == LOCAL or address.startswith(LOCAL + ":"):
            n = int(address.partition(":")[2] or (os.cpu_count() or 1))
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster, set_as_default=False)
            client.run(exit_with_parent)  # each worker process ends with this one
            return client, cluster
        _reach(address)
        return Client(address, timeout=f"{DASK_CONNECT_TIMEOUT_S}s", set_as_default=False), None
    except ExecutorError:
        raise
    except (OSError, TimeoutError, ValueError, RuntimeError) as exc:
        if cluster is not None:
            cluster.close()
        _quietly_collect()
        raise ExecutorError(f"cannot reach the Dask scheduler at {address}: {exc}") from None


def _dask(units: Iterator[WorkUnit], on_result: UnitSink, address: str,
          fn: Callable[[WorkUnit], UnitResult], warm: bool) -> int:
    try:
        from distributed import as_completed
    except ImportError as exc:  # pragma: no cover - dask is a declared dependency
        raise ExecutorError(f"--dask needs dask.distributed: {exc}") from None
    client, cluster = _client(address)
    try:
        threads = sum(client.nthreads().values()) or 1
        window = max(4, 2 * threads) if warm else max(16, 4 * threads)
        it = units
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
        if cluster is not None:
            cluster.close()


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
                TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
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

    @contextmanager
    def stage(self, text: str) -> Iterator[None]:
        """Show ``text`` while the block runs (work before the trials, such as compiling the
        batch kernels), then how long it took; the trials' rate and remaining time are
        measured from its end."""
        t0 = time.monotonic()
        task = None
        if self._progress is not None:
            task = self._progress.add_task(text, total=None, rate="")
        else:
            self._say(f"eval: {text} ...")
        try:
            yield
        finally:
            took = time.monotonic() - t0
            if self._progress is not None and task is not None:
                self._progress.update(task, total=1, completed=1,
                                      description=f"{text.split(' (')[0]}: {took:.1f} s")
                self._progress.reset(self._task, total=self.total)
            else:
                self._say(f"eval: ready after {took:.1f} s")
            self._t0 = time.monotonic()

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
