"""The batch engine: many kinematic trials stepped at once by compiled kernels.

:func:`run_batch` takes trial specs (:class:`~phast.eval.trials.TrialSpec`) and returns
their ``trials.csv`` rows in the same order, each the row the reference engine
(:func:`~phast.eval.trials.run_spec`) gives for that spec. Specs the kernels cannot run
(:func:`unsupported_reason`: another robot, an input that is not an operator preset, a
controller or node the tables cannot hold, a scene they cannot do) and trials the
kernels gave up on (a robot fault) run on the reference engine; :class:`BatchRun` says which
ran where and why.

How a group of specs with the same controller runs:

1. every trial gets its records — the trial's (:mod:`~phast.eval.batch.scenes`), the
   operator's (:func:`~phast.inputs.operators.operator_constants`) and its participant's
   draws (:mod:`~phast.inputs.person`), the loop's state and the task's own: the records of
   the trial's task object, made as the reference engine makes it (``start``, then the
   operator's plan settings — the preset's, then the participant's perception errors, as
   ``SimulatedOperator.start`` hands them to the plan), its tables placed in the batch's data
   array — and its world arrays;
2. time advances in chunks of ``chunk_ticks``: the noise of the chunk is drawn for the
   trials still running (:class:`~phast.inputs.noise.TrialNoise`), then
   :func:`~phast.kernels.loop.run_chunk` steps them; finished trials drop out of the live
   list;
3. the final states become rows (:mod:`~phast.eval.batch.rows`): the task object, handed
   its end state, reports its outcome and metrics as it always does.

Memory is bounded by ``max_trials × chunk_ticks`` noise rows and the delay rings, whatever
the trial length; larger groups run as several batches.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from phast.arith.operator import OPERATOR as OPERATOR_TYPE
from phast.arith.operator import SAMPLE_FIELDS
from phast.eval.batch.assist import assist_unsupported, fill_assist
from phast.eval.batch.nodes import PairModels, fill_nodes, needs_unsupported, node_arrays
from phast.eval.batch.person import person_arrays
from phast.eval.batch.program import BatchUnsupported, Layout, Program, compile_controller
from phast.eval.batch.rows import batch_row, trial_result
from phast.eval.batch.scenes import fill_objects, fill_trial, trial_ticks
from phast.eval.trials import BATCH, REFERENCE, TrialSpec, run_spec
from phast.inputs.interfaces import operator_switches
from phast.inputs.noise import TrialNoise
from phast.inputs.operators import operator_constants
from phast.inputs.person import TrialPerson, draw_trial_person, plan_settings
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.kernels.loop import run_chunk, work_space
from phast.kernels.records import ENDED_BY_TASK, FAULT, STATE_TYPE, TRIAL, Record
from phast.runtime.trial import check_duration_s, check_rate_hz
from phast.scene import Scene, load_scene
from phast.tasks.base import DataBank, Task, TaskError
from phast.tasks.registry import task_class

DEFAULT_CHUNK_TICKS = 500
"""Ticks per chunk (5 s at 100 Hz): the noise buffers hold this many rows per trial."""
DEFAULT_MAX_TRIALS = 1024
"""Trials stepped together at most; larger groups run as consecutive batches."""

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


def _preset_of(spec: TrialSpec) -> OperatorPreset:
    """The trial's operator: its drawn participant, else its preset (as
    ``TrialSpec.config`` gives the reference)."""
    if spec.preset is not None:
        return spec.preset
    op: Any = spec.operator
    if isinstance(op, OperatorPreset):
        return op
    if isinstance(op, str) and op in PRESETS:
        return PRESETS.get(op)
    raise BatchUnsupported(f"input {op!r} is not a simulated operator preset")


@dataclass(frozen=True)
class _Prepared:
    program: Program
    task: type[Task]
    scenes: dict[int, str | None] = field(default_factory=dict, compare=False)
    """Scene (by id) → why the trials cannot run in it on the kernels, or ``None``."""


def _hooked(task: type[Task]) -> None:
    """Raise :class:`BatchUnsupported` unless ``task``'s records name hooks (a task the
    kernels can run: :func:`phast.arith.tasks.implement_hooks`)."""
    if getattr(getattr(task, "STATE", None), "hooks", None) is None:
        raise BatchUnsupported(f"the task {task.NAME!r} ({task.__name__}) has no records with "
                               "hooks for the kernels")


def _prepare(spec: TrialSpec, cache: dict[tuple[int, int, Layout], _Prepared]) -> _Prepared:
    """What the kernels need to run ``spec``, or :class:`BatchUnsupported` with the reason."""
    if spec.sim != "kinematic":
        raise BatchUnsupported(f"the {spec.sim!r} robot runs on the reference engine")
    _preset_of(spec)
    if spec.policy is None:
        raise BatchUnsupported("the spec has no controller")
    problem = check_rate_hz(spec.rate_hz) or check_duration_s(spec.duration_s)
    if problem:
        raise BatchUnsupported(problem)
    scene = _scene_of(spec)
    try:
        task = task_class(scene)
    except TaskError as exc:
        raise BatchUnsupported(str(exc)) from None
    world = scene.build_world()
    layout = Layout.of(world)
    key = (id(spec.policy), id(task), layout)
    if key not in cache:
        _hooked(task)
        cache[key] = _Prepared(compile_controller(spec.policy, layout), task)
    prepared = cache[key]
    if id(scene) not in prepared.scenes:
        prepared.scenes[id(scene)] = assist_unsupported(prepared.program, world) \
            or needs_unsupported(prepared.program, scene)
    why = prepared.scenes[id(scene)]
    if why:
        raise BatchUnsupported(why)
    return prepared


def unsupported_reason(spec: TrialSpec) -> str | None:
    """Why ``spec`` must run on the reference engine, or ``None`` if the kernels can run it."""
    return support([spec])[0]


def support(specs: Sequence[TrialSpec]) -> list[str | None]:
    """For each spec, why it must run on the reference engine, or ``None`` if the kernels
    can run it (controllers are compiled once per controller, scene and task)."""
    cache: dict[tuple[int, int, Layout], _Prepared] = {}
    verdicts: dict[tuple[Any, ...], str | None] = {}
    out: list[str | None] = []
    for spec in specs:
        key = (id(spec.policy), id(spec.scene), spec.sim, spec.operator, id(spec.preset),
               spec.rate_hz, spec.duration_s)
        if key not in verdicts:
            try:
                _prepare(spec, cache)
            except BatchUnsupported as exc:
                verdicts[key] = str(exc)
            else:
                verdicts[key] = None
        out.append(verdicts[key])
    return out


def warm_up(say: Callable[[str], None] | None = None) -> None:
    """Load the kernels (compiling them if the disk cache has none yet): one trial of one
    tick of the default scene, so that the first batch of a sweep runs at full speed. When
    they must be compiled, ``say`` is told so before and how long it took after."""
    from phast.baselines.direct import DirectController
    from phast.kernels import cached

    cold = say is not None and not cached()
    if cold and say is not None:
        say("compiling the batch kernels for this installation (once after an install or an "
            "update; a minute or so)")
    t0 = time.monotonic()
    run_batch([TrialSpec("warm-up", "ideal", 0, 0, duration_s=0.01,
                         policy=DirectController())])
    if cold and say is not None:
        say(f"compiled the batch kernels in {time.monotonic() - t0:.0f} s")


def run_batch(specs: Sequence[TrialSpec], *, chunk_ticks: int = DEFAULT_CHUNK_TICKS,
              max_trials: int = DEFAULT_MAX_TRIALS) -> BatchRun:
    """Run every spec (see the module docstring); rows come back in spec order."""
    if chunk_ticks < 1 or max_trials < 1:
        raise ValueError("chunk_ticks and max_trials must be at least 1")
    rows: list[dict[str, Any] | None] = [None] * len(specs)
    engines = [REFERENCE] * len(specs)
    reasons: dict[int, str] = {}
    cache: dict[tuple[int, int, Layout], _Prepared] = {}
    groups: dict[int, tuple[_Prepared, list[int]]] = {}
    for i, spec in enumerate(specs):
        try:
            prepared = _prepare(spec, cache)
        except BatchUnsupported as exc:
            reasons[i] = str(exc)
            continue
        groups.setdefault(id(prepared), (prepared, []))[1].append(i)
    for prepared, members in groups.values():
        for at in range(0, len(members), max_trials):
            part = members[at:at + max_trials]
            done = _run_group([specs[i] for i in part], prepared, chunk_ticks)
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


def _run_group(specs: Sequence[TrialSpec], prepared: _Prepared,
               chunk_ticks: int) -> list[dict[str, Any] | None]:
    """Run trials that share a controller and a task; ``None`` for a trial the kernels gave
    up on."""
    program, task_type = prepared.program, prepared.task
    n = len(specs)
    layout = program.layout
    n_obj = len(layout.objects)
    bank = DataBank()
    trial = np.zeros(n, TRIAL)
    oper = OPERATOR_TYPE.zeros(n)
    state = STATE_TYPE.zeros(n)
    task_params = task_type.PARAMS.zeros(n)
    task_state = task_type.STATE.zeros(n)
    obj = np.zeros((n, n_obj, 7))
    radius = np.zeros((n, n_obj))
    keypoints = np.zeros((n, n_obj, max(1, layout.max_keypoints), 3))
    nodes = node_arrays(program, n)
    models = PairModels()
    noises: list[TrialNoise] = []
    people: list[TrialPerson] = []
    tasks: list[Task] = []
    interface = str(specs[0].policy.interface)  # type: ignore[union-attr]
    switches = operator_switches(interface)
    # Trials share scenes, rates and presets: set each combination up once, copy it after
    # (a task whose start draws from the trial's seed gets an object per trial; a
    # participant's perception errors, drawn per trial, make the plan's settings).
    firsts: dict[tuple[int, float, float | None], int] = {}
    by_scene: dict[tuple[int, float, float | None, int], Task] = {}
    operators: dict[tuple[int, float], int] = {}
    plans: dict[tuple[int, int, tuple[tuple[str, float], ...]], int] = {}
    seeded = task_type.SEEDED_START
    for i, spec in enumerate(specs):
        sc = _scene_of(spec)
        preset = _preset_of(spec)
        key = (id(sc), spec.rate_hz, spec.duration_s)
        first = firsts.setdefault(key, i)
        if first == i:
            world = sc.build_world()
            fill_trial(trial[i], sc, world, layout, spec.rate_hz, spec.duration_s)
            fill_assist(trial[i], world, layout, program, bank)
            fill_objects(obj[i], radius[i], keypoints[i], world, layout)
        else:
            trial[i] = trial[first]
            obj[i] = obj[first]
            radius[i] = radius[first]
            keypoints[i] = keypoints[first]
        task_key = (*key, spec.seed if seeded else 0)
        if task_key not in by_scene:
            task = task_type(sc, sc.build_world())
            task.start(spec.seed)
            by_scene[task_key] = task
        task = by_scene[task_key]
        tasks.append(task)
        settings = plan_settings(preset, spec.seed, task_type.PLAN_SETTINGS)
        plan_first = plans.setdefault((id(task), id(preset), tuple(settings.items())), i)
        if plan_first == i:
            # as SimulatedOperator.start hands them to the task's plan
            task.operator_plan(settings)
            task_type.PARAMS.put(task.params, task_params[i])
            task_type.STATE.put(task.state, task_state[i])
            for name, offset in task.place_tables(bank).items():
                task_params[i][name] = offset
        else:
            task_params[i] = task_params[plan_first]
            task_state[i] = task_state[plan_first]
        dt = float(trial[i]["dt"])
        op_first = operators.setdefault((id(preset), dt), i)
        if op_first == i:
            OPERATOR_TYPE.put(operator_constants(preset, interface, dt), oper[i])
        else:
            oper[i] = oper[op_first]
        start_state(state[i], trial[i], obj[i], program)
        fill_nodes(nodes, i, program, sc, bank, models, int(trial[i]["n_goals"]))
        noises.append(TrialNoise(preset, spec.seed, int(trial[i]["n_ticks"]) + 1, dt))
        people.append(draw_trial_person(preset, spec.seed, int(trial[i]["n_ticks"]) + 1, dt,
                                        switches))
    person = person_arrays(people)
    data = bank.array()
    obs_ring = np.zeros((n, int(oper["see"].max()) + 1, task_type.OBS_FIELDS))
    send_ring = np.zeros((n, int(oper["send"].max()) + 1, SAMPLE_FIELDS))
    k_buf = int(min(chunk_ticks, trial["n_ticks"].max()))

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
    live = np.arange(n, dtype=np.int64)
    k0 = 0
    arrays = program.arrays
    work = work_space()
    while live.size:
        count = k_buf
        for i in live.tolist():
            z = noises[i]
            if z.silent:
                continue
            z.fill(k0, min(count, int(trial[i]["n_ticks"]) - k0), motor[i], signal[i],
                   decoder[i], tremor[i])
        run_chunk(arrays, live, k0, k0 + count, state, trial, oper, task_params, task_state,
                  data, obj, radius, keypoints, phase_time, obs_ring, send_ring, motor, signal,
                  decoder, tremor, drops, n_drops, person, nodes, work)
        live = live[state["done"][live] == 0]
        k0 += count
    out: list[dict[str, Any] | None] = []
    for i, spec in enumerate(specs):
        s = state[i]
        if int(s["reason"]) == FAULT:
            out.append(None)
            continue
        ended = int(s["reason"]) == ENDED_BY_TASK
        task = tasks[i]
        task_type.STATE.take(task_state[i], task.state)
        outcome = task.outcome(float(s["end_s"])) if ended else None
        result = trial_result(spec, program, task_type, s, phase_time[i],
                              float(trial[i]["dt"]), bool(trial[i]["limit_is_duration"]),
                              outcome, task.metrics())
        out.append(batch_row(spec, result))
    return out


def start_state(s: Record, sc: Record, obj: np.ndarray, program: Program) -> None:
    """A trial's loop state at its start (what ``run_trial`` and the parts' ``connect`` /
    ``reset`` / ``start`` set; the records' own start values are the rest)."""
    s["ee"] = sc["ee_start"]
    s["target"] = sc["ee_start"]
    s["previous"] = sc["ee_start"]
    s["current"] = program.arrays.initial
    s["last_pos"] = obj[int(sc["controlled"]), :3]
    s["locked_goal"] = 0 if int(sc["n_goals"]) == 1 else -1


def trial_ticks_of(spec: TrialSpec) -> int:
    """How many ticks ``spec`` runs at most."""
    return trial_ticks(_scene_of(spec), spec.rate_hz, spec.duration_s)[1]
