"""``phast run`` and ``phast replay``: one closed-loop trial, and a recorded one summarised.

The help texts list what the registries hold: the baselines
(:data:`phast.baselines.BASELINES`), the simulations (:data:`phast.robots.ROBOTS`), the
operator presets and input kinds (:data:`phast.inputs.PRESETS`, :data:`phast.inputs.SOURCES`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from phast.baselines.registry import BASELINES, load_controller
from phast.cli.common import MAX_SEED, fail, optional_value, out_console, usage
from phast.controller import ControllerError, TreeController
from phast.devices.source import DeviceSource
from phast.files import describe, is_regular_file
from phast.inputs.base import SourceError
from phast.inputs.registry import PRESETS, SOURCES
from phast.robots.registry import ROBOTS, RobotUnavailable, simulation_names
from phast.runtime.observer import Observer
from phast.runtime.result import TrialResult
from phast.runtime.sources import input_kinds, make_source
from phast.runtime.trial import TrialConfig, TrialError, check_duration_s, check_rate_hz, run_trial
from phast.scene import SceneError, load_scene, scene_beside
from phast.tasks.base import TaskError
from phast.tasks.registry import TASKS


def _usage_checks(tree: str, scene: str | None, sim: str, robot: str | None, operator: str,
                  rate: float, duration: float | None, input_spec: str | None) -> None:
    if not Path(tree).is_file() and tree not in BASELINES:
        raise usage(f"{tree}: no such tree file (or baseline: {BASELINES.listing()})")
    if scene is not None and not is_regular_file(scene):
        raise usage(f"{scene}: no such scene file" if not Path(scene).exists()
                    else f"{scene}: {describe(scene)}")
    if sim not in ROBOTS:
        raise usage(f"--sim {sim}: unknown simulation (choose from {ROBOTS.listing()})")
    if robot is not None and robot not in ROBOTS:
        raise usage(f"--robot {robot}: unknown robot (choose from {ROBOTS.listing()})")
    if input_spec is None and operator not in PRESETS:
        raise usage(f"--operator {operator}: unknown preset (choose from {PRESETS.listing()})")
    problem = check_rate_hz(rate)
    if problem:
        raise usage(f"--rate {rate:g}: {problem}")
    problem = check_duration_s(duration)
    if problem:
        raise usage(f"--duration {duration:g}: {problem}")
    if input_spec is not None:
        kind, sep, _ = input_spec.partition(":")
        kinds = input_kinds()
        if kind not in kinds or (not sep and kind in SOURCES):
            raise usage(f"--input {input_spec}: expected KIND:ARGUMENT, e.g. replay:FILE.csv "
                        f"or gamepad:0 (kinds: {', '.join(kinds)})")


GROOT_PORT = "1667"
FOXGLOVE_PORT = "8765"
RUN_COMMAND = optional_value(groot=GROOT_PORT, foxglove=FOXGLOVE_PORT)
"""``phast run``'s command class: ``--groot`` and ``--foxglove`` take an optional port."""


def monitor_usage(exc: Exception) -> Exception:
    """The usage error of a live monitor that cannot listen or a recording that cannot be
    written (``exc``)."""
    from phast.interop.groot2 import Groot2Error

    return usage(f"{exc} with --groot PORT" if isinstance(exc, Groot2Error) else str(exc))


def check_ports(groot: int | None, foxglove: int | None) -> None:
    """A usage error unless the ``--groot`` and ``--foxglove`` ports are TCP ports."""
    for flag, port in (("--groot", groot), ("--foxglove", foxglove)):
        if port is not None and not 0 <= port <= 65534:
            raise usage(f"{flag} {port}: not a TCP port (1-65534, 0 for any free one)")


