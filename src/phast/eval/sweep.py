"""``phast eval`` as a library call: plan the sweep, run what is not done yet, summarise, draw.

The sweep is every controller × operator preset × trial index ``0..N-1``. Trial ``i`` has
the seed :func:`~phast.eval.trials.trial_seed` ``(seed, i)`` for every controller and
operator, so controllers are compared on the same operator noise. Trials are interleaved by
index (all controllers and operators of trial 0, then of trial 1, ...), so an interrupted
sweep has about as many trials in every cell.

Output directory (docs/design.md §6a): ``trials.csv`` (a row per trial, streamed), ``summary.json``
(a list, one object per controller × operator), ``authoring.json`` (authoring sizes of the
trees and the state machines), ``sweep.json`` (what the results were made with), figures
(``*.png``) and ``report.html``. Running again with the same ``--out`` runs only the trials
``trials.csv`` does not have (by controller, operator and seed); results made with another
simulation, scene, rate, duration or another version of a controller are refused, not mixed.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from phast.baselines.authoring import authoring_for
from phast.baselines.registry import BASELINES, make_baseline
from phast.controller import Controller, ControllerError, TreeController
from phast.diagnostics import TreeFileError
from phast.eval.design import Design, DesignError, design_tables, make_design
from phast.eval.executors import ProgressView, dask_address_problem, execute_units
from phast.eval.fitting import FittedTree, fit_problem
from phast.eval.lock import LockedError, OutputLock
from phast.eval.outcome import EvalOptions, EvalOutcome
from phast.eval.plan import SweepPlan, engine_counts, estimate_s
from phast.eval.stats import summarize
from phast.eval.store import Columns, ResultStore, StoreError
from phast.eval.trials import ENGINES, REFERENCE, TrialSpec, result_row, run_spec, trial_seed
from phast.eval.work import UnitResult, UnitStream, WorkUnit, batch_kernels_cached, load_batch_kernels
from phast.formats.btcpp import dump_tree, load_tree
from phast.inputs.registry import PRESETS
from phast.observers.trace import Trace, TraceObserver
from phast.outputs import OutputError, check_output_dir
from phast.robots.registry import RobotUnavailable, make_robot, simulation_names
from phast.runtime.trial import check_duration_s, check_rate_hz, run_trial
from phast.scene import Scene, SceneError, load_scene
from phast.tasks.base import TaskError
from phast.tasks.registry import task_class

_ROOT = Path(__file__).resolve().parents[3]
DEFAULT_TREES = ("activities/pour.xml", "activities/pour_paper.xml")
# The trees of a sweep on randomised scenes by default (written for those scenes).
STUDY_TREES = ("activities/pour_any.xml", "activities/pour_choice.xml")
TIMELINE_OPERATOR = "bci"
"""Preferred operator for the phase-timeline figure (the first swept one if absent)."""


class EvalError(Exception):
    """A sweep that cannot start; ``code`` is the exit status (2 usage, 1 invalid input)."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(message)
        self.code = code


# --- resolving options --------------------------------------------------------------------

def _default_tree(rel: str) -> Path:
    here = Path(rel)
    if here.is_file():
        return here
    return _ROOT / rel


def resolve_trees(paths: Sequence[str] | None, defaults: Sequence[str] = DEFAULT_TREES,
                  main: str | None = None) -> list[tuple[str, TreeController, Path]]:
    """Each tree file as ``(file stem, controller, path)`` (``main``: the tree's ID in files
    with several); raises :class:`EvalError`."""
    files = [_default_tree(p) for p in defaults] if paths is None else [Path(p) for p in paths]
    out: list[tuple[str, TreeController, Path]] = []
    seen: dict[str, Path] = {}
    for path in files:
        if not path.exists():
            raise EvalError(f"{path}: no such tree file")
        if not path.is_file():
            raise EvalError(f"{path}: not a regular file")
        result = load_tree(path, main=main)
        if result.tree is None or result.errors:
            raise EvalError(f"{path}: not a valid PHAST tree:\n"
                            f"{TreeFileError(result.diagnostics)}", code=1)
        stem = path.stem
        if stem in seen:
            raise EvalError(f"{path} and {seen[stem]} would both be reported as {stem!r}; "
                            "rename one of them")
        if stem in BASELINES:
            raise EvalError(f"{path}: its name {stem!r} is that of a baseline; rename the file")
        seen[stem] = path
        out.append((stem, TreeController(result.tree, name=stem), path))
    return out


