"""``phast studio``: the browser studio — author, check and watch PHAST trees (docs/design.md §13)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from phast.cli.common import fail, usage


def studio(
    workspace: Annotated[str, typer.Option(help="directory whose tree files (.xml) and scenes "
                                           "(.toml) the studio opens and saves")] = ".",
    host: Annotated[str, typer.Option(help="address to listen on; anything but loopback is "
                                      "reachable from other computers (a warning says so)")]
    = "127.0.0.1",
    port: Annotated[int, typer.Option(help="port to listen on; 0: any free port")] = 8710,
    no_browser: Annotated[bool, typer.Option("--no-browser", help="do not open the page in a "
                                             "web browser")] = False,
) -> None:
    """Serve PHAST Studio: prints `studio: http://HOST:PORT/?token=TOKEN`, then serves until
    Ctrl-C. The page edits trees by drag and drop (checked as you edit, with the phase map)
    and runs them: a 3D view, the tree's node states live, plots, the report at the end."""
    from phast.studio import StudioError, serve

    if not Path(workspace).is_dir():
        raise usage(f"--workspace {workspace}: no such directory")
    if not 0 <= port <= 65535:
        raise usage(f"--port {port}: a port is in [0, 65535] (0: any free port)")
    if not host.strip():
        raise usage("--host: give an address, e.g. 127.0.0.1")
    try:
        serve(workspace, host=host, port=port, open_browser=not no_browser)
    except StudioError as exc:
        fail(str(exc), code=2)
    except KeyboardInterrupt:
        raise typer.Abort() from None
