"""What a sweep is asked (:class:`EvalOptions`) and what it produced (:class:`EvalOutcome`)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from phast.eval.trials import BATCH, TrialFn, run_spec
from phast.observers.trace import Trace

if TYPE_CHECKING:
    from phast.eval.plan import SweepPlan
from phast.scene.model import Scene
from phast.tasks.base import Task

DEFAULT_BASELINES = ("direct",)
STUDY_BASELINES = ("direct", "direct6", "autoswitch", "blend", "auto")
"""The baselines of a study (``--scenes random:N`` or ``--participants M``) by default."""
DEFAULT_TRIALS = 100
"""Trials per controller × operator on one scene with the operator presets, by default."""
STUDY_TRIALS = 1
"""Repetitions per scene × participant in a study, by default: every scene and participant
is a trial already (``random:6`` with 2 participants is 12 trials per cell)."""


def default_trials(scenes: str, participants: int | None) -> int:
    """``--trials``'s default: :data:`STUDY_TRIALS` in a study (randomised scenes or drawn
    participants), else :data:`DEFAULT_TRIALS`."""
    return STUDY_TRIALS if scenes != "default" or participants is not None else DEFAULT_TRIALS


@dataclass
class EvalOptions:
    """The options of ``phast eval`` (``None`` means the default).

    ``engine``: ``"batch"`` runs the trials the batch kernels can run there and the others on
    the reference engine; ``"reference"`` runs every trial on the reference engine.
    ``batch_size``: trials per batch (default: chosen from the trial and worker counts).
    ``trial_fn`` replaces the reference engine's trial function (tests); a sweep with one of
    its own runs every trial through it. ``on_plan`` is called with the sweep's
    :class:`~phast.eval.plan.SweepPlan` once it is known, before the first trial runs.
    """

    trees: Sequence[str] | None = None
    main: str | None = None
    baselines: Sequence[str] = DEFAULT_BASELINES
    operators: Sequence[str] | None = None
    trials: int = 100
    sim: str = "kinematic"
    seed: int = 0
    workers: int | None = None
    dask: str | None = None
    out: str | os.PathLike[str] = "eval-out"
    scene: str | None = None
    rate_hz: float = 100.0
    duration_s: float | None = None
    figures: bool = True
    progress: bool | None = None
    engine: str = BATCH
    batch_size: int | None = None
    trial_fn: TrialFn = run_spec
    scenes: str = "default"
    participants: int | None = None
    on_plan: Callable[[SweepPlan], None] | None = None


@dataclass
class EvalOutcome:
    """What a sweep produced: its rows, its summary, and what its figures are drawn from.

    ``engine`` is the engine asked for, ``engines`` how many of the rows ran on each, and
    ``fallbacks`` why trials of this run went to the reference engine instead of the batch
    engine (reason → trials).
    """

    out: Path
    summary: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    ran: int
    skipped: int
    dropped: int
    controllers: list[str]
    operators: list[str]
    scene: Scene
    task: type[Task]
    authoring: dict[str, Any] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    traces: dict[str, tuple[dict[str, Any], Trace]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    design: dict[str, Any] = field(default_factory=dict)
    """The scenes and participants (``design.json``), when the sweep has a study design."""
    comparisons: list[dict[str, Any]] = field(default_factory=list)
    trees: list[str] = field(default_factory=list)
    validation: list[dict[str, Any]] = field(default_factory=list)
    engine: str = BATCH
    engines: dict[str, int] = field(default_factory=dict)
    fallbacks: dict[str, int] = field(default_factory=dict)
    plan: SweepPlan | None = None
    """What the sweep said it would do before it started."""
