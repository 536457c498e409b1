"""``phast check`` coverage findings: located warnings, ``--strict``, ``--json``, ``--map``."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from phast.cli import app

ROOT = Path(__file__).resolve().parents[1]
POUR_PAPER = str(ROOT / "activities" / "pour_paper.xml")
POUR = str(ROOT / "activities" / "pour.xml")
runner = CliRunner()


def check(*args: str):
    return runner.invoke(app, ["check", *args])


def write(tmp_path: Path, name: str, phases: str) -> str:
    path = tmp_path / name
    path.write_text('<?xml version="1.0"?>\n<root BTCPP_format="4">\n<BehaviorTree ID="T">\n'
                    f'<Fallback name="root">\n{phases}\n</Fallback>\n</BehaviorTree>\n</root>\n')
    return str(path)


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_pour_paper_reports_the_hole_and_the_reach_as_located_warnings():
    r = check(POUR_PAPER)
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    gap = next(x for x in lines if "[coverage-gap]" in x)
    assert gap.startswith(f"{POUR_PAPER}:10: warning [coverage-gap] pour: ")
    assert "bottle 0.70 m from the cup, tilted 90°: no phase is active" in gap
    reach = next(x for x in lines if "[out-of-reach]" in x)
    assert reach.startswith(f"{POUR_PAPER}:23: warning [out-of-reach] rotate_about_neck: ")
    assert "rotate_neck is active however far the bottle is from the cup" in reach
    assert sum("    fix: " in x for x in lines) == 2
    assert f"{POUR_PAPER}: ok, tree 'PourPaper' with 3 phases, 2 warnings" in lines


def test_pour_has_no_gaps_and_nothing_unreachable():
    r = check(POUR)
    assert r.exit_code == 0
    assert "warning" not in r.output and "error" not in r.output
    assert "no gaps, every phase can be active" in r.output


def test_strict_makes_coverage_findings_errors():
    r = check("--strict", POUR_PAPER)
    assert r.exit_code == 1
    assert f"{POUR_PAPER}:10: error [coverage-gap]" in r.output
    assert f"{POUR_PAPER}: invalid, 2 errors" in r.output
    assert check("--strict", POUR).exit_code == 0
    data = json.loads(check("--strict", "--json", POUR_PAPER).output)
    assert data["valid"] is False and {e["rule"] for e in data["errors"]} == {
        "coverage-gap", "out-of-reach"}


def test_json_has_coverage_with_witnesses_and_regions():
    r = check("--json", POUR_PAPER)
    assert r.exit_code == 0
    data = json.loads(r.output)
    assert {"file", "valid", "errors", "warnings"} <= set(data)
    assert data["valid"] is True and data["errors"] == []
    assert [w["rule"] for w in data["warnings"]] == ["coverage-gap", "out-of-reach"]
    cov = data["coverage"]
    assert cov["exact"] is True
    [gap] = cov["gaps"]
    assert gap["witness"] == {"distance(bottle,cup)": 0.7, "tilt(bottle)": 90.0}
    assert gap["nodes"] == ["near_cup", "close", "upright"]
    bounds = gap["region"][0]["bounds"]
    assert bounds["distance(bottle,cup)"] == {"lo": 0.5, "hi": None, "lo_closed": False,
                                              "hi_closed": False}
    assert cov["unreachable"] == [] and cov["redundant"] == []
    [reach] = cov["reach"]
    assert reach["nodes"] == ["rotate_neck", "rotate_about_neck"]
    phases = {p["name"]: p for p in cov["phases"]}
    assert list(phases) == ["translate", "rotate_base", "rotate_neck"]
    assert phases["translate"]["text"] == "0.2 ≤ distance(bottle,cup) ≤ 0.5 m"
    assert len(phases["rotate_neck"]["active"]) == 2


def test_json_for_several_files_keeps_a_coverage_per_file():
    data = json.loads(check("--json", POUR_PAPER, POUR).output)
    assert [len(d["coverage"]["gaps"]) for d in data] == [1, 0]
    assert [len(d["coverage"]["phases"]) for d in data] == [3, 4]


def test_never_active_and_redundant_are_located_at_their_nodes(tmp_path):
    path = write(tmp_path, "t.xml", (
        '<Sequence name="near">\n'
        '<Distance name="close" a="bottle" b="cup" op="lt" value="0.3"/>\n'
        '<Distance name="within" a="bottle" b="cup" op="le" value="0.5"/>\n'
        '<Direct object="bottle"/></Sequence>\n'
        '<Sequence name="anywhere"><Direct object="bottle"/></Sequence>\n'
        '<Sequence name="tilted">\n<Tilt object="bottle" op="gt" value="30"/>\n'
        '<Direct object="bottle"/></Sequence>'))
    r = check(path)
    assert r.exit_code == 0, r.output
    assert f"{path}:7: warning [redundant] within: " in r.output
    assert "implied by close" in r.output
    assert f"{path}:10: warning [never-active] tilted: " in r.output
    assert "an earlier phase (near, anywhere) is active" in r.output
    assert "bottle 0.20 m from the cup, tilted 90°: near is active" in r.output
    data = json.loads(check("--json", path).output)
    assert [u["phase"] for u in data["coverage"]["unreachable"]] == ["tilted"]
    assert [x["node"] for x in data["coverage"]["redundant"]] == ["within"]


def test_invalid_trees_are_not_analysed(tmp_path):
    path = write(tmp_path, "bad.xml", '<Sequence name="p"><Tilt object="bottle" op="lt" '
                 'value="3"/></Sequence>')
    r = check("--json", path)
    assert r.exit_code == 1
    assert "coverage" not in json.loads(r.output)


@pytest.mark.slow
def test_map_writes_a_png(tmp_path):
    out = tmp_path / "map.png"
    r = check(POUR_PAPER, "--map", str(out), "--features", "distance,tilt")
    assert r.exit_code == 0, r.output
    assert f"phase map written to {out}" in r.output
    w, h = png_size(out)
    assert w > 600 and h > 400
    data = json.loads(check("--json", POUR_PAPER, "--map", str(out)).output)
    assert data["map"] == str(out)


@pytest.mark.slow
def test_map_for_several_trees_writes_one_file_each(tmp_path):
    out = tmp_path / "map.png"
    r = check(POUR_PAPER, POUR, "--map", str(out))
    assert r.exit_code == 0
    for stem in ("pour_paper", "pour"):
        assert png_size(tmp_path / f"map-{stem}.png")[0] > 0


@pytest.mark.parametrize("args", [
    ["--map", "map.txt"],
    ["--map", "map.png", "--features", "height"],
    ["--map", "no/such/dir/map.png"],
])
@pytest.mark.slow
def test_map_usage_errors_exit_2(tmp_path, args, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = check(POUR_PAPER, *args)
    assert r.exit_code == 2, r.output


@pytest.mark.slow
def test_map_in_a_real_process(tmp_path):
    out = tmp_path / "m.png"
    proc = subprocess.run([sys.executable, "-m", "phast", "check", POUR_PAPER, "--map", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr
    assert out.stat().st_size > 10_000
