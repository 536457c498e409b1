"""The batch engine: many kinematic trials stepped at once by compiled kernels.

:func:`run_batch` takes trial specs (:class:`~phast.eval.trials.TrialSpec`) and returns
their ``trials.csv`` rows in the same order, each exactly the row the reference engine
(:func:`~phast.eval.trials.run_spec`) gives for that spec. Specs the kernels cannot run
(:func:`unsupported_reason`: another simulation, an input source that is not a simulated
operator preset, a controller or node that is not built in) and trials the kernels gave up
on (a robot fault) run on the reference engine; :class:`BatchRun` says which ran where.

How a group of specs with the same controller runs:

1. every trial gets its scene, operator and state records and its world arrays
   (:mod:`~phast.eval.batch.scenes`, :mod:`~phast.eval.batch.operators`,
   :mod:`~phast.eval.batch.layout`);
2. time advances in chunks of ``chunk_ticks``: the noise of the chunk is drawn for the
   trials still running (:class:`~phast.eval.batch.noise.TrialNoise`), then
   :func:`~phast.eval.batch.kernels.loop.run_chunk` steps them; finished trials drop out
   of the live list;
3. the final states become rows (:mod:`~phast.eval.batch.rows`).

Memory is bounded by ``max_trials × chunk_ticks`` noise rows and the delay rings, whatever
the trial length; larger groups run as several batches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from phast.eval.batch.kernels import loop as kernels
from phast.eval.batch.layout import FAULT, OBS_FIELDS, OPERATOR, SAMPLE_FIELDS, SCENE, STATE, Record
from phast.eval.batch.noise import TrialNoise
from phast.eval.batch.operators import fill_operator
from phast.eval.batch.program import BatchUnsupported, Layout, Program, compile_controller
from phast.eval.batch.rows import batch_row, trial_result
from phast.eval.batch.scenes import (
    TableBank,
    fill_objects,
    fill_scene,
    start_distance,
    trial_ticks,
)
from phast.eval.trials import TrialSpec, run_spec
from phast.inputs.operators import PRESETS, OperatorPreset
from phast.scene import Scene, load_scene

DEFAULT_CHUNK_TICKS = 500
"""Ticks per chunk (5 s at 100 Hz): the noise buffers hold this many rows per trial."""
DEFAULT_MAX_TRIALS = 1024
"""Trials stepped together at most; larger groups run as consecutive batches."""

BATCH = "batch"
REFERENCE = "reference"


@dataclass
class BatchRun:
    """Rows in spec order, the engine each trial ran on, and why a trial did not run on the
    batch engine (by position in the specs)."""

    rows: list[dict[str, Any]]
    engines: list[str]
    reasons: dict[int, str] = field(default_factory=dict)

    @property
    def batch_count(self) -> int:
        return sum(e == BATCH for e in self.engines)


_DEFAULT_SCENE: list[Scene] = []


def _scene_of(spec: TrialSpec) -> Scene:
    if spec.scene is not None:
        return spec.scene
    if not _DEFAULT_SCENE:
        _DEFAULT_SCENE.append(load_scene())
    return _DEFAULT_SCENE[0]


def _preset_of(spec: TrialSpec) -> OperatorPreset | None:
    op: Any = spec.operator
    if isinstance(op, OperatorPreset):
        return op
    if isinstance(op, str):
        return PRESETS.get(op)
    return None


def _prepare(spec: TrialSpec, programs: dict[tuple[int, Layout], Program]) -> Program:
    """The spec's program, or :class:`BatchUnsupported` with the reason."""
    if spec.sim != "kinematic":
        raise BatchUnsupported(f"the {spec.sim!r} simulation runs on the reference engine")
    if _preset_of(spec) is None:
        raise BatchUnsupported(f"input {spec.operator!r} is not a simulated operator preset")
    if spec.policy is None:
        raise BatchUnsupported("the spec has no controller")
    rate = spec.rate_hz
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0.0):
        raise BatchUnsupported(f"rate {rate!r} Hz is not a positive number")
    if spec.duration_s is not None and not (math.isfinite(spec.duration_s)
                                            and spec.duration_s > 0.0):
        raise BatchUnsupported(f"duration {spec.duration_s!r} s is not a positive number")
    world = _scene_of(spec).build_world()
    if world.grasped is None or not world.has("cup"):
        raise BatchUnsupported("the scene is not a pour with a grasped bottle and a cup")
    layout = Layout.of(world)
    key = (id(spec.policy), layout)
    if key not in programs:
        programs[key] = compile_controller(spec.policy, layout)
    return programs[key]


