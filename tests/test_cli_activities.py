"""The command line with the activities beyond pouring: check, run, the scene beside a tree."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ACTIVITIES = sorted(str(p) for p in (ROOT / "activities").glob("*.xml"))


def phast(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "phast", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


@pytest.mark.slow
def test_check_passes_the_shipped_activities_without_coverage_gaps():
    proc = phast("check", *ACTIVITIES, "--json")
    assert proc.returncode == 0, proc.stderr
    results = {Path(r["file"]).stem: r for r in json.loads(proc.stdout)}
    assert {"pour", "pour_paper", "serve", "pour_choice"} <= set(results)
    for name in ("pour", "serve", "pour_choice"):
        r = results[name]
        assert r["valid"] and r["warnings"] == [], (name, r["warnings"])
        assert r["coverage"]["gaps"] == []
    features = {f["key"] for f in results["pour_choice"]["coverage"]["features"]}
    assert features == {"confidence({goal})", "distance(bottle,{goal})", "tilt(bottle)"}
    assert [f["key"] for f in results["serve"]["coverage"]["features"]] == ["progress(cup,route)"]


@pytest.mark.parametrize("activity", ["serve", "pour_choice"])
@pytest.mark.slow
def test_run_an_activity_with_the_joystick(activity):
    proc = phast("run", f"activities/{activity}.xml", "--operator", "joystick", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["task"] == activity and data["success"] is True
    assert data["collision"] == 0 and data["min_clearance_m"] > 0.0
    assert data["phase_time_s"]["none"] == 0.0


@pytest.mark.slow
def test_direct_runs_each_activity_in_its_scene():
    for activity in ("serve", "pour_choice"):
        proc = phast("run", "direct", "--scene", f"activities/{activity}.toml", "--operator",
                     "joystick", "--json")
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout)["task"] == activity


@pytest.mark.slow
def test_a_follow_path_whose_path_the_scene_lacks_is_an_error(tmp_path):
    tree = tmp_path / "lost.xml"
    tree.write_text('<root BTCPP_format="4"><BehaviorTree ID="Lost"><Fallback name="r">'
                    '<Sequence name="carry"><FollowPath name="follow" object="cup" '
                    'path="corridor"/></Sequence></Fallback></BehaviorTree></root>')
    proc = phast("check", str(tree), "--scene", "activities/serve.toml", "--json")
    assert proc.returncode == 1
    errors = json.loads(proc.stdout)["errors"]
    assert [e["rule"] for e in errors] == ["scene"]
    assert errors[0]["node"] == "follow" and errors[0]["line"] == 1
    assert "names path 'corridor', which the scene does not have (paths: route)" in \
        errors[0]["message"]
    # Beside the tree, the same scene is found without --scene.
    (tmp_path / "lost.toml").write_text((ROOT / "activities" / "serve.toml").read_text())
    assert phast("check", str(tree)).returncode == 1


@pytest.mark.slow
def test_a_bad_scene_beside_a_tree_is_invalid_input(tmp_path):
    tree = tmp_path / "t.xml"
    tree.write_text((ROOT / "activities" / "serve.xml").read_text())
    (tmp_path / "t.toml").write_text("time_limit_s = 'soon'\n")
    proc = phast("check", str(tree))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "t.toml" in proc.stderr
    proc = phast("run", str(tree))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_eval_compares_a_tree_with_direct_on_an_activity(tmp_path):
    proc = phast("eval", "--trees", "activities/serve.xml", "--baselines", "direct",
                 "--operators", "ideal", "--trials", "2", "--scene", "activities/serve.toml",
                 "--out", str(tmp_path / "ev"), "--no-figures", "--json")
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = {s["controller"]: s for s in json.loads(proc.stdout)}
    assert set(summary) == {"serve", "direct"}
    for s in summary.values():
        assert s["trials"] == 2 and s["collision_rate"] == 0.0
        assert s["median_min_clearance_m"] > 0.0
    header = (tmp_path / "ev" / "trials.csv").read_text().splitlines()[0].split(",")
    assert {"collision", "min_clearance_m", "place_error_m"} <= set(header)