def resolve_baselines(names: Sequence[str]) -> list[tuple[str, Controller]]:
    out: list[tuple[str, Controller]] = []
    for name in names:
        if name in (n for n, _ in out):
            continue
        try:
            out.append((name, make_baseline(name)))
        except ControllerError as exc:
            raise EvalError(str(exc)) from None
    return out


def resolve_operators(names: Sequence[str] | None) -> list[str]:
    if names is None:
        return PRESETS.names()
    out: list[str] = []
    for name in names:
        if name not in PRESETS:
            raise EvalError(f"unknown operator preset {name!r} (presets: {PRESETS.listing()})")
        if name not in out:
            out.append(name)
    if not out:
        raise EvalError("no operator presets to run")
    return out


def _check_controllers(controllers: Sequence[tuple[str, Controller]], scene: Scene) -> None:
    """Refuse a controller that names what the scene lacks (the state machine's cup in a scene
    of other cups), before any trial runs."""
    world = scene.build_world()
    for name, ctrl in controllers:
        try:
            ctrl.bind(world)
        except ValueError as exc:
            raise EvalError(f"{name} cannot run in the scene {scene.source or scene.name}: "
                            f"{exc}", code=1) from None


def _fingerprint(c: Controller) -> str:
    text = dump_tree(c.tree) if isinstance(c, TreeController | FittedTree) else repr(c)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _scene_fingerprint(scene: Scene) -> str:
    data = asdict(scene)
    data.pop("source", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _study(design: Design | None) -> bool:
    return design is not None and (design.random_scenes or design.drawn_participants)


def iter_plan(controllers: Sequence[tuple[str, Controller]], operators: Sequence[str],
              trials: int, seed: int, *, sim: str = "kinematic", rate_hz: float = 100.0,
              duration_s: float | None = None, scene: Scene | None = None,
              design: Design | None = None) -> Iterator[TrialSpec]:
    """Every trial of the sweep, interleaved by trial index, made as they are taken: a sweep
    of a billion trials holds only those in flight (with a study ``design``: every scene ×
    participant × repetition, :func:`iter_design`)."""
    if design is not None and _study(design):
        yield from iter_design(controllers, operators, trials, seed, design, sim=sim,
                               rate_hz=rate_hz, duration_s=duration_s)
        return
    for i in range(trials):
        s = trial_seed(seed, i)
        for name, ctrl in controllers:
            for op in operators:
                yield TrialSpec(name, op, i, s, sim=sim, rate_hz=rate_hz,
                                duration_s=duration_s, policy=ctrl, scene=scene)


def plan(controllers: Sequence[tuple[str, Controller]], operators: Sequence[str], trials: int,
         seed: int, *, sim: str = "kinematic", rate_hz: float = 100.0,
         duration_s: float | None = None, scene: Scene | None = None,
         design: Design | None = None) -> list[TrialSpec]:
    """Every trial of the sweep, interleaved by trial index, as a list (:func:`iter_plan`)."""
    return list(iter_plan(controllers, operators, trials, seed, sim=sim, rate_hz=rate_hz,
                          duration_s=duration_s, scene=scene, design=design))


def in_sweep(names: Sequence[str], operators: Sequence[str], trials: int,
             seed: int, design: Design | None = None) -> Callable[[dict[str, Any]], bool]:
    """Whether a ``trials.csv`` row is one of this sweep's trials (its controller, operator,
    an index below ``trials`` and that index's seed; with a study ``design``, also its scene
    and participant)."""
    wanted_names, wanted_ops = set(names), set(operators)
    if design is not None and _study(design):
        keys = {(t.operator, t.trial, t.seed, t.scene_id, t.participant)
                for t in iter_design([("", None)], operators, trials, seed,  # type: ignore[list-item]
                                     design)}

        def in_design(row: dict[str, Any]) -> bool:
            return row["controller"] in wanted_names and (
                row["operator"], row["trial"], row["seed"], row["scene"],
                row["participant"]) in keys

        return in_design
    seeds: dict[int, int] = {}

    def test(row: dict[str, Any]) -> bool:
        i = row["trial"]
        if row["controller"] not in wanted_names or row["operator"] not in wanted_ops \
                or not 0 <= i < trials:
            return False
        if i not in seeds:
            seeds[i] = trial_seed(seed, i)
        return bool(row["seed"] == seeds[i])

    return test


EVAL_FILES = ("trials.csv", "trials.csv.tmp", "summary.json", "authoring.json", "sweep.json",
              "report.html", "*.png", ".phast-eval.lock", "comparisons.json", "design.json",
              "validation.json", "study.md", "study.html")
"""What a sweep writes into its output directory."""


def design_seeds(trials: int, seed: int, design: Design) -> list[int]:
    """The seeds of trial ``0..N·M·trials − 1``; raises :class:`EvalError` if two are equal."""
    n = len(design.scenes) * design.per_operator * trials
    seeds = [trial_seed(seed, i) for i in range(n)]
    if len(set(seeds)) != n:
        raise EvalError("two trials of the sweep have the same seed; use another --seed")
    return seeds


def iter_design(controllers: Sequence[tuple[str, Controller]], operators: Sequence[str],
                trials: int, seed: int, design: Design, *, sim: str = "kinematic",
                rate_hz: float = 100.0, duration_s: float | None = None) -> Iterator[TrialSpec]:
    """Trial ``i = (j·M + m)·trials + r`` is scene ``j``, participant ``m``, repetition ``r``
    for every controller and operator, with the seed ``trial_seed(seed, i)``."""
    m_count = design.per_operator
    seeds = design_seeds(trials, seed, design)
    for j, (sid, scene) in enumerate(design.scenes):
        for m in range(m_count):
            for r in range(trials):
                i = (j * m_count + m) * trials + r
                for name, ctrl in controllers:
                    for op in operators:
                        people = design.participants[op]
                        who, preset = people[m % len(people)]
                        yield TrialSpec(
                            name, op, i, seeds[i], sim=sim, rate_hz=rate_hz,
                            duration_s=duration_s, policy=ctrl, scene=scene, scene_id=sid,
                            participant=who,
                            preset=preset if design.drawn_participants else None)


def _check_sweep_file(out: Path, meta: dict[str, Any]) -> None:
    """Refuse to add to results made with another setup."""
    path = out / "sweep.json"
    if not path.exists():
        return
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise EvalError(f"{path}: unreadable ({exc}); use another --out directory") from None
    for key in ("sim", "rate_hz", "duration_s", "scene", "scenes", "participants",
                "participants_first"):
        if old.get(key) != meta.get(key):
            raise EvalError(
                f"{out} holds results made with {key} = {old.get(key)!r}, not {meta.get(key)!r}; "
                "use another --out directory")
    for name, fp in meta["controllers"].items():
        was = old.get("controllers", {}).get(name)
        if was is not None and was != fp:
            raise EvalError(
                f"{out} holds results of another version of {name!r} (the tree or baseline "
                "changed since); use another --out directory")


def _write_sweep_file(out: Path, meta: dict[str, Any]) -> dict[str, Any]:
    """Write ``sweep.json``: ``meta`` merged into what is there (controllers' fingerprints;
    counts of ``reference_because``, why trials asked of the batch engine ran on the
    reference engine, add up over resumed runs). Returns what was written."""
    path = out / "sweep.json"
    old: dict[str, Any] = {}
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except ValueError:
            old = {}
    merged = {**old, **meta}
    merged["controllers"] = {**old.get("controllers", {}), **meta["controllers"]}
    because = dict(old.get("reference_because", {}))
    for reason, n in meta.get("reference_because", {}).items():
        because[reason] = because.get(reason, 0) + n
    merged["reference_because"] = because
    path.write_text(json.dumps(merged, indent=2) + "\n", encoding="utf-8")
    return merged


# --- the sweep ----------------------------------------------------------------------------

def run_eval(opts: EvalOptions) -> EvalOutcome:
    """Run (or resume) the sweep ``opts`` describes and write every output file."""
    if opts.trials < 1:
        raise EvalError("--trials must be at least 1")
    if opts.engine not in ENGINES:
        raise EvalError(f"unknown engine {opts.engine!r} (choose from {', '.join(ENGINES)})")
    if opts.batch_size is not None and opts.batch_size < 1:
        raise EvalError("--batch-size must be at least 1")
    if opts.workers is not None and opts.workers < 1:
        raise EvalError("--workers must be at least 1")
    problem = check_rate_hz(opts.rate_hz)
    if problem:
        raise EvalError(f"--rate: {problem}")
    if opts.dask is not None:
        problem = dask_address_problem(opts.dask)
        if problem:
            raise EvalError(f"--dask {opts.dask}: {problem}")
    problem = check_duration_s(opts.duration_s)
    if problem:
        raise EvalError(f"--duration: {problem}")
    if opts.sim not in simulation_names():
        raise EvalError(f"unknown simulation {opts.sim!r} (choose from "
                        f"{', '.join(simulation_names())})")
    try:
        scene = load_scene(opts.scene)
    except SceneError as exc:
        unreadable = "no such" in str(exc) or "regular file" in str(exc)
        raise EvalError(str(exc), code=2 if unreadable else 1) from None
    try:
        task = task_class(scene)
    except TaskError as exc:
        raise EvalError(str(exc), code=1) from None
    trees = resolve_trees(opts.trees, STUDY_TREES if opts.scenes != "default" else DEFAULT_TREES,
                          main=opts.main)
    baselines = resolve_baselines(opts.baselines)
    operators = resolve_operators(opts.operators)
    try:
        design = make_design(scene, task, opts.scenes, opts.participants, operators, opts.seed)
    except DesignError as exc:
        raise EvalError(str(exc)) from None
    if design.random_scenes:
        # Randomised scenes have one to three cups; trees are fitted to each (eval.fitting).
        task = task_class(design.scenes[0][1])
    if design.random_scenes:
        for _, c, path in trees:
            problem = fit_problem(c.tree, design.scenes)
            if problem:
                raise EvalError(f"{path}: {problem}; trees for randomised scenes are written "
                                "for them (e.g. activities/pour_any.xml)", code=1)
        for n, b in baselines:
            for sid, sc in design.scenes:
                try:
                    b.bind(sc.build_world())
                except (ValueError, KeyError) as exc:
                    raise EvalError(f"the baseline {n!r} cannot run in scene {sid}: {exc}",
                                    code=1) from None
    fitted = [(n, FittedTree(c.tree, n) if design.random_scenes else c) for n, c, _ in trees]
    controllers: list[tuple[str, Controller]] = [*fitted, *baselines]
    if not controllers:
        raise EvalError("nothing to evaluate: no trees and no baselines")
    world = scene.build_world()
    for _, ctrl in controllers:
        if isinstance(ctrl, TreeController):
            try:
                ctrl.check(world)
            except ControllerError as exc:
                raise EvalError(str(exc), code=1) from None
    if not design.random_scenes:
        _check_controllers(controllers, scene)
    if opts.sim != "kinematic":
        try:
            make_robot(opts.sim, scene).close()
        except RobotUnavailable as exc:
            raise EvalError(str(exc)) from None
    out = Path(opts.out)
    if out.exists() and not out.is_dir():
        raise EvalError(f"{out}: exists and is not a directory")
    inputs: dict[str, Any] = {f"the tree {p}": p for _, _, p in trees}
    inputs["the scene"] = opts.scene
    try:
        check_output_dir(out, flag="--out", inputs=inputs, writes=EVAL_FILES)
    except OutputError as exc:
        raise EvalError(str(exc)) from None
    try:
        lock = OutputLock(out).acquire()
    except LockedError as exc:
        raise EvalError(str(exc)) from None
    except OSError as exc:
        raise EvalError(f"{out}: cannot write there: {exc.strerror or exc}") from None
    try:
        return _run_locked(opts, out, scene, task, trees, controllers, operators, design,
                           [n for n, _ in baselines])
    finally:
        lock.release()


def _run_locked(opts: EvalOptions, out: Path, scene: Scene, task: Any,
                trees: list[tuple[str, TreeController, Path]],
                controllers: list[tuple[str, Controller]], operators: list[str],
                design: Design, baselines: list[str]) -> EvalOutcome:
    """The sweep, once its output directory is locked."""
    meta = {
        "sim": opts.sim, "rate_hz": opts.rate_hz, "duration_s": opts.duration_s,
        "scene": _scene_fingerprint(scene), "scene_source": scene.source,
        "controllers": {n: _fingerprint(c) for n, c in controllers},
        **design.fingerprint(scene, opts.seed),
    }
    _check_sweep_file(out, meta)
    try:
        out.mkdir(parents=True, exist_ok=True)
        store = ResultStore(out / "trials.csv", Columns.for_task(task))
    except StoreError as exc:
        raise EvalError(str(exc)) from None
    except OSError as exc:
        raise EvalError(f"{out}: cannot write there: {exc}") from None
    _write_sweep_file(out, {**meta, "seed": opts.seed})
    names = [n for n, _ in controllers]
    wanted = in_sweep(names, operators, opts.trials, opts.seed, design)
    per_cell = (len(design.scenes) * design.per_operator * opts.trials if _study(design)
                else opts.trials)
    total = per_cell * len(controllers) * len(operators)
    already = sum(1 for r in store.rows if wanted(r))
    def remaining() -> Iterator[TrialSpec]:
        return (s for s in iter_plan(controllers, operators, opts.trials, opts.seed,
                                     sim=opts.sim, rate_hz=opts.rate_hz,
                                     duration_s=opts.duration_s, scene=scene, design=design)
                if not store.has(s.key))

    workers = opts.workers if opts.workers is not None else (os.cpu_count() or 1)
    workers = max(1, min(workers, total - already))
    engine = opts.engine if opts.trial_fn is run_spec else REFERENCE
    sweep_plan = _sweep_plan(opts, design, controllers, operators, total, already, engine,
                             workers, scene, [r for r in store.rows if wanted(r)])
    if opts.on_plan is not None:
        opts.on_plan(sweep_plan)
    units = UnitStream(remaining(), engine, workers=workers, size=opts.batch_size)
    with store, ProgressView(total - already, already, live=opts.progress) as view:
        if sweep_plan.engines.get("batch") and opts.dask is None:
            # Loaded (compiled on a first run) here, before the workers start: they then load
            # the kernels from the disk cache instead of compiling them side by side.
            with view.stage("loading the batch kernels" if batch_kernels_cached() else
                            "compiling the batch kernels (once after an install or an update: "
                            "a minute or so)"):
                load_batch_kernels()
        def sink(unit: WorkUnit, result: UnitResult) -> None:
            store.extend(result.rows)
            for row in result.rows:
                view.update(row)
            for reason, n in result.fallbacks.items():
                units.fallbacks[reason] = units.fallbacks.get(reason, 0) + n

        try:
            ran = execute_units(units, sink, workers=workers, dask=opts.dask,
                                trial_fn=opts.trial_fn)
        finally:
            _write_sweep_file(out, {**meta, "seed": opts.seed, "engine": opts.engine,
                                    "reference_because": units.fallbacks})
    rows = [r for r in store.rows if wanted(r)]
    engines: dict[str, int] = {}
    for r in rows:
        engines[r["engine"]] = engines.get(r["engine"], 0) + 1
    written = _write_sweep_file(out, {**meta, "seed": opts.seed, "engine": opts.engine,
                                      "trials_by_engine": dict(sorted(engines.items()))})
    summary = summarize(rows, names, operators, task)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    outcome = EvalOutcome(out, summary, rows, ran, already, store.dropped,
                          names, operators, scene, task, engine=opts.engine,
                          engines=dict(sorted(engines.items())),
                          fallbacks=dict(written.get("reference_because", {})),
                          plan=sweep_plan)
    outcome.trees = [n for n, _, _ in trees]
    if _study(design):
        from phast.eval.analysis import study_outputs

        outcome.design = design_tables(design, task)
        study_outputs(outcome, baselines)
    default = load_tree(_default_tree(DEFAULT_TREES[0])).tree
    outcome.authoring = authoring_for({n: c.tree for n, c, _ in trees}, default)
    (out / "authoring.json").write_text(json.dumps(outcome.authoring, indent=2) + "\n",
                                        encoding="utf-8")
    if opts.figures:
        by_name = dict(controllers)
        scenes = dict(design.scenes)
        people = {who: p for v in design.participants.values() for who, p in v}

        def spec_of(row: dict[str, Any]) -> TrialSpec:
            if not _study(design):
                return TrialSpec(row["controller"], row["operator"], row["trial"], row["seed"],
                                 sim=opts.sim, rate_hz=opts.rate_hz,
                                 duration_s=opts.duration_s, policy=by_name[row["controller"]],
                                 scene=scene)
            who = str(row["participant"])
            return TrialSpec(row["controller"], row["operator"], row["trial"], row["seed"],
                             sim=opts.sim, rate_hz=opts.rate_hz, duration_s=opts.duration_s,
                             policy=by_name[row["controller"]], scene=scenes[row["scene"]],
                             scene_id=str(row["scene"]), participant=who,
                             preset=people[who] if design.drawn_participants else None)

        outcome.traces = typical_traces(spec_of, names, rows, operators, outcome.notes)
        # Imported here: matplotlib is for the figures only, not for the workers that import
        # this package to run trials.
        from phast.eval.figures import draw_all
        from phast.eval.report import write_study_report

        outcome.figures = draw_all(outcome)
        if outcome.design:
            from phast.eval.study_figures import draw_study
            from phast.eval.study_report import write_study_page

            outcome.figures += draw_study(outcome)
            write_study_page(outcome, opts)
        write_study_report(outcome, opts)
    return outcome


def _sweep_plan(opts: EvalOptions, design: Design, controllers: Sequence[tuple[str, Controller]],
                operators: Sequence[str], total: int, already: int, engine: str, workers: int,
                scene: Scene, done: Sequence[dict[str, Any]]) -> SweepPlan:
    """What the sweep will do (:mod:`phast.eval.plan`): a spec of each controller, scene and
    operator (the first participant's, the first repetition's), with the number of trials
    like it still to run (those of its cell less the rows ``done``)."""
    names = [n for n, _ in controllers]
    study = _study(design)
    one = replace(design, participants={op: people[:1] for op, people in
                                        design.participants.items()}) if study else design
    per_key = (total // max(1, len(names) * len(operators) * len(design.scenes)) if study
               else opts.trials)
    finished: dict[tuple[str, str, str], int] = {}
    for r in done:
        key = (str(r["controller"]), str(r["scene"]) if study else "default", str(r["operator"]))
        finished[key] = finished.get(key, 0) + 1
    cells = [(s, per_key - finished.get((s.controller, s.scene_id, s.operator), 0))
             for s in iter_plan(controllers, operators, 1, opts.seed, sim=opts.sim,
                                rate_hz=opts.rate_hz, duration_s=opts.duration_s, scene=scene,
                                design=one)]
    engines, reasons = engine_counts(cells, engine)
    limit_s = max((sc.time_limit_s for _, sc in design.scenes), default=scene.time_limit_s)
    ticks = max(1, round((limit_s if opts.duration_s is None else opts.duration_s)
                         * opts.rate_hz))
    return SweepPlan(
        trials=opts.trials, controllers=tuple(names), operators=tuple(operators), total=total,
        already=already, scenes=len(design.scenes) if design.random_scenes else None,
        participants=design.per_operator if design.drawn_participants else None,
        engine=engine, engines=engines, reasons=reasons, workers=workers,
        estimate_s=estimate_s(engines, ticks, workers))


def typical_traces(spec_of: Callable[[dict[str, Any]], TrialSpec], names: Sequence[str],
                   rows: Sequence[dict[str, Any]], operators: Sequence[str],
                   notes: list[str]) -> dict[str, tuple[dict[str, Any], Trace]]:
    """A per-tick trace of one typical trial per controller (``names``): with the timeline
    operator, the successful trial of median time (the first trial if none succeeded), run
    again here from its spec (``spec_of(row)``)."""
    op = TIMELINE_OPERATOR if TIMELINE_OPERATOR in operators else operators[0]
    out: dict[str, tuple[dict[str, Any], Trace]] = {}
    for name in names:
        mine = [r for r in rows if r["controller"] == name and r["operator"] == op]
        if not mine:
            continue
        ok = sorted((r for r in mine if r["success"]), key=lambda r: (r["time_s"], r["trial"]))
        pick = ok[(len(ok) - 1) // 2] if ok else min(mine, key=lambda r: r["trial"])
        row, trace = trace_spec(spec_of(pick))
        if {k: v for k, v in row.items() if k != "engine"} != \
                {k: v for k, v in pick.items() if k != "engine"}:
            notes.append(f"rerunning {name} × {op} trial {pick['trial']} for its timeline gave "
                         "a different result from the sweep's row")
        out[name] = (row, trace)
    return out


def trace_spec(spec: TrialSpec) -> tuple[dict[str, Any], Trace]:
    """Run ``spec`` once more with a per-tick trace; returns its row and the trace."""
    tracer = TraceObserver()
    result = run_trial(spec.config(), observers=[tracer])
    return result_row(spec, result), tracer.trace
