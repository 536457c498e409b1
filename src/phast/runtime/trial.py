"""One closed-loop trial: assemble the parts from a
:class:`~phast.runtime.config.TrialConfig`, run the loop, report.

:func:`run_trial` is what ``phast run`` calls and what a sweep (``phast eval``) calls once per
trial. It builds the world from the scene, the scene's task (:mod:`phast.tasks`), the bound
controller, the robot (:data:`phast.robots.ROBOTS`, unless one is given), the input source
(:func:`phast.runtime.sources.make_source`) and the two stages; connects the robot, starts the task
and the source; runs :func:`~phast.runtime.loop.run_loop` — as fast as possible, or in real
time on absolute deadlines (:mod:`phast.runtime.clock`; always with a
:class:`~phast.robots.base.RealRobot`) — and returns a
:class:`~phast.runtime.result.TrialResult`.

The trial ends when the task says so (its outcome decides success), when the duration is
over, or — cleanly, with the reason — when the robot faults, the input device fails or the
controller raises. At the end the robot is told to hold, then closed, and so is every
observer.

Rate and duration are checked here, in one place, for every command that runs trials
(:func:`check_rate_hz`, :func:`check_duration_s`).
"""

from __future__ import annotations

import gc
import math
import statistics
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from phast.inputs.base import InputError, TrialView
from phast.robots.base import RealRobot, RobotFault
from phast.robots.registry import make_robot
from phast.runtime.clock import FastClock, RealTimeClock
from phast.runtime.config import TrialConfig
from phast.runtime.input_stage import InputStage
from phast.runtime.loop import LoopEnd, run_loop
from phast.runtime.observer import Observer, RunningTrial
from phast.runtime.result import Counting, TrialResult
from phast.runtime.safety import SafetyStage
from phast.runtime.sources import make_source
from phast.tasks.registry import task_class

MAX_RATE_HZ = 10000.0
"""The highest tick rate a trial may have."""
MAX_DURATION_S = 3600.0
"""The longest trial (an hour; the longest time limit a scene may set)."""


class TrialError(ValueError):
    """A trial that cannot be set up (a rate or duration out of range)."""


def check_rate_hz(rate_hz: float) -> str | None:
    """What is wrong with a tick rate (Hz), or ``None``."""
    if not (math.isfinite(rate_hz) and 0.0 < rate_hz <= MAX_RATE_HZ):
        return f"the tick rate must be in (0, {MAX_RATE_HZ:g}] Hz, got {rate_hz:g}"
    return None


def check_duration_s(duration_s: float | None) -> str | None:
    """What is wrong with a trial duration (s; ``None``: the scene's time limit), or ``None``."""
    if duration_s is not None and not (math.isfinite(duration_s)
                                       and 0.0 < duration_s <= MAX_DURATION_S):
        return f"the duration must be in (0, {MAX_DURATION_S:g}] s, got {duration_s:g}"
    return None


def _quantiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"median": 0.0, "p99": 0.0, "max": 0.0}
    s = sorted(values)
    return {"median": round(statistics.median(s), 2),
            "p99": round(s[min(len(s) - 1, math.ceil(0.99 * len(s)) - 1)], 2),
            "max": round(s[-1], 2)}