def run(
    tree: Annotated[str, typer.Argument(
        help=f"tree file (BT.CPP v4 XML), or a baseline: {BASELINES.listing()}")],
    scene: Annotated[str | None, typer.Option(help="scene file (TOML); default: the tree's own "
                                              "(the .toml beside it), else the packaged "
                                              "scene")] = None,
    sim: Annotated[str, typer.Option(
        help=f"the simulated robot: {', '.join(simulation_names())} (an arm on a ROS 2 "
        "system is --robot ros2)")] = "kinematic",
    robot: Annotated[str | None, typer.Option(
        help=f"the robot to drive, simulated or real: {ROBOTS.listing()} (default: --sim's). "
        "Use --robot ros2 for an arm on a ROS 2 system: it runs in real time, see "
        "[robot.ros2] in the scene")] = None,
    zenoh: Annotated[str | None, typer.Option(
        help="Zenoh router of the ROS 2 system, e.g. tcp/localhost:7447 (for --robot ros2 and "
        "--input ros2-joy; default: the scene's [robot.ros2] zenoh)")] = None,
    operator: Annotated[str, typer.Option(
        help=f"simulated operator preset: {PRESETS.listing()}")] = "ideal",
    seed: Annotated[int, typer.Option(min=0, max=MAX_SEED, help="seed of the operator's noise")] = 0,
    rate: Annotated[float, typer.Option(help="tick rate, Hz")] = 100.0,
    duration: Annotated[float | None, typer.Option(help="trial duration, s (default: the "
                                                   "scene's time limit)")] = None,
    input_spec: Annotated[str | None, typer.Option(
        "--input", help=f"KIND:ARGUMENT, recorded input or a device instead of an operator "
        f"(kinds: {', '.join(input_kinds())}; replay:FILE.csv, replay:FILE.mcap, gamepad:0)")] = None,
    record: Annotated[str | None, typer.Option(help="record the trial to this MCAP file (a new "
                                               "file, unless --force)")] = None,
    force: Annotated[bool, typer.Option("--force", help="overwrite an existing --record "
                                        "file")] = False,
    realtime: Annotated[bool, typer.Option(help="pace the loop in real time (default: as fast "
                                           "as possible)")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print the metrics as JSON")] = False,
    report: Annotated[str | None, typer.Option(help="write a report (metrics, figures, frames "
                                               "with --sim mujoco) into this directory")] = None,
    groot: Annotated[int | None, typer.Option(
        metavar="[PORT]", help=f"serve the running tree to Groot2 (BT.CPP's monitor protocol) "
        f"on 127.0.0.1:PORT and PORT+1 (default {GROOT_PORT}); the trial runs in real time")] = None,
    foxglove: Annotated[int | None, typer.Option(
        metavar="[PORT]", help=f"serve the trial live to Foxglove on ws://127.0.0.1:PORT "
        f"(default {FOXGLOVE_PORT}); the trial runs in real time")] = None,
    main_tree: Annotated[str | None, typer.Option(
        "--main", help="the tree to run, when the file has several and no "
        "main_tree_to_execute")] = None,
) -> None:
    """Run one closed-loop trial: a tree (or baseline) with a simulated operator (or recorded
    input, or a ROS 2 joystick) on a simulated robot (or a ROS 2 arm)."""
    from phast.formats.recording import RecordingError
    from phast.inputs.replay import ReplayError
    from phast.interop.foxglove import FoxgloveError, RecordingWriteError
    from phast.interop.groot2 import Groot2Error
    from phast.observers.attach import live_observers

    _usage_checks(tree, scene, sim, robot, operator, rate, duration, input_spec)
    check_ports(groot, foxglove)
    robot_name = robot or sim
    if scene is None and Path(tree).is_file():
        beside = scene_beside(tree)
        scene = str(beside) if beside is not None else None
    controller, the_scene = load_checked(tree, main_tree, scene)
    check_outputs(record=record, report=report, force=force,
                  inputs={"the tree": tree if Path(tree).is_file() else None,
                          "the scene": scene, "the replayed input": replay_file(input_spec)})
    try:
        source = make_source(input_spec if input_spec is not None else operator)
    except SourceError as exc:
        raise usage(f"--input {input_spec}: {exc}") from None
    except ReplayError as exc:
        fail(str(exc))
    # A live view of a trial that ends in a fraction of a second shows nothing: the live
    # monitors pace the loop in real time.
    realtime = realtime or groot is not None or foxglove is not None
    the_robot = None
    links: list[Any] = []  # ROS 2 sessions this command opened for its input, closed at the end
    if zenoh is not None or robot_name == "ros2" or (input_spec or "").startswith("ros2-joy"):
        from phast.interop.ros2 import Ros2ConfigError
        from phast.interop.ros2.joy import JoySource
        from phast.interop.ros2.robot import Ros2Robot
        from phast.interop.ros2.session import endpoint_problem

        if zenoh is not None:
            problem = endpoint_problem(zenoh)
            if problem:
                raise usage(f"--zenoh {problem}")
            if robot_name != "ros2" and not isinstance(source, JoySource):
                raise usage("--zenoh is for --robot ros2 and --input ros2-joy")
            if isinstance(source, JoySource):
                source = source.with_endpoint(zenoh)
        if isinstance(source, JoySource):
            realtime = True  # a person's joystick runs in real time
            links.append(source)
        if robot_name == "ros2":
            try:
                the_robot = Ros2Robot.from_scene(the_scene, zenoh=zenoh)
            except Ros2ConfigError as exc:
                fail(str(exc))
    if isinstance(source, DeviceSource):
        realtime = True  # a person's device is read in real time, never faster
    config = TrialConfig(controller, the_scene, source, seed=seed, rate_hz=rate,
                         duration_s=duration, sim=robot_name, realtime=realtime, robot=the_robot)
    observers: list[Observer] = []
    trace = frames = None
    if report is not None:
        from phast.observers.frames import FrameObserver
        from phast.observers.trace import TraceObserver

        trace, frames = TraceObserver(), FrameObserver()
        observers = [trace, frames]
    try:
        live = live_observers(groot=groot, foxglove=foxglove, record=record)
    except (RecordingError, FoxgloveError, Groot2Error) as exc:
        if isinstance(source, DeviceSource):
            source.close()
        for link in links:
            link.close()
        raise monitor_usage(exc) from None
    observers.extend(live)
    if not as_json:
        announce(live)
    try:
        result = run_trial(config, observers=observers)
    except (RobotUnavailable, TrialError) as exc:
        raise usage(str(exc)) from None
    except (TaskError, ControllerError) as exc:
        fail(str(exc))
    except RecordingWriteError as exc:
        fail(f"--record: {exc}; the trial stopped and the robot held")
    finally:
        if isinstance(source, DeviceSource):
            source.close()
        for link in links:
            link.close()
    page = None
    if report is not None and trace is not None and frames is not None:
        page = write_report(report, result, trace, frames, the_scene, controller, tree)
    if as_json:
        data = result.to_json()
        if record is not None:
            data["record"] = record
        print(json.dumps(data, indent=2))
        return
    out = out_console()
    if page is not None:
        out.print(f"report: {page}", markup=False)
    print_summary(out, result, record)


def load_checked(tree: str, main_tree: str | None, scene: str | None) -> tuple[Any, Any]:
    """The command's controller and scene, the tree checked against the scene; exit 1 with
    the located problems if either cannot be used (``phast run`` and ``phast teleop``)."""
    try:
        controller = load_controller(tree, main=main_tree)
    except ControllerError as exc:
        fail(str(exc))
    try:
        the_scene = load_scene(scene)
    except SceneError as exc:
        fail(str(exc))
    check_controller(controller, the_scene)
    return controller, the_scene


def check_controller(controller: Any, scene: Any) -> None:
    """Exit 1 with every located problem if the tree names what the scene lacks."""
    if isinstance(controller, TreeController):
        try:
            controller.check(scene.build_world())
        except ControllerError as exc:
            fail(str(exc))


def replay_file(input_spec: str | None) -> str | None:
    """The file ``--input replay:FILE`` reads, if that is the input."""
    if input_spec is None:
        return None
    kind, _, arg = input_spec.partition(":")
    return arg if kind == "replay" and arg else None


REPORT_FILES = ("report.html", "metrics.json", "*.png")
"""What a trial's report writes into its directory (``--report DIR``)."""


def check_outputs(*, record: str | None, report: str | None, force: bool,
                  inputs: dict[str, str | None]) -> None:
    """A usage error unless ``--record FILE`` and ``--report DIR`` may be written: never an
    input, an existing file only with ``--force`` (:mod:`phast.outputs`)."""
    from phast.outputs import OutputError, check_output_dir, check_output_file

    try:
        if record is not None:
            check_output_file(record, flag="--record", inputs=inputs, force=force)
        if report is not None:
            check_output_dir(report, flag="--report", inputs=inputs, writes=REPORT_FILES)
    except OutputError as exc:
        raise usage(str(exc)) from None


def write_report(report: str, result: TrialResult, trace: Any, frames: Any, scene: Any,
                 controller: Any, tree: str) -> Path:
    """The trial's report page in ``report`` (``--report DIR``); a usage error if it cannot be
    written."""
    from phast.report.page import write_trial_report

    notes = [f"No rendered frames: {frames.error}"] if frames.error else []
    tree_obj = controller.tree if isinstance(controller, TreeController) else None
    try:
        return write_trial_report(report, result, trace.trace, scene, frames.frames,
                                  tree=tree_obj, tree_source=tree, notes=notes)
    except OSError as exc:
        raise usage(f"--report {report}: {exc.strerror or exc}") from None


def print_summary(out: Any, result: TrialResult, record: str | None = None) -> None:
    """The lines ``phast run`` prints at the end of a trial (``phast teleop`` too)."""
    task = TASKS.get(result.task)
    verdict = "success" if result.success else "failure"
    out.print(f"{result.controller} with {result.operator} (seed {result.seed}, {result.sim} at "
              f"{result.rate_hz:g} Hz): {verdict} — {result.reason} after {result.time_s:.2f} s",
              markup=False)
    described = task.describe(result.metrics)
    out.print(f"  {described + '; ' if described else ''}path {result.path_m:.2f} m",
              markup=False)
    phases = ", ".join(f"{k} {v:.2f} s" for k, v in result.phase_time_s.items() if v > 0)
    out.print(f"  phases: {phases}", markup=False)
    out.print(f"  input: {result.rejected_inputs} rejected, {result.held_ticks} ticks held, "
              f"{result.mode_switches} mode switches; safety limited {result.limited_commands} "
              f"commands; tick {result.tick_us['median']:.0f} µs median, "
              f"{result.tick_us['p99']:.0f} µs p99", markup=False)
    if result.realtime:
        share = result.missed_deadlines / result.ticks if result.ticks else 0.0
        out.print(f"  real time: {result.missed_deadlines} of {result.ticks} ticks "
                  f"({100 * share:.1f} %) missed their deadline (started later than their "
                  f"slot of {1e3 / result.rate_hz:g} ms: the machine was busy; the trial's "
                  f"numbers are the same, the robot moved a little late), lateness "
                  f"{result.lateness_us['median']:.0f} µs median", markup=False)
    for part, counted in result.counts.items():
        shown = ", ".join(
            f"{k.replace('_', ' ')} {sum(v.values()) if k == 'rejected' else v}"
            for k, v in counted.items()
            if v not in ("", None) and (k == "rejected" or not isinstance(v, dict)))
        out.print(f"  {part}: {shown}", markup=False)
    if record is not None:
        out.print(f"  recorded to {record}", markup=False)


def announce(observers: list[Observer]) -> None:
    """Say where the live servers listen (on standard error: the output stays the result)."""
    from phast.interop.groot2.observer import Groot2Observer
    from phast.observers.recorder import Recorder

    for obs in observers:
        if isinstance(obs, Groot2Observer):
            print(f"groot2: tcp://127.0.0.1:{obs.port} (publisher {obs.port + 1})",
                  file=sys.stderr, flush=True)
        elif isinstance(obs, Recorder) and obs.port is not None:
            print(f"foxglove: ws://127.0.0.1:{obs.port}", file=sys.stderr, flush=True)


def replay(
    recording: Annotated[str, typer.Argument(help="an MCAP recording of phast run --record")],
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
    still: Annotated[str | None, typer.Option(
        metavar="PNG", help="also draw the recorded 3D scene (its /scene and /tf) into this "
        "PNG file")] = None,
    at: Annotated[float | None, typer.Option(
        metavar="S", help="the trial time of the --still picture (default: the end)")] = None,
) -> None:
    """Summarise a recorded trial: duration, phases, the task, input problems, how it ended."""
    from phast.formats.recording import RecordingError, read_recording, summarize_file
    from phast.interop.foxglove import SCENE, TF

    if not Path(recording).is_file():
        raise usage(f"{recording}: no such file")
    if still is not None and Path(still).suffix.lower() != ".png":
        raise usage(f"--still {still}: give a .png file")
    if still is not None:
        from phast.outputs import OutputError, check_output_file

        try:
            check_output_file(still, flag="--still", inputs={"the recording": recording},
                              force=True)
        except OutputError as exc:
            raise usage(str(exc)) from None
    try:
        summary, scan = summarize_file(recording)
    except RecordingError as exc:
        fail(str(exc))
    damage = scan.damage
    if damage is not None and not damage.cut_short:
        _print_replay(summary, recording, as_json)
        fail(f"{recording}: damaged at byte {damage.offset} of {scan.size} ({damage.reason}); "
             f"recovered {scan.messages} messages, {summary['ticks']} ticks "
             f"({summary['duration_s']:.2f} s)")
    if still is not None:
        from phast.interop.foxglove.preview import PreviewError, render_png

        try:
            rec = read_recording(recording, topics=(SCENE, TF))
            render_png(rec, still, at_s=at, title=f"{Path(recording).name}"
                       + (f" at {at:g} s" if at is not None else ""))
        except (PreviewError, RecordingError) as exc:
            fail(str(exc))
        except OSError as exc:
            raise usage(f"--still {still}: cannot write: {exc.strerror or exc}") from None
    _print_replay(summary, recording, as_json)
    if damage is not None and not as_json:
        print(f"phast replay: note: {recording} ends early at byte {damage.offset} "
              f"({damage.reason}); everything before it was read", file=sys.stderr)


def _print_replay(summary: dict[str, Any], recording: str, as_json: bool) -> None:
    """``phast replay``'s summary of a recording."""
    if as_json:
        print(json.dumps(summary, indent=2))
        return
    out = out_console()
    trial = summary["trial"]
    what = (f"{trial.get('controller', '?')} with {trial.get('operator', '?')} "
            f"(seed {trial.get('seed', '?')})") if trial else "a trial"
    cut = " — the file ends early (the run was cut short)" if summary["truncated"] else ""
    out.print(f"{recording}: {what}, {summary['duration_s']:.2f} s, {summary['ticks']} ticks{cut}",
              markup=False)
    end: Any = summary["end"]
    if end:
        out.print(f"  ended: {end.get('reason')} ({'success' if end.get('success') else 'failure'})",
                  markup=False)
    phases = ", ".join(f"{k} {v:.2f} s" for k, v in summary["phase_time_s"].items() if v > 0)
    out.print(f"  phases: {phases}", markup=False)
    if summary["task"] in TASKS:
        described = TASKS.get(summary["task"]).describe(summary)
        if described:
            out.print(f"  {described}", markup=False)
    out.print(f"  input: {summary['rejected_inputs']} rejected samples, {summary['held_ticks']} "
              f"ticks held; events: {summary['events']}", markup=False)
