"""``phast check``, ``phast show``, ``phast palette``: trees and the node palette."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from phast.cli.common import EXIT_INVALID, EXIT_OK, err_console, fail, out_console, usage
from phast.diagnostics import Diagnostic
from phast.formats.btcpp import LoadResult, load_tree
from phast.formats.text import tree_renderable
from phast.palette.registry import PALETTE
from phast.scene import SceneError, load_scene, scene_beside


def check_file(path: str, scene_path: str | None = None) -> LoadResult:
    """Load a tree and, with a scene, check every name it uses against the scene's world."""
    result = load_tree(path)
    if result.tree is not None and scene_path is not None:
        world = load_scene(scene_path).build_world()
        for phase, node, problem in result.tree.check_world(world):
            result.diagnostics.append(Diagnostic(
                "error", "scene", problem, phase.source or path, node.line, node.name,
                f"use a name from the scene {scene_path}",
            ))
        if result.errors:
            result.tree = None
    return result


def _result_json(result: LoadResult) -> dict[str, Any]:
    def entry(d: Diagnostic) -> dict[str, Any]:
        return {"line": d.line, "node": d.node, "message": d.message, "rule": d.rule,
                "hint": d.hint, "file": d.file}

    out: dict[str, Any] = {
        "file": result.file,
        "valid": result.valid,
        "tree": result.main_tree or None,
        "errors": [entry(d) for d in result.errors],
        "warnings": [entry(d) for d in result.warnings],
    }
    if result.tree is not None:
        out["phases"] = [p.name for p in result.tree.phases]
    return out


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
    if scene is not None:
        try:
            load_scene(scene)
        except SceneError as exc:
            raise usage(str(exc)) from None
    scenes = [scene if scene is not None else _beside(path) for path in trees]
    for own in {s for s in scenes if s is not None and s != scene}:
        try:
            load_scene(own)
        except SceneError as exc:
            fail(str(exc))
    results = [check_file(path, s) for path, s in zip(trees, scenes, strict=True)]
    coverage = _coverage(results, scenes, strict, map_file, features)
    if as_json:
        payload: Any = [_result_json(r) for r in results]
        for k, (report, written) in coverage.items():
            payload[k]["coverage"] = report.to_json()
            if written:
                payload[k]["map"] = written
        print(json.dumps(payload[0] if len(payload) == 1 else payload, indent=2))
    else:
        out = out_console()
        for k, r in enumerate(results):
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
            if k in coverage:
                report, written = coverage[k]
                out.print(f"{r.file}: {report.summary()}", markup=False)
                if written:
                    out.print(f"{r.file}: phase map written to {written}", markup=False)
    raise typer.Exit(EXIT_OK if all(r.valid for r in results) else EXIT_INVALID)


def _beside(tree: str) -> str | None:
    beside = scene_beside(tree)
    return None if beside is None else str(beside)


def _coverage(results: list[LoadResult], scenes: list[str | None], strict: bool,
              map_file: str | None, features: str | None) -> dict[int, tuple[Any, str]]:
    """Coverage analysis of every valid tree (by index): its findings join the diagnostics;
    with ``map_file`` a phase map is written per tree."""
    from phast.analysis import analyze

    names = [f for f in (features or "").split(",") if f.strip()] or None
    if map_file is not None and Path(map_file).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise usage(f"--map {map_file}: give a .png, .svg or .pdf file")
    valid = [k for k, r in enumerate(results) if r.valid and r.tree is not None]
    out: dict[int, tuple[Any, str]] = {}
    for k in valid:
        r = results[k]
        assert r.tree is not None
        scene = scenes[k]
        world = load_scene(scene).build_world() if scene is not None else None
        report = analyze(r.tree, world)
        r.diagnostics.extend(report.diagnostics(strict=strict))
        written = ""
        if map_file is not None:
            from phast.analysis.phasemap import draw_phase_map

            target = Path(map_file)
            if len(results) > 1:
                target = target.with_name(f"{target.stem}-{Path(r.file).stem}{target.suffix}")
            try:
                draw_phase_map(report, target, names)
            except ValueError as exc:
                raise usage(f"--map: {r.file}: {exc}") from None
            except OSError as exc:
                raise usage(f"--map {target}: cannot write: {exc.strerror or exc}") from None
            written = str(target)
        out[k] = (report, written)
    return out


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
