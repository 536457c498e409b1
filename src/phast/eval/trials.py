"""One trial of a sweep: what defines it (:class:`TrialSpec`), how its seed is derived, and how
it runs (:func:`run_spec`, the sweep's trial function) into a ``trials.csv`` row.

A :class:`TrialSpec` carries everything a worker needs — the controller object (a PHAST tree
travels as its parsed structure, so a remote worker needs no access to the tree file), the
scene, the operator preset, the seed — and nothing of the process that made it, so it runs
the same in this process, in a worker process and on a Dask worker.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from phast.controller import Controller
from phast.inputs.presets import OperatorPreset
from phast.runtime.result import TrialResult
from phast.runtime.trial import TrialConfig, run_trial
from phast.scene.model import Scene
from phast.tasks.registry import TASKS

BATCH = "batch"
REFERENCE = "reference"
ENGINES = (BATCH, REFERENCE)
"""The engines a trial runs on: ``batch``, many kinematic trials at once in compiled kernels
(:mod:`phast.eval.batch`), and ``reference``, :func:`run_trial` (the specification); both give
the same row (docs/design.md §17). A row's ``engine`` column says which it ran on."""

TrialFn = Callable[["TrialSpec"], dict[str, Any]]
"""What a sweep calls once per trial: a spec in, a row (see :class:`~phast.eval.store.Columns`)
out."""


def trial_seed(base_seed: int, trial: int) -> int:
    """The seed of trial number ``trial`` of a sweep started with ``base_seed``.

    It depends on nothing else — not on the controller (every controller meets the same
    operator noise in trial ``i``), not on the order trials run in, not on the worker count.
    Derived through :class:`numpy.random.SeedSequence`, so sweeps with neighbouring base
    seeds share no trials. A trial is rerun alone with ``phast run ... --seed SEED``.
    """
    ss = np.random.SeedSequence([int(base_seed) & 0xFFFFFFFF, int(trial)])
    return int(ss.generate_state(1, dtype=np.uint32)[0] & 0x7FFFFFFF)


@dataclass(frozen=True)
class TrialSpec:
    """One trial: ``controller`` (its label in results) × ``operator`` × ``trial`` index;
    ``scene_id`` and ``participant`` name the scene and the participant (``preset``, a drawn
    :class:`~phast.inputs.presets.OperatorPreset`; ``None``: the operator preset itself)."""

    controller: str
    operator: str
    trial: int
    seed: int
    sim: str = "kinematic"
    rate_hz: float = 100.0
    duration_s: float | None = None
    policy: Controller | None = field(default=None, compare=False, repr=False)
    scene: Scene | None = field(default=None, compare=False, repr=False)
    scene_id: str = "default"
    participant: str = ""
    preset: OperatorPreset | None = field(default=None, compare=False, repr=False)

    @property
    def key(self) -> tuple[str, str, int]:
        """What identifies a finished trial in ``trials.csv``."""
        return (self.controller, self.operator, self.seed)

    def config(self) -> TrialConfig:
        if self.policy is None:
            raise ValueError(f"trial {self.key} has no controller")
        kw: dict[str, Any] = {}
        if self.scene is not None:
            kw["scene"] = self.scene
        operator: str | OperatorPreset = self.preset if self.preset is not None else self.operator
        return TrialConfig(self.policy, operator=operator, seed=self.seed,
                           rate_hz=self.rate_hz, duration_s=self.duration_s, sim=self.sim,
                           time_ticks=False, **kw)


def result_row(spec: TrialSpec, r: TrialResult, engine: str = REFERENCE) -> dict[str, Any]:
    """The ``trials.csv`` row of a trial's result (the columns of its task), run on
    ``engine``."""
    task = TASKS.get(r.task)
    row: dict[str, Any] = {
        "controller": spec.controller,
        "operator": spec.operator,
        "trial": spec.trial,
        "seed": spec.seed,
        "sim": spec.sim,
        "scene": spec.scene_id,
        "participant": spec.participant or spec.operator,
        "engine": engine,
        "success": bool(r.success),
        "reason": r.reason,
        "time_s": float(r.time_s),
    }
    for m in task.columns("outcome"):
        row[m.name] = _cast(m.kind, r.metrics[m.name])
    logged = r.counts.get("input", {})
    row.update({
        "path_m": float(r.path_m),
        "mode_switches": int(r.mode_switches),
        "mode_switch_s": float(logged.get("mode_switch_s", 0.0)),
        "phase_transitions": int(r.phase_transitions),
        "input_effort": float(logged.get("intent_effort", r.input_effort)),
        "no_phase_s": float(r.no_phase_s),
        "rejected_inputs": int(r.rejected_inputs),
        "held_ticks": int(r.held_ticks),
    })
    for m in task.columns("detail"):
        row[m.name] = _cast(m.kind, r.metrics[m.name])
    row["phase_time_s"] = dict(r.phase_time_s)
    return row


def _cast(kind: str, value: Any) -> Any:
    if value is None:
        return None
    return int(value) if kind == "int" else float(value)


def run_spec(spec: TrialSpec) -> dict[str, Any]:
    """The sweep's trial function: run ``spec`` in the closed loop and return its row."""
    return result_row(spec, run_trial(spec.config()))