def run_trial(config: TrialConfig, observers: Sequence[Observer] = ()) -> TrialResult:
    """Run one trial to its end and return the result (see the module docstring).

    Raises :class:`TrialError` for a bad rate or duration, :class:`~phast.tasks.TaskError`
    for a scene the task cannot use, :class:`~phast.robots.RobotUnavailable` for a robot that
    is not there; everything that goes wrong once the trial runs ends it with its reason.
    """
    wall0 = time.perf_counter()
    problem = check_rate_hz(config.rate_hz) or check_duration_s(config.duration_s)
    if problem:
        raise TrialError(problem)
    scene = config.scene
    dt = config.dt
    duration = scene.time_limit_s if config.duration_s is None else float(config.duration_s)
    n_ticks = max(1, round(duration / dt))
    observers = list(observers)
    try:
        world = scene.build_world()
        task = task_class(scene)(scene, world)
        policy = config.controller.bind(world)
        source = make_source(config.operator)
        robot = config.robot if config.robot is not None else make_robot(config.sim, scene)
    except BaseException:  # nothing to release but the observers yet
        _close(observers)
        raise
    inputs = InputStage(scene.input.deadband, scene.input.timeout_s)
    safety = SafetyStage(scene.safety, dt)
    trial = RunningTrial(config, scene, world, task, policy, robot, source, inputs, safety)
    realtime = config.realtime or isinstance(robot, RealRobot)  # a real robot will not wait
    clock = RealTimeClock(dt) if realtime else FastClock()
    gc_was_enabled = gc.isenabled()
    try:
        failed = ""
        try:
            robot.connect(world)
        except RobotFault as exc:
            failed = f"robot fault: {exc}"
        task.start(config.seed)
        try:
            source.start(TrialView(world, task, dt, n_ticks, config.controller.interface),
                         config.seed)
        except InputError as exc:
            failed = failed or f"input device failed: {exc}"
        if failed:
            n_ticks = 0
        for obs in observers:
            obs.on_start(trial)
        if realtime:
            # A full collection takes tens of milliseconds; the loop makes no reference
            # cycles, so collect once now and not during the loop.
            gc.collect()
            gc.disable()
        end = run_loop(trial, n_ticks, dt, clock, observers, timing=config.time_ticks)
        if end.ended_by_task:
            success, reason = task.outcome(end.end_s)
        else:
            success = False
            reason = end.reason or failed or (
                "time limit" if duration >= scene.time_limit_s - 1e-9 else "duration over")
        result = _result(config, trial, end, success, reason, clock, wall0)
        if observers:
            trial.t = result.time_s
            for obs in observers:
                obs.on_event(trial, "end", {"reason": reason, "success": success})
            for obs in observers:
                obs.on_end(trial, result)
    finally:
        if gc_was_enabled:
            gc.enable()
        try:
            try:
                robot.hold()
                counts = _counts(trial)
            finally:
                robot.close()
        finally:
            _close(observers)
    return replace(result, wall_s=round(time.perf_counter() - wall0, 4), counts=counts)


def _counts(trial: RunningTrial) -> dict[str, Any]:
    """What the robot and the input source counted (:class:`Counting`), after the hold."""
    return {part: dict(obj.counts()) for part, obj in (("robot", trial.robot), ("input", trial.source))
            if isinstance(obj, Counting)}


def _close(observers: Sequence[Observer]) -> None:
    """Close every observer, also when one fails to close; then raise the first failure."""
    failure: BaseException | None = None
    for obs in observers:
        try:
            obs.close()
        except BaseException as exc:  # the others are still closed
            failure = failure or exc
    if failure is not None:
        raise failure


def _result(config: TrialConfig, trial: RunningTrial, end: LoopEnd, success: bool, reason: str,
            clock: FastClock | RealTimeClock, wall0: float) -> TrialResult:
    dt = config.dt
    names = trial.policy.phase_names
    phase_s = {name: round(end.phase_time_s[i + 1], 6) for i, name in enumerate(names)}
    phase_s["none"] = round(end.phase_time_s[0], 6)
    task = trial.task
    inputs, safety = trial.inputs, trial.safety
    return TrialResult(
        controller=config.controller.name,
        operator=config.operator_name,
        seed=config.seed,
        sim=config.sim if config.robot is None else trial.robot.name,
        rate_hz=config.rate_hz,
        task=task.NAME,
        success=success,
        reason=reason,
        time_s=round(end.ticks * dt, 6),
        ticks=end.ticks,
        phase_time_s=phase_s,
        no_phase_s=phase_s["none"],
        rejected_inputs=inputs.rejected,
        stale_ticks=inputs.stale_ticks,
        source_holds=inputs.source_holds,
        held_ticks=end.held_ticks,
        limited_commands=safety.limited,
        rejected_commands=safety.rejected,
        mode_switches=int(trial.source.mode_switches),
        phase_transitions=end.phase_transitions,
        path_m=round(end.path_m, 4),
        input_effort=round(end.input_effort, 4),
        tick_us=_quantiles([v / 1000.0 for v in end.tick_ns]),
        metrics=task.metrics(),
        outcome_metrics=tuple(m.name for m in task.METRICS if m.place == "outcome"),
        realtime=clock.realtime,
        missed_deadlines=clock.missed,
        lateness_us=_quantiles(clock.lateness_us()) if clock.realtime else {},
        wall_s=round(time.perf_counter() - wall0, 4),
    )
