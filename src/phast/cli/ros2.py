"""``phast sim-node`` and ``phast zenoh-router``: PHAST's simulation on ROS 2, and a router.

``sim-node`` serves a simulation as a ROS 2 node (:mod:`phast.interop.ros2.sim_node`) until
interrupted (SIGINT, SIGTERM) or ``--duration`` is over, then prints what it did.
``zenoh-router`` runs a Zenoh router (:mod:`phast.interop.ros2.router`) for machines without
ROS's ``rmw_zenohd``. Both announce themselves on standard error once ready.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Annotated, Any

import typer

from phast.cli.common import EXIT_INVALID, fail, out_console, usage
from phast.robots.registry import simulation_names
from phast.runtime.trial import check_duration_s, check_rate_hz
from phast.scene import SceneError, load_scene


@contextmanager
def _stop_on_signals() -> Iterator[threading.Event]:
    """An event set by SIGINT or SIGTERM while inside (the previous handlers come back after)."""
    stop = threading.Event()

    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous: dict[signal.Signals, Callable[..., Any] | int | None] = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, handler)
    try:
        yield stop
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def _announce(message: str) -> None:
    print(f"phast: {message}; ready", file=sys.stderr, flush=True)


def sim_node(
    sim: Annotated[str, typer.Option(help="the simulation to serve: kinematic or mujoco")] = "mujoco",
    scene: Annotated[str | None, typer.Option(help="scene file (TOML; its [robot.ros2] names the "
                                              "topics and frames); default: the packaged scene")] = None,
    zenoh: Annotated[str | None, typer.Option(help="Zenoh router, e.g. tcp/localhost:7447 "
                                              "(default: the scene's [robot.ros2] zenoh)")] = None,
    name: Annotated[str, typer.Option(help="ROS 2 node name")] = "phast_sim",
    rate: Annotated[float, typer.Option(help="simulation rate, Hz")] = 100.0,
    duration: Annotated[float | None, typer.Option(help="stop after this long, s (default: "
                                                   "when interrupted)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
) -> None:
    """Serve PHAST's simulation as a ROS 2 node: end-effector targets in; poses, TF, joint states
    and the task's state out (rmw_zenoh's wire format, no ROS install needed)."""
    from phast.interop.ros2 import Ros2ConfigError, Ros2NameError, ros2_settings_from_dict
    from phast.interop.ros2.sim_node import SimNode, SimNodeError

    if sim not in simulation_names():
        raise usage(f"--sim {sim}: not a simulation (choose from {', '.join(simulation_names())})")
    if scene is not None and not Path(scene).is_file():
        raise usage(f"{scene}: no such scene file")
    problem = check_rate_hz(rate) or check_duration_s(duration)
    if problem:
        raise usage(problem)
    try:
        the_scene = load_scene(scene)
    except SceneError as exc:
        fail(str(exc))
    try:
        settings = ros2_settings_from_dict(the_scene.robot_settings.get("ros2"),
                                           the_scene.source or the_scene.name)
        if zenoh is not None:
            settings = settings.with_endpoint(zenoh)
    except Ros2ConfigError as exc:
        if zenoh is not None and exc.problems[0].source == "--zenoh":
            raise usage(str(exc)) from None
        fail(str(exc))
    try:
        node = SimNode(the_scene, sim, settings, name=name, rate_hz=rate)
        with _stop_on_signals() as stop:
            summary = node.run(duration, stop, ready=_announce)
    except Ros2NameError as exc:
        raise usage(str(exc)) from None
    except SimNodeError as exc:
        fail(str(exc))
    if as_json:
        print(json.dumps(summary.to_json(), indent=2))
    else:
        out = out_console()
        t = summary.targets
        out.print(f"phast sim-node: {summary.reason} after {summary.time_s:.2f} s ({summary.ticks} "
                  f"ticks, {summary.missed_deadlines} missed deadlines); targets: {t['accepted']} "
                  f"taken, {t['received'] - t['accepted']} refused; {summary.held_ticks} ticks held",
                  markup=False)
    if summary.reason not in ("stopped", "duration over"):
        raise typer.Exit(EXIT_INVALID)


def zenoh_router(
    listen: Annotated[list[str] | None, typer.Option(
        help="endpoint to listen on (repeatable); default tcp/127.0.0.1:7447")] = None,
) -> None:
    """Run a Zenoh router, as ROS's rmw_zenohd does, until interrupted (loopback by default)."""
    from phast.interop.ros2 import Ros2Error, ZenohRouter
    from phast.interop.ros2.router import DEFAULT_ROUTER_LISTEN

    try:
        router = ZenohRouter(listen or DEFAULT_ROUTER_LISTEN).start()
    except Ros2Error as exc:
        raise usage(str(exc)) from None
    try:
        with _stop_on_signals() as stop:
            _announce(f"zenoh router listening on {', '.join(router.listen)} (id {router.zid()})")
            while not stop.wait(0.2):
                pass
    finally:
        router.close()
