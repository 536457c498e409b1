"""The studio's HTTP API without a browser (phast.studio.app, docs/design.md §13): the same
palette and checks as the command line, the workspace's trees, templates, scenes, phase maps,
and runs streamed over the websocket through the runtime's stages."""

from __future__ import annotations

import json
import math
import re
import shutil
import time
from pathlib import Path

import pytest
from starlette.testclient import TestClient
from typer.testing import CliRunner

from phast.cli import app as cli
from phast.studio.app import StudioSettings, create_app
from phast.studio.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1]
TOKEN = "t"
H = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    ws = tmp_path / "ws"
    (ws / "trees").mkdir(parents=True)
    for name in ("pour.xml", "pour_paper.xml"):
        shutil.copy(ROOT / "activities" / name, ws / "trees" / name)
    shutil.copy(ROOT / "src" / "phast" / "data" / "default_scene.toml", ws / "kitchen.toml")
    (ws / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    return ws


@pytest.fixture
def client(workspace: Path, tmp_path: Path):
    app = create_app(StudioSettings(Workspace(workspace), TOKEN, 80, None, tmp_path / "reports"))
    with TestClient(app) as c:
        c.headers.update(H)
        yield c


def cli_json(*args: str):
    return json.loads(CliRunner().invoke(cli, list(args)).stdout)


def test_the_palette_is_phast_palette_json(client):
    assert client.get("/api/palette").json() == cli_json("palette", "--json")


def test_a_check_is_one_entry_of_phast_check_json(client, workspace: Path):
    path = workspace / "trees" / "pour_paper.xml"
    got = client.post("/api/check", json={"xml": path.read_text(), "file": str(path)}).json()
    assert got == cli_json("check", str(path), "--json")
    assert [w["rule"] for w in got["warnings"]] == ["coverage-gap", "out-of-reach"]
    scene = str(workspace / "kitchen.toml")
    with_scene = client.post("/api/check", json={"xml": path.read_text(), "file": str(path),
                                                 "scene": "kitchen.toml"}).json()
    assert with_scene["valid"] and with_scene["coverage"] == cli_json(
        "check", str(path), "--json", "--scene", scene)["coverage"]


def test_a_check_with_a_scene_finds_unknown_names(client):
    xml = (ROOT / "activities" / "pour.xml").read_text().replace('b="cup"', 'b="mug"')
    got = client.post("/api/check", json={"xml": xml, "scene": "default"}).json()
    assert not got["valid"] and any("mug" in e["message"] for e in got["errors"])
    assert client.post("/api/check", json={"xml": xml, "scene": "../x.toml"}).status_code == 400


def test_the_workspace_s_trees_are_listed_read_and_saved(client, workspace: Path):
    assert client.get("/api/trees").json() == [{"path": "trees/pour.xml"},
                                               {"path": "trees/pour_paper.xml"}]
    got = client.get("/api/trees/trees/pour_paper.xml").json()
    assert got["path"] == "trees/pour_paper.xml" and got["xml"].startswith("<?xml")
    assert got["check"]["file"] == "trees/pour_paper.xml" and got["check"]["valid"]
    assert got["check"]["warnings"][0]["rule"] == "coverage-gap"
    assert client.get("/api/trees/trees/nope.xml").status_code == 404
    xml = (ROOT / "activities" / "pour.xml").read_text()
    saved = client.put("/api/trees/mine/new.xml", json={"xml": xml}, params={"scene": "default"})
    assert saved.status_code == 200 and saved.json()["valid"]
    assert saved.json()["file"] == "mine/new.xml"
    assert (workspace / "mine" / "new.xml").read_text() == xml
    broken = client.put("/api/trees/mine/new.xml", json={"xml": "<root>"}).json()
    assert not broken["valid"] and (workspace / "mine" / "new.xml").read_text() == "<root>"


def test_scenes_templates_and_options(client):
    scenes = client.get("/api/scenes").json()
    assert [s["path"] for s in scenes] == ["default", "kitchen.toml"]
    objects = {o["name"]: o["keypoints"] for o in scenes[0]["objects"]}
    assert set(objects) == {"ee", "cup", "bottle"} and "neck" in objects["bottle"]
    templates = client.get("/api/templates").json()
    assert [t["key"] for t in templates] == ["empty", "free", "approach"]
    for t in templates[1:]:
        assert client.post("/api/check", json={"xml": t["xml"], "scene": "default"}).json()["valid"]
    options = client.get("/api/options").json()
    assert options["sims"] == ["kinematic", "mujoco"] and "joystick" in [
        o["name"] for o in options["operators"]]
    assert options["browser"] == "browser" and options["three"]


def test_the_phase_map_is_drawn_for_a_valid_tree_only(client):
    xml = (ROOT / "activities" / "pour.xml").read_text()
    res = client.post("/api/map", json={"xml": xml})
    assert res.status_code == 200 and res.headers["content-type"] == "image/svg+xml"
    assert b"<svg" in res.content[:400]
    bad = client.post("/api/map", json={"xml": "<root/>"})
    assert bad.status_code == 422 and not bad.json()["check"]["valid"]


@pytest.mark.parametrize("body, words", [
    ({"tree": "trees/nope.xml"}, "no such tree"),
    ({"tree": "../x.xml"}, "leaves the workspace"),
    ({"tree": "trees/pour.xml", "sim": "unity"}, "unknown simulation"),
    ({"tree": "trees/pour.xml", "operator": "robot"}, "unknown operator"),
    ({"tree": "trees/pour.xml", "rate": 0}, "tick rate"),
    ({"tree": "trees/pour.xml", "duration": math.inf}, "duration"),
    ({"tree": "trees/pour.xml", "scene": "pyproject.toml"}, "pyproject.toml"),
    ({"tree": "x.xml", "xml": "<root/>"}, "error"),
])
def test_a_run_that_cannot_be_made_is_400_with_the_reason(client, body, words):
    res = client.post("/api/runs", content=json.dumps(body).replace("Infinity", "1e999"),
                      headers={"content-type": "application/json"})
    assert res.status_code in (400, 422) and words in res.text


def messages(ws, until: str = "report", limit: int = 20000) -> list[dict]:
    out = []
    for _ in range(limit):
        m = json.loads(ws.receive_text())
        out.append(m)
        if m["type"] in (until, "error"):
            break
    return out


@pytest.mark.slow
def test_a_run_streams_its_trial_and_ends_with_the_report(client):
    run_id = client.post("/api/runs", json={"tree": "trees/pour.xml", "operator": "ideal",
                                            "duration": 1.5}).json()["id"]
    with client.websocket_connect(f"/api/runs/{run_id}") as ws:
        got = messages(ws)
    kinds = [m["type"] for m in got]
    assert kinds[-1] == "report" and "end" in kinds and "error" not in kinds
    start = next(m for m in got if m["type"] == "start")
    assert start["phases"] == ["free_motion", "pour", "approach", "tip"]
    assert start["nodes"][0]["kind"] == "root" and start["nodes"][2]["id"] == "Distance"
    assert start["thresholds"]["distance"] == [[0.3, "far_from_cup"], [0.15, "not_close"]]
    assert {p["feature"] for p in start["panels"]} >= {"distance", "tilt"}
    assert sorted(o["name"] for o in start["scene"]["objects"]) == ["bottle", "cup"]
    frames = [m for m in got if m["type"] == "frame"]
    assert len(frames) >= 1.5 * 20  # ≥ 20 frames per second of trial time
    last = frames[-1]
    assert last["t"] == pytest.approx(1.5) and last["phase"] == "free_motion"
    assert len(last["status"]) == len(start["nodes"]) and set(last["poses"]) == {"ee", "cup",
                                                                                 "bottle"}
    assert len(last["sample"]) == len(start["series"]) and len(last["u"]) == 3
    assert start["task_channel"] == "/liquid" and "poured_ml" in last["task"]
    moved = [f["poses"]["bottle"][0] for f in frames]
    assert moved[-1] != moved[0]
    end = next(m for m in got if m["type"] == "end")
    assert end["result"]["time_s"] == pytest.approx(1.5) and end["reason"] == "duration over"
    report = got[-1]["url"]
    page = client.get(report)
    assert page.status_code == 200 and "What the tree did" in page.text
    assert client.get(report.replace("report.html", "..%2fx")).status_code == 404
    state = client.get(f"/api/runs/{run_id}").json()
    assert state["state"] == "done" and state["result"]["ticks"] == 150


def _browser_run(client, duration: float = 8.0) -> str:
    return client.post("/api/runs", json={"tree": "trees/pour.xml", "operator": "browser",
                                          "duration": duration}).json()["id"]


def _frames_until(ws, pred) -> dict:
    while True:
        m = json.loads(ws.receive_text())
        if m["type"] == "frame" and pred(m):
            return m
        assert m["type"] not in ("end", "error"), m


@pytest.mark.slow
def test_the_page_s_input_moves_the_bottle_and_stop_ends_the_run(client):
    run_id = _browser_run(client)
    with client.websocket_connect(f"/api/runs/{run_id}") as ws:
        first = _frames_until(ws, lambda f: True)
        x0 = first["poses"]["bottle"][0]
        for _ in range(40):
            ws.send_text(json.dumps({"type": "input", "axes": [1, 0, 0, 0, 0, 0], "buttons": []}))
            _frames_until(ws, lambda f: True)
        moved = _frames_until(ws, lambda f: f["poses"]["bottle"][0] > x0 + 0.02)
        assert moved["ok"] and moved["u"][0] > 0.9
        ws.send_text(json.dumps({"type": "input", "axes": "fast"}))
        reply = json.loads(ws.receive_text())
        while reply["type"] != "error":
            reply = json.loads(ws.receive_text())
        assert "axes" in reply["message"]
        ws.send_text(json.dumps({"type": "stop"}))
        got = messages(ws, until="end")
    end = got[-1]
    assert end["type"] == "end" and end["stopped"] is True
    assert re.fullmatch(r"stopped by the user after \d+\.\d s", end["reason"])
    assert "failed" not in end["reason"] and end["result"]["reason"] == end["reason"]
    assert 0 < end["result"]["time_s"] < 8.0


@pytest.mark.slow
def test_without_input_the_watchdog_holds_and_bad_values_are_rejected(client):
    run_id = _browser_run(client, duration=3.0)
    with client.websocket_connect(f"/api/runs/{run_id}") as ws:
        ws.send_text(json.dumps({"type": "input", "axes": [1e999, 0, 0], "buttons": []}))
        held = _frames_until(ws, lambda f: f["t"] > 0.5)
        assert not held["ok"]
        x = held["poses"]["bottle"][0]
        later = _frames_until(ws, lambda f: f["t"] > 1.0)
        assert later["poses"]["bottle"][0] == x and not later["ok"]
        ws.send_text(json.dumps({"type": "stop"}))
        end = messages(ws, until="end")[-1]
    assert end["result"]["rejected_inputs"] >= 1 and end["result"]["held_ticks"] > 50


@pytest.mark.slow
def test_a_paused_run_stands_still_and_goes_on_when_resumed(client):
    run_id = client.post("/api/runs", json={"tree": "trees/pour.xml", "operator": "ideal",
                                            "duration": 20}).json()["id"]
    with client.websocket_connect(f"/api/runs/{run_id}") as ws:
        _frames_until(ws, lambda f: f["t"] > 0.3)
        ws.send_text(json.dumps({"type": "pause"}))
        while json.loads(ws.receive_text()).get("state") != "paused":
            pass
        time.sleep(0.2)  # the tick under way when the pause came ends
        state = client.get(f"/api/runs/{run_id}").json()
        assert state["state"] == "paused"
        paused_at = state["t"]
        time.sleep(0.6)
        assert client.get(f"/api/runs/{run_id}").json()["t"] == paused_at
        ws.send_text(json.dumps({"type": "resume"}))
        later = _frames_until(ws, lambda f: f["t"] > paused_at)
        assert later["t"] > paused_at
        ws.send_text(json.dumps({"type": "stop"}))
        messages(ws, until="end")


@pytest.mark.slow
def test_the_editor_s_unsaved_tree_runs_from_its_xml(client):
    xml = (ROOT / "activities" / "pour.xml").read_text().replace('name="free_motion"',
                                                               'name="roam"')
    run_id = client.post("/api/runs", json={"tree": "draft.xml", "xml": xml, "operator": "ideal",
                                            "duration": 0.3}).json()["id"]
    with client.websocket_connect(f"/api/runs/{run_id}") as ws:
        got = messages(ws, until="end")
    assert next(m for m in got if m["type"] == "start")["phases"][0] == "roam"
    assert got[-1]["result"]["controller"] == "draft"


@pytest.mark.slow
def test_input_to_a_simulated_operator_s_run_is_refused(client):
    run_id = client.post("/api/runs", json={"tree": "trees/pour.xml", "operator": "ideal",
                                            "duration": 5}).json()["id"]
    with client.websocket_connect(f"/api/runs/{run_id}") as ws:
        ws.send_text(json.dumps({"type": "input", "axes": [1, 0, 0]}))
        ws.send_text("not json")
        ws.send_text(json.dumps({"type": "dance"}))
        errors = []
        while len(errors) < 3:
            m = json.loads(ws.receive_text())
            if m["type"] == "error":
                errors.append(m["message"])
        ws.send_text(json.dumps({"type": "stop"}))
    assert "operator is ideal" in errors[0] and errors[1] == "not JSON"
    assert "unknown message type" in errors[2]


def test_runs_nobody_watches_do_not_keep_others_from_starting(client, monkeypatch):
    from phast.studio import runs

    body = {"tree": "trees/pour.xml", "operator": "ideal", "duration": 1}
    first = [client.post("/api/runs", json=body) for _ in range(runs.MAX_ACTIVE_RUNS)]
    assert all(r.status_code == 200 for r in first)
    refused = client.post("/api/runs", json=body)
    assert refused.status_code == 400 and "stop one first" in refused.json()["detail"]
    monkeypatch.setattr(runs, "UNWATCHED_S", 0.0)
    assert client.post("/api/runs", json=body).status_code == 200
    assert client.get(f"/api/runs/{first[0].json()['id']}").json()["state"] == "done"