def unsupported_reason(spec: TrialSpec) -> str | None:
    """Why ``spec`` must run on the reference engine, or ``None`` if the kernels can run it."""
    try:
        _prepare(spec, {})
    except BatchUnsupported as exc:
        return str(exc)
    return None


def run_batch(specs: Sequence[TrialSpec], *, chunk_ticks: int = DEFAULT_CHUNK_TICKS,
              max_trials: int = DEFAULT_MAX_TRIALS) -> BatchRun:
    """Run every spec (see the module docstring); rows come back in spec order."""
    if chunk_ticks < 1 or max_trials < 1:
        raise ValueError("chunk_ticks and max_trials must be at least 1")
    rows: list[dict[str, Any] | None] = [None] * len(specs)
    engines = [REFERENCE] * len(specs)
    reasons: dict[int, str] = {}
    programs: dict[tuple[int, Layout], Program] = {}
    groups: dict[int, list[int]] = {}
    by_id: dict[int, Program] = {}
    for i, spec in enumerate(specs):
        try:
            program = _prepare(spec, programs)
        except BatchUnsupported as exc:
            reasons[i] = str(exc)
            continue
        groups.setdefault(id(program), []).append(i)
        by_id[id(program)] = program
    for pid, members in groups.items():
        for at in range(0, len(members), max_trials):
            part = members[at:at + max_trials]
            done = _run_group([specs[i] for i in part], by_id[pid], chunk_ticks)
            for i, row in zip(part, done, strict=True):
                if row is None:
                    reasons[i] = "the kinematic state became invalid in the batch kernels"
                else:
                    rows[i] = row
                    engines[i] = BATCH
    for i, spec in enumerate(specs):
        if rows[i] is None:
            rows[i] = run_spec(spec)
    return BatchRun([r for r in rows if r is not None], engines, reasons)


