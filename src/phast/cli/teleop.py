"""``phast teleop`` and ``phast devices``: a person drives a trial with a device; what devices
are connected (docs/design.md §12)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from phast.baselines.registry import BASELINES
from phast.cli.common import fail, optional_value, out_console, usage
from phast.cli.trees import MAIN_HELP
from phast.cli.trial import (
    FOXGLOVE_PORT,
    GROOT_PORT,
    announce,
    check_outputs,
    check_ports,
    load_checked,
    monitor_usage,
    print_summary,
    write_report,
)
from phast.devices.errors import DeviceError, MappingError
from phast.devices.keyboard import keyboard_help
from phast.devices.registry import DEVICES, get_kind, list_devices, open_device, parse_spec, spec_forms
from phast.devices.source import DeviceSource
from phast.files import describe, is_regular_file
from phast.robots.registry import ROBOTS, RobotUnavailable, simulation_names
from phast.runtime.observer import Observer
from phast.runtime.trial import TrialError, check_duration_s, check_rate_hz
from phast.tasks.base import TaskError
from phast.teleop import VIEWS, run_teleop

TELEOP_HELP = f"""Teleoperate in real time: a tree (or baseline) driven by a person's device.

The live tree view runs in the terminal and, where there is a display, MuJoCo's viewer shows
the arm with the active phase and the task's features. The trial ends when the task is done,
after --duration, with the device's stop button, Q or Esc in the window, or Ctrl-C, with the
summary of phast run and the device's counts.

Devices: {', '.join(spec_forms())}. Mappings: --device-config FILE with a [device] table
(phast devices --config KIND prints the defaults).

Keyboard keys (in the terminal or the 3D window):

```
{keyboard_help()}
```
"""


TELEOP_COMMAND = optional_value(groot=GROOT_PORT, foxglove=FOXGLOVE_PORT)
"""``phast teleop``'s command class: ``--groot`` and ``--foxglove`` take an optional port."""


def _observers(groot: int | None, foxglove: int | None, record: str | None) -> list[Observer]:
    """The session's monitors for other tools and its recording (docs/design.md §14): a
    Groot2 server, Foxglove's live view, the MCAP file — one recorder serves both Foxglove
    sinks. A port that is taken or a file that cannot be written is a usage error, before the
    device opens."""
    from phast.formats.recording import RecordingError
    from phast.interop.foxglove import FoxgloveError
    from phast.interop.groot2 import Groot2Error
    from phast.observers.attach import live_observers

    try:
        return live_observers(groot=groot, foxglove=foxglove, record=record)
    except (RecordingError, FoxgloveError, Groot2Error) as exc:
        raise monitor_usage(exc) from None


def _checks(tree: str, scene: str | None, sim: str, rate: float, duration: float | None,
            view: str, device_config: str | None, record: str | None) -> None:
    if not Path(tree).is_file() and tree not in BASELINES:
        raise usage(f"{tree}: no such tree file (or baseline: {BASELINES.listing()})")
    if scene is not None and not is_regular_file(scene):
        raise usage(f"{scene}: no such scene file" if not Path(scene).exists()
                    else f"{scene}: {describe(scene)}")
    if sim not in ROBOTS:
        raise usage(f"--sim {sim}: unknown simulation (choose from {ROBOTS.listing()})")
    problem = check_rate_hz(rate)
    if problem:
        raise usage(f"--rate {rate:g}: {problem}")
    problem = check_duration_s(duration)
    if problem:
        raise usage(f"--duration {duration:g}: {problem}")
    if view not in VIEWS:
        raise usage(f"--view {view}: choose window or none")
    if device_config is not None and not Path(device_config).is_file():
        raise usage(f"--device-config {device_config}: no such file")


