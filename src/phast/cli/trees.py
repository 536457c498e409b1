"""``phast check``, ``phast show``, ``phast palette``: trees and the node palette."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from phast.analysis.check import TreeCheck, check_tree
from phast.cli.common import EXIT_INVALID, EXIT_OK, err_console, fail, out_console, usage
from phast.formats.btcpp import load_tree
from phast.formats.text import tree_renderable
from phast.palette.registry import PALETTE
from phast.scene import Scene, SceneError, load_scene, scene_beside


def check(
    trees: Annotated[list[str], typer.Argument(help="tree files (BT.CPP v4 XML)")],
    scene: Annotated[str | None, typer.Option(help="check object, keypoint and path names "
                                              "against this scene (TOML; default: each "
                                              "tree's own, the .toml beside it)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print machine-readable results")] = False,
    strict: Annotated[bool, typer.Option(
        "--strict", help="coverage warnings (gaps, phases never active, redundant conditions, "
        "SCANs acting outside their reach) become errors")] = False,
    map_file: Annotated[str | None, typer.Option(
        "--map", help="write a phase map of each valid tree (PNG, SVG or PDF): the feature "
        "plane coloured by active phase")] = None,
    features: Annotated[str | None, typer.Option(
        help="features drawn by --map, comma-separated, e.g. distance,tilt")] = None,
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
            the_scene = load_scene(scene)
        except SceneError as exc:
            raise usage(str(exc)) from None
    scenes = [scene if scene is not None else _beside(path) for path in trees]
    loaded: dict[str, Scene] = {} if the_scene is None or scene is None else {scene: the_scene}
    for own in dict.fromkeys(s for s in scenes if s is not None and s not in loaded):
        try:
            loaded[own] = load_scene(own)
        except SceneError as exc:
            fail(str(exc))
    checks = [check_tree(path, loaded[s] if s is not None else None, scene_name=s or "",
                         strict=strict) for path, s in zip(trees, scenes, strict=True)]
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


def _beside(tree: str) -> str | None:
    beside = scene_beside(tree)
    return None if beside is None else str(beside)


def show(tree: Annotated[str, typer.Argument(help="tree file")]) -> None:
    """Print a tree as text: its phases in priority order with their Conditions and SCANs."""
    if not Path(tree).is_file():
        raise usage(f"{tree}: no such file")
    result = load_tree(tree)
    if result.tree is None:
        err = err_console()
        for d in result.diagnostics:
            err.print(d.format(), markup=False)
        fail(f"{tree}: not a valid PHAST tree")
    out_console().print(tree_renderable(result.tree, tree))


def palette(as_json: Annotated[bool, typer.Option("--json", help="print the palette as "
                                                  "JSON")] = False) -> None:
    """List the node palette: every Condition and SCAN with its ports."""
    data = PALETTE.describe()
    if as_json:
        print(json.dumps(data, indent=2))
        return
    out = out_console()
    for node in data:
        out.print(f"[bold]{node['id']}[/bold] ({'SCAN' if node['kind'] == 'Action' else 'Condition'})"
                  f" — {node['description']}")
        for p in node["ports"]:
            default = "required" if p["default"] is None else f"default {p['default']}"
            rng = f", {p['range']}" if p["range"] else ""
            out.print(f"    {p['name']}: {p['description']} ({default}{rng})", markup=False)