def _run_group(specs: Sequence[TrialSpec], program: Program,
               chunk_ticks: int) -> list[dict[str, Any] | None]:
    """Run trials that share a controller; ``None`` for a trial the kernels gave up on."""
    n = len(specs)
    layout = program.layout
    n_obj = len(layout.objects)
    bank = TableBank()
    scene = np.zeros(n, SCENE)
    oper = np.zeros(n, OPERATOR)
    state = np.zeros(n, STATE)
    obj = np.zeros((n, n_obj, 7))
    radius = np.zeros((n, n_obj))
    keypoints = np.zeros((n, n_obj, max(1, layout.max_keypoints), 3))
    noises: list[TrialNoise] = []
    interface = str(getattr(specs[0].policy, "interface", "assisted"))
    # Trials share scenes, rates and presets: set each combination up once, copy it after.
    setups: dict[tuple[int, float, float | None], int] = {}
    operators: dict[tuple[int, int, float], int] = {}
    distance: dict[int, float] = {}
    for i, spec in enumerate(specs):
        sc = _scene_of(spec)
        preset = _preset_of(spec)
        assert preset is not None
        key = (id(sc), spec.rate_hz, spec.duration_s)
        first = setups.setdefault(key, i)
        if first == i:
            world = sc.build_world()
            fill_scene(scene[i], sc, world, layout, spec.rate_hz, spec.duration_s, bank)
            fill_objects(obj[i], radius[i], keypoints[i], world, layout)
            distance[i] = start_distance(world)
        else:
            scene[i] = scene[first]
            obj[i] = obj[first]
            radius[i] = radius[first]
            keypoints[i] = keypoints[first]
        dt = float(scene[i]["dt"])
        op_first = operators.setdefault((id(preset), id(sc), dt), i)
        if op_first == i:
            fill_operator(oper[i], preset, sc, sc.build_world(), interface, dt, bank)
        else:
            oper[i] = oper[op_first]
        start_state(state[i], scene[i], oper[i], obj[i], program, distance[first])
        noises.append(TrialNoise(preset, spec.seed, int(scene[i]["n_ticks"]) + 1, dt))
    surface, onset = bank.arrays()
    obs_ring = np.zeros((n, int(oper["see"].max()) + 1, OBS_FIELDS))
    send_ring = np.zeros((n, int(oper["send"].max()) + 1, SAMPLE_FIELDS))
    k_buf = int(min(chunk_ticks, scene["n_ticks"].max()))

    def buffer(flag: str) -> np.ndarray:
        return np.zeros((n, k_buf if oper[flag].any() else 1, 3))

    motor, signal, decoder, tremor = (buffer(f) for f in ("motor", "signal", "decoder",
                                                          "tremor"))
    n_drops = np.array([len(z.drops) for z in noises], dtype=np.int64)
    drops = np.zeros((n, max(1, int(n_drops.max(initial=0))), 2), dtype=np.int64)
    for i, z in enumerate(noises):
        if z.drops:
            drops[i, :len(z.drops)] = z.drops
    phase_time = np.zeros((n, len(program.phase_names) + 1))
    kernels.start_trials(state, scene, obj, surface)
    live = np.arange(n, dtype=np.int64)
    k0 = 0
    arrays = program.arrays
    while live.size:
        count = k_buf
        for i in live.tolist():
            z = noises[i]
            if z.silent:
                continue
            z.fill(k0, min(count, int(scene[i]["n_ticks"]) - k0), motor[i], signal[i],
                   decoder[i], tremor[i])
        kernels.run_chunk(arrays, live, k0, k0 + count, state, scene, oper, obj, radius,
                          keypoints, phase_time, obs_ring, send_ring, motor, signal, decoder,
                          tremor, drops, n_drops, surface, onset)
        live = live[state["done"][live] == 0]
        k0 += count
    out: list[dict[str, Any] | None] = []
    for i, spec in enumerate(specs):
        s = state[i]
        if int(s["reason"]) == FAULT:
            out.append(None)
            continue
        result = trial_result(spec, program, s, phase_time[i], float(scene[i]["dt"]),
                              float(scene[i]["target_ml"]))
        out.append(batch_row(spec, result))
    return out


def start_state(s: Record, sc: Record, op: Record, obj: np.ndarray, program: Program,
                 distance_m: float) -> None:
    """A trial's state at its start (what ``run_trial`` and the components' ``reset`` /
    ``start`` set)."""
    s["ee"] = sc["ee_start"]
    s["target"] = sc["ee_start"]
    s["previous"] = sc["ee_start"]
    s["volume_m3"] = sc["volume0_m3"]
    s["in_bottle_ml"] = sc["in_bottle0_ml"]
    s["t_u"] = -math.inf
    s["current"] = program.arrays.initial
    s["toward"] = (1.0, 0.0, 0.0)
    s["margin_deg"] = op["margin0_deg"]
    s["i_toward"] = (1.0, 0.0, 0.0)
    s["hold_until"] = -1.0
    s["wait_until"] = -1.0
    s["switch_until"] = -math.inf
    s["dist_at_max_m"] = distance_m
    s["min_clear_m"] = math.inf
    s["last_pos"] = obj[int(sc["controlled"]), :3]


def trial_ticks_of(spec: TrialSpec) -> int:
    """How many ticks ``spec`` runs at most."""
    return trial_ticks(_scene_of(spec), spec.rate_hz, spec.duration_s)[1]
