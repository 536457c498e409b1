"""A short pour in the MuJoCo simulation with the ideal operator succeeds (docs/design.md §7)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from phast.baselines import load_controller
from phast.cli import app
from phast.runtime import TrialConfig, run_trial


@pytest.mark.mujoco
def test_mujoco_pour_with_the_ideal_operator_succeeds(pour_path):
    result = run_trial(TrialConfig(load_controller(pour_path), operator="ideal", seed=0,
                                   sim="mujoco"))
    assert result.success, result.reason
    assert result["poured_ml"] >= result["target_ml"]
    assert result["spilled_ml"] <= 0.05 * result["left_bottle_ml"]
    assert result.phase_time_s["none"] == 0.0
    assert result.rejected_commands == 0


@pytest.mark.mujoco
@pytest.mark.slow
def test_phast_run_sim_mujoco_json(pour_path):
    out = CliRunner().invoke(app, ["run", str(pour_path), "--sim", "mujoco", "--operator",
                                   "ideal", "--json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.output)
    assert data["sim"] == "mujoco" and data["success"] is True
    for key in ("time_s", "poured_ml", "spilled_ml", "ticks", "phase_time_s",
                "rejected_inputs", "tick_us"):
        assert key in data
    assert set(data["tick_us"]) >= {"median", "p99"}