def teleop(
    tree: Annotated[str, typer.Argument(
        help=f"tree file (BT.CPP v4 XML), or a baseline: {BASELINES.listing()}")],
    device: Annotated[str, typer.Option(help=f"the device: {', '.join(spec_forms())}")] = "keyboard",
    device_config: Annotated[str | None, typer.Option(
        help="TOML file with a [device] table: axis order, inversion, deadzone, expo, scale, "
        "buttons")] = None,
    scene: Annotated[str | None, typer.Option(help="scene file (TOML); default: the packaged "
                                              "scene")] = None,
    sim: Annotated[str, typer.Option(
        help=f"the robot: {', '.join(simulation_names())} (simulated), or ros2 (an arm on a "
        "ROS 2 system)")] = "kinematic",
    rate: Annotated[float, typer.Option(help="tick rate, Hz")] = 100.0,
    view: Annotated[str | None, typer.Option(
        help="window: MuJoCo's viewer; none: the terminal only (default: window when there is "
        "a display)")] = None,
    record: Annotated[str | None, typer.Option(help="record the session to this MCAP file (a "
                                               "new file, unless --force)")] = None,
    force: Annotated[bool, typer.Option("--force", help="overwrite an existing --record "
                                        "file")] = False,
    report: Annotated[str | None, typer.Option(help="write a report into this directory")] = None,
    duration: Annotated[float | None, typer.Option(help="session length, s (default: the "
                                                   "scene's time limit)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
    groot: Annotated[int | None, typer.Option(
        metavar="[PORT]", help=f"serve the running tree to Groot2 (BT.CPP's monitor protocol) "
        f"on 127.0.0.1:PORT and PORT+1 (default {GROOT_PORT})")] = None,
    foxglove: Annotated[int | None, typer.Option(
        metavar="[PORT]", help=f"serve the session live to Foxglove on ws://127.0.0.1:PORT "
        f"(default {FOXGLOVE_PORT})")] = None,
    main_tree: Annotated[str | None, typer.Option("--main", help=MAIN_HELP)] = None,
) -> None:
    from phast.formats.recording import RecordingError
    from phast.interop.foxglove import RecordingWriteError
    from phast.observers.viewer import ViewerError, display_available

    if view is None:
        view = "window" if display_available() else "none"
    _checks(tree, scene, sim, rate, duration, view, device_config, record)
    check_outputs(record=record, report=report, force=force,
                  inputs={"the tree": tree if Path(tree).is_file() else None,
                          "the scene": scene, "the device configuration": device_config})
    check_ports(groot, foxglove)
    if view == "window" and not display_available():
        raise usage("--view window: no display here (set DISPLAY, or use --view none)")
    try:
        kind, _ = parse_spec(device)
    except DeviceError as exc:
        raise usage(f"--device {device}: {exc}") from None
    controller, the_scene = load_checked(tree, main_tree, scene)
    options: dict[str, Any] = {}
    if device_config is not None:
        options["config"] = device_config
    if kind.name == "keyboard" and view == "window":
        options["window"] = True
    monitors = _observers(groot, foxglove, record)
    try:
        dev = open_device(device, **options)
    except BaseException as exc:
        for obs in monitors:
            obs.close()
        if isinstance(exc, MappingError):
            fail(str(exc))
        if isinstance(exc, DeviceError):
            raise usage(f"--device {device}: {exc}") from None
        raise
    source = DeviceSource(dev)
    console = out_console()
    for note in dev.notes:
        console.print(f"{device}: {note}", markup=False)
    trace = frames = None
    report_observers: list[Observer] | None = None
    if report is not None:
        from phast.observers.frames import FrameObserver
        from phast.observers.trace import TraceObserver

        trace, frames = TraceObserver(), FrameObserver()
        report_observers = [trace, frames]
    if not as_json:
        console.print(f"phast teleop: {controller.name} with {dev.info.name} ({device}) in the "
                      f"{sim} simulation at {rate:g} Hz; stop with the stop button, Q/Esc in the "
                      "window or Ctrl-C", markup=False)
        announce(monitors)
    try:
        session = run_teleop(controller, source, scene=the_scene, sim=sim, rate_hz=rate,
                             duration_s=duration, view=view, report=report_observers,
                             console=None if as_json else console, live=not as_json,
                             observers=monitors)
    except (RobotUnavailable, TrialError, ViewerError) as exc:
        raise usage(str(exc)) from None
    except RecordingWriteError as exc:
        fail(f"--record: {exc}; the session stopped and the robot held")
    except RecordingError as exc:
        raise usage(str(exc)) from None
    except TaskError as exc:
        fail(str(exc))
    finally:
        for obs in monitors:  # closed by the trial once it starts; not if it never did
            obs.close()
        source.close()
    page = None
    if report is not None and trace is not None and frames is not None:
        page = write_report(report, session.result, trace, frames, the_scene, controller, tree)
    if as_json:
        data = session.to_json()
        if record is not None:
            data["record"] = record
        print(json.dumps(data, indent=2))
        return
    if page is not None:
        console.print(f"report: {page}", markup=False)
    print_summary(console, session.result, record)
    d = session.device
    h = d["holds"]
    line = (f"  device {d['spec']} ({d['name']}): {d['samples']} samples, {d['rejected']} "
            f"rejected, {d['stuck']} stuck, {d['dropouts']} dropouts; held {h['disconnected']} "
            f"ticks disconnected, {h['fault']} on bad input, {h['clutch']} without the clutch")
    if d["mode_switches"] or source.modal:
        line += (f"; {d['mode_switches']} mode switches, {d['mode_switch_s']:.1f} s "
                 f"({100 * d['mode_switch_share']:.0f} %) switching")
    console.print(line, markup=False)
    if d["sent_nothing"]:
        console.print(f"  {d['spec']} sent nothing: the robot held all along", markup=False)


teleop.__doc__ = TELEOP_HELP


def devices(
    as_json: Annotated[bool, typer.Option("--json", help="print the list as JSON")] = False,
    config: Annotated[str | None, typer.Option(
        help=f"print the default mapping of a device kind as a --device-config file "
        f"({DEVICES.listing()})")] = None,
) -> None:
    """List the connected input devices (spec, name, axes, buttons); the keyboard is always there."""
    if config is not None:
        from phast.devices.config import mapping_toml

        try:
            kind = get_kind(config)
        except DeviceError as exc:
            raise usage(f"--config {config}: {exc}") from None
        print(mapping_toml(kind), end="")
        return
    found = list_devices()
    if as_json:
        print(json.dumps([d.to_json() for d in found], indent=2))
        return
    out = out_console()
    if not found:
        out.print("no devices connected (the keyboard is always there: --device keyboard)",
                  markup=False)
        return
    for d in found:
        out.print(f"{d.spec:<14} {d.name}", markup=False)
        out.print(f"{'':<14} axes: {', '.join(d.axes) or '-'}", markup=False)
        out.print(f"{'':<14} buttons: {', '.join(d.buttons) or '-'}", markup=False)
    out.print("keyboard       always there (--device keyboard)", markup=False)


__all__ = ["devices", "teleop"]
