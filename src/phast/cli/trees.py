"""``phast check``, ``phast show``, ``phast fmt``, ``phast palette``: trees and the node
palette."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from phast.analysis.check import TreeCheck, check_tree
from phast.cli.common import EXIT_INVALID, EXIT_OK, err_console, fail, out_console, usage
from phast.formats.btcpp import load_tree
from phast.formats.text import escape, tree_renderable
from phast.palette.registry import PALETTE
from phast.scene import Scene, SceneError, load_scene, scene_beside
from phast.tasks.base import TaskError
from phast.tasks.registry import task_class

DEFAULT_SCENE = "the default scene"

MAIN_HELP = ("the tree to use, by its ID, when a file has several (default: "
             "main_tree_to_execute, else the only one)")


def check(
    trees: Annotated[list[str], typer.Argument(help="tree files (BT.CPP v4 XML)")],
    scene: Annotated[str | None, typer.Option(help="check object, keypoint and path names "
                                              "against this scene (TOML; default: each "
                                              "tree's own, the .toml beside it, else the "
                                              "packaged default scene)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print machine-readable results")] = False,
    strict: Annotated[bool, typer.Option(
        "--strict", help="coverage warnings (gaps, phases never active, redundant conditions, "
        "SCANs acting outside their reach) become errors")] = False,
    map_file: Annotated[str | None, typer.Option(
        "--map", help="write a phase map of each valid tree (PNG, SVG or PDF): the feature "
        "plane coloured by active phase")] = None,
    features: Annotated[str | None, typer.Option(
        help="features drawn by --map, comma-separated, e.g. distance,tilt")] = None,
    main: Annotated[str | None, typer.Option(help=MAIN_HELP)] = None,
) -> None:
    """Check tree files against the PHAST rules; every problem is reported with file and line.

    Valid trees are also analysed for coverage: where each phase is active, states where no
    phase is (the robot holds), phases that can never be active, redundant conditions, and
    SCANs that act toward a target however far away it is. These are warnings.
    """
    for path in trees:
        if not Path(path).is_file():
            raise usage(f"{path}: no such file" if not Path(path).exists()
                        else f"{path}: not a regular file")
    the_scene = None
    if scene is not None:
        try:
            the_scene = _checked_scene(scene)
        except (SceneError, TaskError) as exc:
            raise usage(str(exc)) from None
    scenes = [scene if scene is not None else _beside(path) for path in trees]
    loaded: dict[str, Scene] = {} if the_scene is None or scene is None else {scene: the_scene}
    for own in dict.fromkeys(s for s in scenes if s is not None and s not in loaded):
        try:
            loaded[own] = _checked_scene(own)
        except (SceneError, TaskError) as exc:
            fail(str(exc))
    if None in scenes:  # a tree with no scene of its own is checked against the default one
        loaded[DEFAULT_SCENE] = load_scene(None)
    checks = [check_tree(path, loaded[s or DEFAULT_SCENE], scene_name=s or DEFAULT_SCENE,
                         strict=strict, main=main) for path, s in zip(trees, scenes, strict=True)]
    maps = _draw_maps(checks, map_file, features)
    if as_json:
        payload = [c.to_json(maps.get(k, "")) for k, c in enumerate(checks)]
        print(json.dumps(payload[0] if len(payload) == 1 else payload, indent=2))
    else:
        out = out_console()
        for k, c in enumerate(checks):
            r = c.result
            for d in r.diagnostics:
                out.print(d.format(), markup=False)
            if r.valid and r.tree is not None:
                n = len(r.tree.phases)
                w = len(r.warnings)
                extra = f", {w} warning{'s' if w != 1 else ''}" if w else ""
                out.print(f"{r.file}: ok, tree {r.tree.name!r} with {n} phases{extra}",
                          markup=False)
            else:
                e = len(r.errors)
                out.print(f"{r.file}: invalid, {e} error{'s' if e != 1 else ''}", markup=False)
            if c.coverage is not None:
                out.print(f"{r.file}: {c.coverage.summary()}", markup=False)
                if k in maps:
                    out.print(f"{r.file}: phase map written to {maps[k]}", markup=False)
    raise typer.Exit(EXIT_OK if all(c.valid for c in checks) else EXIT_INVALID)


def _draw_maps(checks: list[TreeCheck], map_file: str | None,
               features: str | None) -> dict[int, str]:
    """With ``map_file``, the phase map of every analysed tree (by index): the file written."""
    if map_file is None:
        return {}
    if Path(map_file).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise usage(f"--map {map_file}: give a .png, .svg or .pdf file")
    from phast.analysis.phasemap import draw_phase_map

    names = [f for f in (features or "").split(",") if f.strip()] or None
    out: dict[int, str] = {}
    for k, c in enumerate(checks):
        if c.coverage is None:
            continue
        target = Path(map_file)
        if len(checks) > 1:
            target = target.with_name(f"{target.stem}-{Path(c.result.file).stem}{target.suffix}")
        try:
            draw_phase_map(c.coverage, target, names)
        except ValueError as exc:
            raise usage(f"--map: {c.result.file}: {exc}") from None
        except OSError as exc:
            raise usage(f"--map {target}: cannot write: {exc.strerror or exc}") from None
        out[k] = str(target)
    return out


def _checked_scene(path: str) -> Scene:
    """The scene file ``path``, checked by its task too (raises :class:`SceneError` or
    :class:`~phast.tasks.TaskError`)."""
    the_scene = load_scene(path)
    task_class(the_scene)
    return the_scene


def _beside(tree: str) -> str | None:
    beside = scene_beside(tree)
    return None if beside is None else str(beside)


def show(tree: Annotated[str, typer.Argument(help="tree file")],
         main: Annotated[str | None, typer.Option(help=MAIN_HELP)] = None) -> None:
    """Print a tree as text: its phases in priority order with their Conditions and SCANs."""
    if not Path(tree).is_file():
        raise usage(f"{tree}: no such file")
    result = load_tree(tree, main=main)
    if result.tree is None:
        err = err_console()
        for d in result.diagnostics:
            err.print(d.format(), markup=False)
        fail(f"{tree}: not a valid PHAST tree")
    out_console().print(tree_renderable(result.tree, tree))


def fmt(
    trees: Annotated[list[str], typer.Argument(help="tree files (BT.CPP v4 XML)")],
    check_only: Annotated[bool, typer.Option(
        "--check", help="change nothing; exit 1 if a file is not in canonical form")] = False,
    stdout: Annotated[bool, typer.Option(
        "--stdout", help="print the formatted files instead of rewriting them")] = False,
) -> None:
    """Rewrite tree files in PHAST's canonical BT.CPP form, as black does for code.

    Only whitespace changes: an element per line indented by two spaces, attributes in their
    order, the XML declaration. Comments, descriptions, SubTrees, includes and the file's node
    model stay as they are. A file is replaced atomically (a temporary file, then a rename).
    """
    import os
    import tempfile

    from phast.diagnostics import TreeFileError
    from phast.files import UserFileError, read_bytes
    from phast.formats.btcpp import MAX_FILE_BYTES, format_tree_text

    for path in trees:
        if not Path(path).is_file():
            raise usage(f"{path}: no such file" if not Path(path).exists()
                        else f"{path}: not a regular file")
    out = out_console()
    err = err_console()
    changed: list[str] = []
    bad = False
    for path in trees:
        try:
            data = read_bytes(path, MAX_FILE_BYTES)
        except UserFileError as exc:
            err.print(f"{exc}", markup=False)
            bad = True
            continue
        try:
            text = format_tree_text(data, path)
        except TreeFileError as exc:
            for d in exc.diagnostics:
                err.print(d.format(), markup=False)
            bad = True
            continue
        if stdout:
            print(text, end="")  # the file itself: what it holds is written as it is
            continue
        if text.encode() == data:
            continue
        changed.append(path)
        if check_only:
            out.print(f"{path}: would be reformatted", markup=False)
            continue
        target = Path(path)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(tmp, target)
        except OSError as exc:
            Path(tmp).unlink(missing_ok=True)
            fail(f"{path}: cannot write: {exc.strerror or exc}")
        out.print(f"{path}: reformatted", markup=False)
    if bad:
        raise typer.Exit(EXIT_INVALID)
    if check_only and changed:
        raise typer.Exit(EXIT_INVALID)
    if not stdout and not check_only and not changed:
        out.print(f"{len(trees)} file{'s' if len(trees) != 1 else ''} already formatted",
                  markup=False)


def palette(as_json: Annotated[bool, typer.Option("--json", help="print the palette as "
                                                  "JSON")] = False) -> None:
    """List the node palette: every Condition and SCAN with its ports."""
    data = PALETTE.describe()
    if as_json:
        print(json.dumps(data, indent=2))
        return
    out = out_console()
    for node in data:
        out.print(f"[bold]{escape(node['id'])}[/bold] "
                  f"({'SCAN' if node['kind'] == 'Action' else 'Condition'})"
                  f" — {escape(node['description'])}")
        for p in node["ports"]:
            default = "required" if p["default"] is None else f"default {p['default']}"
            rng = f", {p['range']}" if p["range"] else ""
            out.print(f"    {p['name']}: {p['description']} ({default}{rng})", markup=False)
