"""The ``phast`` command (docs/design.md §6). Thin: it parses arguments, calls the library and
formats the result; a module per command group:

* :mod:`phast.cli.trees` — ``check``, ``show``, ``fmt``, ``palette``;
* :mod:`phast.cli.trial` — ``run``, ``replay``;
* :mod:`phast.cli.teleop` — ``teleop``, ``devices``;
* :mod:`phast.cli.study` — ``eval``;
* :mod:`phast.cli.demo` — ``demo``;
* :mod:`phast.cli.studio` — ``studio``;
* :mod:`phast.cli.ros2` — ``sim-node``, ``zenoh-router``.

Errors and exit codes are those of :mod:`phast.cli.common`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated

import typer

from phast.cli import demo, ros2, studio, study, teleop, trees, trial
from phast.cli.common import PhastGroup, package_version

app = typer.Typer(
    name="phast",
    cls=PhastGroup,
    add_completion=False,
    no_args_is_help=True,
    help="PHAST: assistive teleoperation with phase-switching behavior trees.",
    pretty_exceptions_enable=False,
    rich_markup_mode="markdown",
)


def _version(value: bool) -> None:
    if value:
        print(f"phast {package_version()}")
        raise typer.Exit(0)


@app.callback()
def _options(
    version: Annotated[bool, typer.Option(
        "--version", is_eager=True, callback=_version,
        help="Print PHAST's version and exit.")] = False,
) -> None:
    """PHAST: assistive teleoperation with phase-switching behavior trees."""


app.command()(trees.check)
app.command()(trees.show)
app.command()(trees.fmt)
app.command()(trees.palette)
app.command(cls=trial.RUN_COMMAND)(trial.run)
app.command()(trial.replay)
app.command(cls=teleop.TELEOP_COMMAND)(teleop.teleop)
app.command()(teleop.devices)
app.command("eval", cls=study.COMMAND)(study.eval_)
app.command()(demo.demo)
app.command()(studio.studio)
app.command("sim-node")(ros2.sim_node)
app.command("zenoh-router")(ros2.zenoh_router)


def main() -> None:
    """Console entry point."""
    app(prog_name="phast")


def run_command(argv: Sequence[str]) -> int:
    """``phast ARGV`` as a function, for scripts and tests: its exit status."""
    code: int = app(list(argv), prog_name="phast", standalone_mode=False)
    return code
