"""The shipped Foxglove layout is the one the code builds, and it shows PHAST's channels."""

from __future__ import annotations

import json
from pathlib import Path

from phast.formats.recording import COMMAND, TREE_STATUS
from phast.interop.foxglove import LOG, SCENE
from phast.interop.foxglove.layout import layout_json, task_plots
from phast.tasks.registry import TASKS

POUR = TASKS.get("pour")

DOC = Path(__file__).resolve().parents[1] / "docs" / "foxglove-layout.json"


def _panels(node: dict) -> list[dict]:
    if node.get("type") == "panel":
        return [node]
    return [p for item in node.get("items", []) for p in _panels(item["content"])]


def test_docs_layout_is_current() -> None:
    assert DOC.read_text(encoding="utf-8") == layout_json(POUR)


def test_layout_shows_scene_tree_status_plots_and_log() -> None:
    layout = json.loads(layout_json(POUR))
    assert layout["version"] == 1
    panels = {p["panelType"]: p for p in _panels(layout["content"])}
    assert set(panels) == {"ThreeDee", "StateTransitions", "Plot", "Log"}
    three_d = panels["ThreeDee"]["config"]
    assert three_d["followTf"] == "world" and {SCENE, COMMAND} <= set(three_d["topics"])
    assert panels["StateTransitions"]["config"]["paths"][0]["value"] == f"{TREE_STATUS}.phase"
    plotted = [p["value"] for p in panels["Plot"]["config"]["paths"]]
    assert plotted == [path for path, _ in task_plots(POUR)]
    assert {f"{POUR.CHANNEL}.poured_ml", f"{POUR.CHANNEL}.tilt_deg"} <= set(plotted)
    assert panels["Log"]["config"]["topicToRender"] == LOG
