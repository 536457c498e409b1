"""``phast demo``: the main job, end to end, in the MuJoCo simulation (headless)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


@pytest.mark.mujoco
@pytest.mark.slow
def test_demo_pours_and_writes_the_report(tmp_path):
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    out = tmp_path / "demo"
    proc = subprocess.run([sys.executable, "-m", "phast", "demo", "--fast", "--out", str(out)],
                          capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    assert f"report: {out / 'report.html'}" in proc.stdout
    # The live view degrades to plain lines off a terminal.
    assert "phase=free_motion" in proc.stdout and "phase=pour" in proc.stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["sim"] == "mujoco" and metrics["success"] is True
    assert metrics["spilled_ml"] <= 0.05 * (metrics["poured_ml"] + metrics["spilled_ml"])
    for name in ("timeline.png", "liquid.png", "path.png", "phase_map.png", "report.html"):
        assert (out / name).stat().st_size > 1000, name
    frames = sorted(out.glob("frame_*.png"))
    assert len(frames) >= 3
    page = (out / "report.html").read_text()
    assert all(f.name in page for f in frames)


@pytest.mark.slow
def test_demo_with_a_missing_tree_is_a_usage_error(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "phast", "demo", "--tree",
                           str(tmp_path / "nope.xml"), "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "no such file" in proc.stderr and "Traceback" not in proc.stderr
