"""``phast demo``: the main job — pour with the corrected tree in the MuJoCo simulation, live."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from phast.cli.common import EXIT_INVALID, EXIT_OK, MAX_SEED, out_console, usage
from phast.controller import ControllerError
from phast.inputs.registry import PRESETS
from phast.robots.registry import RobotUnavailable, simulation_names
from phast.tasks.registry import TASKS


def demo(
    out: Annotated[str, typer.Option(help="directory for the report")] = "reports/demo",
    operator: Annotated[str, typer.Option(
        help=f"simulated operator preset: {PRESETS.listing()}")] = "joystick",
    seed: Annotated[int, typer.Option(min=0, max=MAX_SEED, help="seed of the operator's noise")] = 0,
    sim: Annotated[str, typer.Option(help=f"simulation: {', '.join(simulation_names())}")] = "mujoco",
    tree: Annotated[str | None, typer.Option(help="tree file (default: activities/pour.xml)")] = None,
    realtime: Annotated[bool | None, typer.Option(
        "--realtime/--fast", help="pace the trial in real time (default: on a terminal)")] = None,
) -> None:
    """Pour water with the corrected tree in the MuJoCo arm simulation, live, then write a report."""
    from phast.demo import DemoError, run_demo

    console = out_console()
    if realtime is None:
        realtime = console.is_terminal
    if tree is not None and not Path(tree).is_file():
        raise usage(f"{tree}: no such file")
    if sim not in simulation_names():
        raise usage(f"--sim {sim}: not a simulation (choose from {', '.join(simulation_names())})")
    if operator not in PRESETS:
        raise usage(f"--operator {operator}: unknown preset (choose from {PRESETS.listing()})")
    from phast.cli.trial import REPORT_FILES
    from phast.outputs import OutputError, check_output_dir

    try:
        check_output_dir(out, flag="--out", inputs={"the tree": tree}, writes=REPORT_FILES)
    except OutputError as exc:
        raise usage(str(exc)) from None
    console.print(f"phast demo: {tree or 'activities/pour.xml'} in the {sim} simulation with "
                  f"the {operator} operator (seed {seed})", markup=False)
    try:
        done = run_demo(out, tree=tree, operator=operator, seed=seed, sim=sim,
                        realtime=realtime, console=console)
    except (DemoError, ControllerError, RobotUnavailable, ValueError) as exc:
        raise usage(str(exc)) from None
    r = done.result
    verdict = "succeeded" if r.success else f"did not succeed ({r.reason})"
    described = TASKS.get(r.task).describe(r.metrics)
    console.print(f"{verdict}: {described + ', ' if described else ''}{r.time_s:.1f} s",
                  markup=False)
    if done.render_error:
        console.print(f"no rendered frames: {done.render_error}", markup=False)
    console.print(f"report: {done.report}", markup=False)
    raise typer.Exit(EXIT_OK if r.success else EXIT_INVALID)
