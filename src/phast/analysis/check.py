"""Checking a tree file: the structural rules, the scene's names and the coverage, as one result.

This is what ``phast check`` runs for each file (docs/design.md §6) and what the studio's
``POST /api/check`` and ``GET /api/trees/{path}`` return (docs/design.md §13): one code path,
so the command line and the studio say the same about the same tree.

1. the file is read and checked against the rules of docs/design.md §4
   (:func:`phast.formats.btcpp.load_tree`);
2. with a scene, every object and keypoint the tree names must exist in the scene's world;
3. a valid tree is analysed for coverage (:func:`phast.analysis.coverage.analyze`): its
   findings join the diagnostics as warnings (errors with ``strict``); with a scene, also
   whether the scene starts where no phase is active
   (:func:`~phast.analysis.coverage.start_in_gap`).

:meth:`TreeCheck.to_json` is one entry of ``phast check --json``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from phast.analysis.coverage import CoverageReport, CoverageTooComplex, analyze, start_in_gap
from phast.analysis.features import is_self_distance
from phast.diagnostics import Diagnostic
from phast.formats.btcpp import LoadResult, load_tree, load_tree_string
from phast.palette.base import ThresholdCondition
from phast.scene.model import Scene


@dataclass(frozen=True)
class TreeCheck:
    """What checking one tree found: the loaded file with every diagnostic, and the coverage
    report of a valid tree (``None`` when the tree is not valid)."""

    result: LoadResult
    coverage: CoverageReport | None

    @property
    def valid(self) -> bool:
        return self.result.valid

    def to_json(self, map_file: str = "") -> dict[str, Any]:
        """One entry of ``phast check --json``: ``file``, ``valid``, ``tree``, ``errors``,
        ``warnings`` (each ``{line, node, message, rule, hint, file}``), the ``phases`` of a
        valid tree, its ``coverage`` and, when one was drawn, the ``map`` file."""
        result = self.result
        out: dict[str, Any] = {
            "file": result.file,
            "valid": result.valid,
            "tree": result.main_tree or None,
            "errors": [_entry(d) for d in result.errors],
            "warnings": [_entry(d) for d in result.warnings],
        }
        if result.tree is not None:
            out["phases"] = [p.name for p in result.tree.phases]
        if self.coverage is not None:
            out["coverage"] = self.coverage.to_json()
            if map_file:
                out["map"] = map_file
        return out


def _entry(d: Diagnostic) -> dict[str, Any]:
    return {"line": d.line, "node": d.node, "message": d.message, "rule": d.rule,
            "hint": d.hint, "file": d.file}


def check_tree(path: str, scene: Scene | None = None, *, scene_name: str = "",
               strict: bool = False, main: str | None = None) -> TreeCheck:
    """Check the tree file ``path`` (see the module docstring); never raises for problems in
    the file. ``scene_name`` is how diagnostics about the scene's names refer to it; ``main``
    picks the tree of a file with several."""
    return _finish(load_tree(path, main=main), path, scene, scene_name, strict)


def check_tree_text(xml: str, file: str = "<string>", scene: Scene | None = None, *,
                    scene_name: str = "", strict: bool = False) -> TreeCheck:
    """:func:`check_tree` for a tree given as XML text; diagnostics name ``file``."""
    return _finish(load_tree_string(xml, file), file, scene, scene_name, strict)


def _finish(result: LoadResult, path: str, scene: Scene | None, scene_name: str,
            strict: bool) -> TreeCheck:
    if result.tree is not None and scene is not None:
        where = scene_name or scene.name
        for phase, node, problem in result.tree.check_world(scene.build_world()):
            result.diagnostics.append(Diagnostic(
                "error", "scene", problem, phase.source or path, node.line, node.name,
                f"use a name of the scene ({where})",
            ))
        if result.errors:
            result.tree = None
    if result.tree is not None:
        for phase in result.tree.phases:
            for cond in phase.conditions:
                if isinstance(cond, ThresholdCondition) and \
                        is_self_distance(cond.FEATURE, cond.objects()):
                    result.diagnostics.append(Diagnostic(
                        "warning", "self-distance", f"{cond.ID} measures the distance of "
                        f"{cond.objects()[0]!r} to itself, always 0 m: the condition is "
                        f"constant", phase.source or path, cond.line, cond.name,
                        "name two different objects in a and b"))
    if not result.valid or result.tree is None:
        return TreeCheck(result, None)
    try:
        report = analyze(result.tree, scene.build_world() if scene is not None else None)
    except CoverageTooComplex as exc:
        tree = result.tree
        result.diagnostics.append(Diagnostic(
            "warning", "coverage-skipped", f"{exc} ({len(tree.phases)} phases); no coverage "
            "findings for this tree", tree.source or path, tree.line, tree.root_name,
            "fewer phases, or conditions on fewer features, keep the analysis exact"))
        return TreeCheck(result, None)
    if scene is not None:
        found = start_in_gap(report, scene.build_world(), result.tree.source or path)
        if found is not None:
            report.findings.insert(0, found)
    result.diagnostics.extend(report.diagnostics(strict=strict))
    return TreeCheck(result, report)
