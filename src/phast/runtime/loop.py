"""The closed loop, tick by tick: input → input stage → controller → safety → robot → task.

Per tick ``k`` (period ``dt``, time ``t = k·dt`` at its start), :func:`run_loop`:

1. waits for the tick's deadline (:mod:`phast.runtime.clock`: at once when simulating, on
   absolute deadlines in real time);
2. polls the input source (a simulated operator looks at the world as it is at ``t``);
3. passes the samples through the input stage, which validates, deadbands and watches them
   (:class:`~phast.runtime.input_stage.InputStage`); on *hold* the controller still ticks
   (for the statuses) but its command is replaced by the current pose;
4. ticks the controller once (docs/design.md §3): one end-effector command;
5. bounds it by the safety stage (:class:`~phast.runtime.safety.SafetyStage`);
6. commands the robot and steps it by ``dt``; the grasped object follows;
7. steps the task (:meth:`~phast.tasks.base.Task.step`): what it owns advances with the
   world's new state; it says whether the trial is over;
8. adds the loop's own metrics (time per phase, the controlled object's path, input effort)
   and, only when observers are attached, tells them the tick and its events.

The loop knows no object by name: the task does. It ends when the task says so, when the ticks
are used up, when the person at the input ends it (:class:`~phast.inputs.base.InputEnded`: a
stop button, Ctrl-C), or — cleanly, with the reason — when the input source fails
(:class:`~phast.inputs.base.InputError`), the controller raises, or the robot faults
(:class:`~phast.robots.RobotFault`). Nothing on this path formats strings or logs; per tick it
allocates only what the stages return.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from phast.inputs.base import InputEnded, InputError
from phast.robots.base import RobotFault
from phast.runtime.clock import FastClock, RealTimeClock
from phast.runtime.observer import Observer, RunningTrial


@dataclass(frozen=True)
class LoopEnd:
    """How the loop ended and what it measured itself.

    ``ended_by_task``: the task said the trial is over (its outcome decides success);
    otherwise ``reason`` says why it stopped. ``phase_time_s[0]`` is the time without an active
    phase, ``phase_time_s[i + 1]`` phase ``i``'s. ``end_s`` is the time at the end of the last
    tick (computed as the tick's start plus ``dt``), ``tick_ns`` the cost of each tick.
    """

    ticks: int
    end_s: float
    ended_by_task: bool
    reason: str
    held_ticks: int
    path_m: float
    input_effort: float
    phase_time_s: list[float]
    tick_ns: list[int]


def run_loop(trial: RunningTrial, n_ticks: int, dt: float, clock: FastClock | RealTimeClock,
             observers: Sequence[Observer], *, timing: bool = True) -> LoopEnd:
    """Run up to ``n_ticks`` ticks of period ``dt`` (see the module docstring)."""
    world = trial.world
    policy = trial.policy
    robot = trial.robot
    source = trial.source
    inputs = trial.inputs
    controlled = world.get(world.controlled)
    n_phases = len(policy.phase_names)
    phase_time = [0.0] * (n_phases + 1)
    perf = time.perf_counter_ns
    tick_ns: list[int] = []
    held = 0
    path = 0.0
    effort = 0.0
    last_pos = controlled.pose.position
    last_active = -2
    last_rejected = 0
    last_stale = False
    last_switches = 0
    reason = ""
    over = False
    watch = bool(observers)
    read = source.read
    update = inputs.update
    tick_fn = policy.tick
    apply = trial.safety.apply
    task_step = trial.task.step
    sqrt = math.sqrt
    k = 0
    t = 0.0
    clock.start()
    for k in range(n_ticks):
        clock.wait(k)
        t0 = perf() if timing else 0
        t = k * dt
        try:
            samples = read(t)
        except InputEnded as exc:
            reason = str(exc)
            break
        except InputError as exc:
            reason = f"input device failed: {exc}"
            break
        u, ok = update(t, samples)
        try:
            tick = tick_fn(u, dt)
        except Exception as exc:  # a user's node may raise anything; end the trial cleanly
            reason = f"controller error: {type(exc).__name__}: {exc}"
            break
        current = world.ee.pose
        if ok:
            command = apply(tick.command, current)
        else:
            held += 1
            command = current
        try:
            robot.command(command)
            robot.step(dt)
        except RobotFault as exc:
            reason = f"robot fault: {exc}"
            break
        over = task_step(dt)
        active = tick.active
        phase_time[active + 1] += dt
        p = controlled.pose.position
        dx, dy, dz = p[0] - last_pos[0], p[1] - last_pos[1], p[2] - last_pos[2]
        path += sqrt(dx * dx + dy * dy + dz * dz)
        last_pos = p
        if ok:
            if len(u) == 3:
                effort += sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * dt
            else:
                effort += sqrt(sum(c * c for c in u)) * dt
        if timing:
            tick_ns.append(perf() - t0)
        if watch:
            trial.k = k
            trial.t = t + dt
            trial.samples = samples
            trial.u = u
            trial.ok = ok
            trial.tick = tick
            trial.command = command
            if active != last_active:
                _event(observers, trial, "phase", {
                    "phase": policy.phase_names[active] if active >= 0 else None})
                last_active = active
            if inputs.rejected != last_rejected:
                _event(observers, trial, "input_rejected", {
                    "count": inputs.rejected - last_rejected, "total": inputs.rejected})
                last_rejected = inputs.rejected
            if inputs.stale != last_stale:
                _event(observers, trial, "watchdog_hold" if inputs.stale else "watchdog_clear",
                       {})
                last_stale = inputs.stale
            switches = source.mode_switches
            if switches != last_switches:
                _event(observers, trial, "mode_switch", {"total": switches})
                last_switches = switches
            for obs in observers:
                obs.on_tick(trial)
        if over:
            k += 1
            break
    else:
        k = n_ticks
    return LoopEnd(k, t + dt if over else k * dt, over, reason, held, path, effort,
                   phase_time, tick_ns)


def _event(observers: Sequence[Observer], trial: RunningTrial, kind: str,
           data: dict[str, Any]) -> None:
    for obs in observers:
        obs.on_event(trial, kind, data)
