"""``phast run`` and ``phast replay`` (docs/design.md §6): metrics, baselines, user errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from phast.cli import app

ROOT = Path(__file__).resolve().parents[1]
POUR = str(ROOT / "activities" / "pour.xml")
PAPER = str(ROOT / "activities" / "pour_paper.xml")
runner = CliRunner()
CONTRACT = {"success", "time_s", "poured_ml", "spilled_ml", "ticks", "phase_time_s",
            "rejected_inputs", "tick_us"}


def run(*args: str):
    return runner.invoke(app, list(args))


def test_run_json_has_the_contract_fields_and_pours():
    res = run("run", POUR, "--operator", "ideal", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert set(data) >= CONTRACT
    assert data["success"] is True
    assert set(data["tick_us"]) >= {"median", "p99"}
    assert "none" in data["phase_time_s"]
    assert data["phase_time_s"]["none"] == 0.0


def test_run_text_summary():
    res = run("run", PAPER, "--operator", "joystick", "--seed", "3", "--duration", "5")
    assert res.exit_code == 0
    assert "pour_paper with joystick (seed 3" in res.stdout
    assert "failure" in res.stdout


def test_run_direct_baseline():
    res = run("run", "direct", "--operator", "ideal", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["controller"] == "direct" and data["mode_switches"] >= 1


def test_run_with_a_scene_and_rate(tmp_path):
    scene = (ROOT / "src" / "phast" / "data" / "default_scene.toml").read_text()
    path = tmp_path / "scene.toml"
    path.write_text(scene.replace("target_ml = 150.0", "target_ml = 50.0"))
    res = run("run", POUR, "--scene", str(path), "--rate", "200", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["success"] and data["target_ml"] == 50.0 and data["rate_hz"] == 200.0


def test_replay_csv_with_bad_samples(tmp_path):
    rows = ["t,ux,uy,uz"]
    for k in range(300):
        t = k * 0.01
        if 1.0 <= t < 2.0:
            continue
        u = "0.37,-0.92,-0.12"
        if k == 10:
            u = "nan,0,0"
        elif k == 20:
            u = "inf,0,0"
        elif k == 30:
            u = "1e300,0,0"
        rows.append(f"{t:.2f},{u}")
    csv = tmp_path / "input.csv"
    csv.write_text("\n".join(rows) + "\n")
    res = run("run", POUR, "--input", f"replay:{csv}", "--duration", "3", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["rejected_inputs"] == 3
    assert data["stale_ticks"] > 0
    assert data["operator"] == f"replay:{csv}"


@pytest.mark.slow
def test_record_and_replay(tmp_path):
    rec = tmp_path / "trial.mcap"
    res = run("run", POUR, "--operator", "tremor", "--record", str(rec), "--json")
    assert res.exit_code == 0, res.output
    result = json.loads(res.stdout)
    res = run("replay", str(rec), "--json")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["ticks"] == result["ticks"]
    assert summary["end"]["success"] == result["success"]
    res = run("replay", str(rec))
    assert res.exit_code == 0 and "phases:" in res.stdout


@pytest.mark.parametrize(("args", "code", "message"), [
    (("run", "missing.xml"), 2, "no such tree file"),
    (("run", POUR, "--operator", "telepathy"), 2, "unknown preset"),
    (("run", POUR, "--sim", "gazebo"), 2, "unknown simulation"),
    (("run", POUR, "--rate", "0"), 2, "--rate"),
    (("run", POUR, "--rate", "nan"), 2, "--rate"),
    (("run", POUR, "--duration", "-1"), 2, "--duration"),
    (("run", POUR, "--input", "telepathy"), 2, "replay:FILE.csv"),
    (("run", POUR, "--input", "replay"), 2, "replay:FILE.csv"),
    (("run", POUR, "--input", "keyboard"), 2, "the keyboard needs a terminal"),
    (("run", POUR, "--input", "replay:missing.csv"), 2, "no such file"),
    (("run", POUR, "--scene", "missing.toml"), 2, "no such scene file"),
    (("run", POUR, "--record", "/no/such/dir/x.mcap"), 2, "does not exist"),
    (("replay", "missing.mcap"), 2, "no such file"),
])
def test_usage_errors_exit_2_without_a_traceback(args, code, message):
    res = run(*args)
    assert res.exit_code == code, res.output
    assert message in res.stderr
    assert "Traceback" not in res.output


def test_invalid_files_exit_1(tmp_path):
    bad_tree = tmp_path / "bad.xml"
    bad_tree.write_text('<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence/>'
                        "</BehaviorTree></root>")
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("t,ux,uy,uz\n0.0,0,0,0\nlater,0,0,0\n")
    bad_order = tmp_path / "order.csv"
    bad_order.write_text("t,ux,uy,uz\n1.0,0,0,0\n0.5,0,0,0\n")
    bad_header = tmp_path / "header.csv"
    bad_header.write_text("time,x,y,z\n0.0,0,0,0\n")
    bad_scene = tmp_path / "scene.toml"
    bad_scene.write_text("name = 3\n")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not mcap")
    cases = [
        (("run", str(bad_tree)), ""),
        (("run", POUR, "--input", f"replay:{bad_csv}"), "bad.csv:3"),
        (("run", POUR, "--input", f"replay:{bad_order}"), "time order"),
        (("run", POUR, "--input", f"replay:{bad_header}"), "header"),
        (("run", POUR, "--scene", str(bad_scene)), "scene.toml"),
        (("replay", str(junk)), "not an MCAP"),
    ]
    for args, message in cases:
        res = run(*args)
        assert res.exit_code == 1, (args, res.output)
        assert message in res.stderr
        assert "Traceback" not in res.output


def test_help_lists_what_the_registries_hold():
    from phast.baselines import BASELINES
    from phast.inputs import PRESETS, SOURCES
    from phast.robots import ROBOTS, simulation_names

    res = runner.invoke(app, ["run", "--help"], env={"COLUMNS": "300"})
    assert res.exit_code == 0
    text = " ".join(res.stdout.split())
    for names in (BASELINES, ROBOTS, PRESETS, SOURCES):
        assert names.listing() in text, names
    res = runner.invoke(app, ["eval", "--help"], env={"COLUMNS": "300"})
    text = " ".join(res.stdout.split())
    assert BASELINES.listing() in text and ", ".join(simulation_names()) in text  # the study simulates
    assert "ros2" not in simulation_names() and "ros2" in ROBOTS
    assert " ".join(PRESETS.names()) in text
    res = runner.invoke(app, ["demo", "--help"], env={"COLUMNS": "300"})
    text = " ".join(res.stdout.split())
    assert f"simulation: {', '.join(simulation_names())}" in text  # the demo simulates too
    res = runner.invoke(app, ["demo", "--sim", "ros2", "--out", "unused-demo-out"])
    assert res.exit_code == 2 and "not a simulation" in res.stderr


def test_errors_have_one_style():
    for args in (["run", "nope.xml"], ["run", POUR, "--rate", "many"], ["check", "--frobnicate"],
                 ["eval", "--trials", "0"]):
        res = run(*args)
        assert res.exit_code == 2, args
        first = res.stderr.splitlines()[0]
        assert first.startswith(f"phast {args[0]}: error: "), first
