"""What a sweep will do, said before it starts: :class:`SweepPlan` (docs/design.md §6a).

``phast eval`` prints the plan before the first trial runs: how the trial count is made up
(scenes × participants × repetitions per cell, times the controllers and the operators),
how many trials run on each engine and why any asked of the batch engine go to the
reference engine (:func:`phast.eval.batch.support`, asked once per controller, scene and
operator: the reasons depend on nothing else), and a rough time.

The rough time comes from the measured throughput of full-length trials (60 s of trial time
at 100 Hz) per worker process, :data:`TRIALS_PER_MIN`, scaled to the sweep's trial length:
trials that end early (a pour done in 15 s) make the sweep faster than said, so the figure
is an upper estimate. The first sweep on a fresh install also compiles the batch kernels
(:data:`COMPILE_S` at most, docs/design.md §17).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

from phast.eval.trials import BATCH, REFERENCE, TrialSpec

FULL_TRIAL_TICKS = 6000
"""A full-length trial: 60 s at 100 Hz."""
TRIALS_PER_MIN = {REFERENCE: 228.0, BATCH: 12_600.0}
"""Full-length trials a minute per worker process on each engine, as measured by
``benchmarks/eval_throughput.py`` on the 2-core machine (docs/design.md §9)."""
COMPILE_S = 60.0
"""How long compiling the batch kernels takes at most, on the first run of a fresh install."""


def _plural(n: int, word: str) -> str:
    return f"{n:,} {word}{'' if n == 1 else 's'}"


@dataclass(frozen=True)
class SweepPlan:
    """The trials of a sweep before it runs (see the module docstring).

    ``scenes`` and ``participants`` are ``None`` for a sweep on one scene with the operator
    presets themselves; ``engines`` counts the trials still to run on each engine,
    ``reasons`` why trials go to the reference engine (reason → trials), ``estimate_s`` the
    rough time of the trials still to run.
    """

    trials: int
    controllers: tuple[str, ...]
    operators: tuple[str, ...]
    total: int
    already: int = 0
    scenes: int | None = None
    participants: int | None = None
    engine: str = BATCH
    engines: dict[str, int] = field(default_factory=dict)
    reasons: dict[str, int] = field(default_factory=dict)
    workers: int = 1
    estimate_s: float = 0.0

    @property
    def per_cell(self) -> int:
        return self.total // max(1, len(self.controllers) * len(self.operators))

    def lines(self) -> list[str]:
        """The plan in words, a line each."""
        parts = []
        if self.scenes is not None:
            parts.append(_plural(self.scenes, "scene"))
        if self.participants is not None:
            parts.append(f"{_plural(self.participants, 'participant')} per operator")
        parts.append(_plural(self.trials, "trial") if not parts
                     else _plural(self.trials, "repetition"))
        cell = " × ".join(parts)
        if len(parts) > 1:
            cell += f" = {_plural(self.per_cell, 'trial')}"
        out = [f"plan: {cell} per controller and operator",
               f"  × {_plural(len(self.controllers), 'controller')} "
               f"({', '.join(self.controllers)}) × {_plural(len(self.operators), 'operator')} "
               f"({', '.join(self.operators)}) = {_plural(self.total, 'trial')}"]
        todo = sum(self.engines.values())
        if self.already:
            out.append(f"  {self.already:,} already in the results: {todo:,} to run")
        for engine in (BATCH, REFERENCE):
            n = self.engines.get(engine, 0)
            if not n:
                continue
            line = f"  {n:,} on the {engine} engine"
            if engine == REFERENCE and self.engine == REFERENCE:
                line += " (asked for with --engine reference)"
            out.append(line)
            if engine == REFERENCE:
                out.extend(f"    {k:,} because {reason}" for reason, k in self.reasons.items())
        if todo:
            text = f"  rough time: {_duration(self.estimate_s)} on {_plural(self.workers, 'worker')}"
            if self.engines.get(BATCH):
                text += (f" (plus up to {COMPILE_S:.0f} s to compile the batch kernels on a "
                         "first run)")
            out.append(text)
        return out

    def text(self) -> str:
        return "\n".join(self.lines())


def _duration(seconds: float) -> str:
    if seconds < 60:
        return "under a minute"
    minutes = seconds / 60.0
    if minutes < 90:
        return f"about {math.ceil(minutes)} min"
    return f"about {minutes / 60.0:.1f} h"


def estimate_s(engines: dict[str, int], trial_ticks: int, workers: int) -> float:
    """The rough time (s) of ``engines`` (engine → trials) of ``trial_ticks`` ticks at most
    each, on ``workers`` worker processes (see the module docstring)."""
    scale = FULL_TRIAL_TICKS / max(1, trial_ticks)
    minutes = sum(n / (TRIALS_PER_MIN[e] * scale * max(1, workers)) for e, n in engines.items())
    return 60.0 * minutes


def engine_counts(cells: Iterable[tuple[TrialSpec, int]], engine: str,
                  support: Callable[[Sequence[TrialSpec]], list[str | None]] | None = None
                  ) -> tuple[dict[str, int], dict[str, int]]:
    """How many trials run on each engine when ``engine`` is asked for, and why trials go to
    the reference engine (reason → trials). ``cells`` are ``(spec, n)``: a spec of each
    controller, scene and operator and how many of the sweep's trials still to run are like
    it (the batch engine's reasons depend on nothing else), so a sweep of a billion trials is
    planned without going through them. ``support`` is :func:`phast.eval.batch.support`,
    asked once for all the cells."""
    engines: dict[str, int] = {}
    reasons: dict[str, int] = {}
    todo = [(spec, n) for spec, n in cells if n > 0]
    if engine == REFERENCE:
        total = sum(n for _, n in todo)
        return ({REFERENCE: total} if total else {}), reasons
    if support is None:
        from phast.eval.batch import support as batch_support

        support = batch_support
    # one call: support compiles each controller once for all the scenes it is asked about
    verdicts = support([spec for spec, _ in todo]) if todo else []
    for (_, n), why in zip(todo, verdicts, strict=True):
        where = BATCH if why is None else REFERENCE
        engines[where] = engines.get(where, 0) + n
        if why is not None:
            reasons[why] = reasons.get(why, 0) + n
    return engines, reasons
