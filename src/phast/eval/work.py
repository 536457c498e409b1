"""Units of work: the trials of a sweep in the pieces that processes and Dask workers run.

A :class:`WorkUnit` is trials that run together on one engine — a batch for the batch
engine (:mod:`phast.eval.batch`), one trial for the reference engine
(:func:`~phast.eval.trials.run_spec`). :func:`plan_units` cuts a sweep's remaining trials
into units: with the batch engine, the trials the kernels can run are grouped by controller
into batches (the scenes and operators of a batch may differ), the others become reference
units, each with the reason; with the reference engine every trial is a unit of its own.
:func:`run_unit` runs one and returns a :class:`UnitResult`: the rows in the unit's order,
each saying in its ``engine`` column where it ran.

A unit's rows reach ``trials.csv`` one complete line at a time, so an interrupted sweep
keeps every row written, and resuming runs exactly the trials that are missing — a batch cut
short is not repeated in full, nor are its written rows run twice.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from phast.eval.trials import BATCH, ENGINES, REFERENCE, TrialFn, TrialSpec, run_spec

MIN_BATCH = 16
"""The smallest batch :func:`plan_units` makes (unless fewer trials are left)."""
MAX_BATCH = 512
"""The largest: bounds a worker's memory and how much an interruption abandons."""
PLAN_WINDOW = 50_000
"""How many trials :class:`UnitStream` takes from its iterable at a time to cut into units:
a sweep of any size is planned in bounded memory."""


@dataclass(frozen=True)
class WorkUnit:
    """Trials that run together on ``engine`` (``"batch"`` or ``"reference"``)."""

    engine: str
    specs: tuple[TrialSpec, ...]

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"unknown engine {self.engine!r} (choose from {', '.join(ENGINES)})")


@dataclass(frozen=True)
class UnitResult:
    """A unit's rows, in its order, and why some of a batch's trials ran on the reference
    engine (reason → trials)."""

    rows: list[dict[str, Any]]
    fallbacks: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class UnitPlan:
    """The units of a sweep and why trials that the batch engine was asked for run on the
    reference engine (reason → trials)."""

    units: list[WorkUnit]
    fallbacks: dict[str, int] = field(default_factory=dict)


def batch_size(trials: int, workers: int) -> int:
    """Trials per batch: enough batches for every worker to have several in turn (so the
    load evens out and an interruption abandons little), within
    [:data:`MIN_BATCH`, :data:`MAX_BATCH`]."""
    return max(MIN_BATCH, min(MAX_BATCH, math.ceil(trials / (4 * max(1, workers)))))


def plan_units(specs: Sequence[TrialSpec], engine: str, *, workers: int = 1,
               size: int | None = None) -> UnitPlan:
    """Cut ``specs`` into units for ``engine`` (see the module docstring). Batches keep the
    specs' order within a controller and take turns between controllers, so that an
    interrupted sweep has about as many trials in every cell."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r} (choose from {', '.join(ENGINES)})")
    if engine == REFERENCE:
        return UnitPlan([WorkUnit(REFERENCE, (s,)) for s in specs])
    from phast.eval.batch import support

    reasons = support(specs)
    fallbacks: dict[str, int] = {}
    single: list[WorkUnit] = []
    groups: dict[int, list[TrialSpec]] = {}
    for spec, reason in zip(specs, reasons, strict=True):
        if reason is None:
            groups.setdefault(id(spec.policy), []).append(spec)
        else:
            fallbacks[reason] = fallbacks.get(reason, 0) + 1
            single.append(WorkUnit(REFERENCE, (spec,)))
    n = size or batch_size(sum(len(g) for g in groups.values()), workers)
    chunked = [[WorkUnit(BATCH, tuple(g[i:i + n])) for i in range(0, len(g), n)]
               for g in groups.values()]
    units: list[WorkUnit] = []
    for k in range(max((len(c) for c in chunked), default=0)):
        units.extend(c[k] for c in chunked if k < len(c))
    return UnitPlan(units + single, fallbacks)


class UnitStream:
    """The units of a sweep planned as they are taken: :func:`plan_units` on every
    :data:`PLAN_WINDOW` trials of ``specs`` in turn, so that a generator of a billion trials
    is never held whole. ``fallbacks`` grows as windows are planned."""

    def __init__(self, specs: Iterable[TrialSpec], engine: str, *, workers: int = 1,
                 size: int | None = None, window: int = PLAN_WINDOW) -> None:
        if engine not in ENGINES:
            raise ValueError(f"unknown engine {engine!r} (choose from {', '.join(ENGINES)})")
        self._specs = iter(specs)
        self._engine = engine
        self._workers = workers
        self._size = size
        self._window = window
        self.fallbacks: dict[str, int] = {}

    def __iter__(self) -> Iterator[WorkUnit]:
        while True:
            chunk = [s for _, s in zip(range(self._window), self._specs, strict=False)]
            if not chunk:
                return
            planned = plan_units(chunk, self._engine, workers=self._workers, size=self._size)
            for reason, n in planned.fallbacks.items():
                self.fallbacks[reason] = self.fallbacks.get(reason, 0) + n
            yield from planned.units


def run_unit(unit: WorkUnit, trial_fn: TrialFn = run_spec) -> UnitResult:
    """Run a unit where it is (this process, a worker process, a Dask worker)."""
    if unit.engine == REFERENCE:
        return UnitResult([trial_fn(s) for s in unit.specs])
    from phast.eval.batch import run_batch

    run = run_batch(unit.specs)
    fallbacks: dict[str, int] = {}
    for reason in run.reasons.values():
        fallbacks[reason] = fallbacks.get(reason, 0) + 1
    return UnitResult(run.rows, fallbacks)


def load_batch_kernels() -> None:
    """Load (or compile) the batch kernels in this process: a one-tick batch."""
    from phast.eval.batch import warm_up

    warm_up()


def batch_kernels_cached() -> bool:
    """Whether the disk cache holds the batch kernels of this installation (else the first
    sweep compiles them)."""
    from phast.kernels import cached

    return cached()
