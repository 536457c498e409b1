"""Checking a tree as one result (``phast.analysis.check``): what ``phast check --json`` prints
for a file (docs/design.md §6) and what the studio returns (docs/design.md §13) come from the
same function."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from phast.analysis.check import check_tree, check_tree_text
from phast.cli import app
from phast.scene import load_scene

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]


def cli_json(*args: str) -> dict:
    res = runner.invoke(app, ["check", *args, "--json"])
    return json.loads(res.stdout)


def test_the_library_gives_the_command_line_s_entry(pour_paper_path: Path):
    entry = check_tree(str(pour_paper_path)).to_json()
    assert entry == cli_json(str(pour_paper_path))
    assert [w["rule"] for w in entry["warnings"]] == ["coverage-gap", "out-of-reach"]
    assert entry["coverage"]["gaps"][0]["node"] == "pour"


def test_with_a_scene_the_names_are_checked(tmp_path: Path, pour_path: Path):
    scene = load_scene()
    renamed = tmp_path / "t.xml"
    renamed.write_text(pour_path.read_text().replace('b="cup"', 'b="mug"', 1))
    got = check_tree(str(renamed), scene, scene_name="default").to_json()
    assert not got["valid"] and "coverage" not in got
    assert got["errors"][0]["rule"] == "scene" and "mug" in got["errors"][0]["message"]
    scene_file = "src/phast/data/default_scene.toml"
    again = check_tree(str(renamed), load_scene(scene_file), scene_name=scene_file).to_json()
    assert again == cli_json(str(renamed), "--scene", scene_file)


def test_text_and_file_agree_but_for_the_file_name(pour_path: Path):
    from_file = check_tree(str(pour_path)).to_json()
    from_text = check_tree_text(pour_path.read_text(), "pour.xml").to_json()
    assert from_text["file"] == "pour.xml"
    assert from_text["valid"] and from_text["phases"] == from_file["phases"]
    assert _without_files(from_text["coverage"]) == _without_files(from_file["coverage"])


def _without_files(data: object) -> object:
    if isinstance(data, dict):
        return {k: _without_files(v) for k, v in data.items() if k != "file"}
    if isinstance(data, list):
        return [_without_files(v) for v in data]
    return data


def test_strict_turns_findings_into_errors_and_the_tree_invalid(pour_paper_path: Path):
    got = check_tree(str(pour_paper_path), strict=True).to_json()
    assert not got["valid"] and {e["rule"] for e in got["errors"]} >= {"coverage-gap"}
    assert "coverage" in got


def test_a_broken_text_is_reported_not_raised():
    got = check_tree_text("<root BTCPP_format='4'><BehaviorTree ID='T'>", "x.xml").to_json()
    assert not got["valid"] and got["errors"][0]["file"] == "x.xml"
    assert "coverage" not in got and "phases" not in got


NEAR_ONLY = """<root BTCPP_format="4">
  <BehaviorTree ID="Near">
    <Fallback name="pour">
      <Sequence name="approach">
        <Distance name="near_cup" a="bottle" b="cup" op="le" value="0.50"/>
        <ProjectToLine name="to_cup" object="bottle" target="cup"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
"""


def test_a_scene_that_starts_where_no_phase_is_active_is_a_finding_with_the_start():
    scene = load_scene()
    check = check_tree_text(NEAR_ONLY, "near.xml", scene)
    start = [w for w in check.to_json()["warnings"] if w["rule"] == "start-in-gap"]
    assert len(start) == 1 and start[0]["line"] == 3 and start[0]["node"] == "pour"
    assert "the scene starts where no phase is active (bottle 0.69 m from the cup)" in \
        start[0]["message"] and "near_cup in approach" in start[0]["message"]
    (finding,) = check.to_json()["coverage"]["start"]
    world = scene.build_world()
    start_m = float(np.linalg.norm(np.subtract(world.get("bottle").pose.position,
                                               world.get("cup").pose.position)))
    assert finding["witness"] == {"distance(bottle,cup)": pytest.approx(start_m)}
    # no scene, no start to judge; a tree active at the start: no finding
    assert not [w for w in check_tree_text(NEAR_ONLY, "near.xml").to_json()["warnings"]
                if w["rule"] == "start-in-gap"]
    shipped = check_tree(str(ROOT / "activities" / "pour.xml"), scene)
    assert "start-in-gap" not in {w["rule"] for w in shipped.to_json()["warnings"]}
