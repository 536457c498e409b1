"""Trial reports: the trace, the figures and the page."""

from __future__ import annotations

import json

import numpy as np
import pytest

from phast.baselines import load_controller
from phast.observers.frames import Frame
from phast.observers.trace import TraceObserver
from phast.report import write_trial_report
from phast.runtime import TrialConfig, run_trial
from phast.scene import load_scene


@pytest.mark.slow
def test_trace_and_report_of_a_kinematic_trial(tmp_path, pour_path):
    trace = TraceObserver()
    result = run_trial(TrialConfig(load_controller(pour_path), operator="ideal", seed=0),
                       observers=[trace])
    tr = trace.trace
    assert result.success
    # One sample before the first tick, then one per tick.
    assert len(tr.t) == result.ticks + 1
    assert set(tr.phase_names) == {"free_motion", "pour", "approach", "tip"}
    assert tr.column("poured_ml")[-1] == pytest.approx(result["poured_ml"], abs=1e-3)
    assert tr.column("distance_m")[0] > 0.6
    assert tr.controlled == "bottle" and len(tr.position) == len(tr.t)
    # The trace sees every phase the metrics counted.
    seen = {tr.phase_label(p) for p in tr.phase[1:]}
    assert seen == {k for k, v in result.phase_time_s.items() if v > 0}
    assert {"distance", "tilt"} <= set(tr.thresholds)
    frame = Frame(1.0, "start", np.zeros((48, 64, 3), dtype=np.uint8))
    page = write_trial_report(tmp_path, result, tr, load_scene(), [frame],
                              tree=load_controller(pour_path).tree,  # type: ignore[attr-defined]
                              extra_figures=[("extra.png", "an extra figure")])
    for name in ("metrics.json", "timeline.png", "liquid.png", "path.png", "frame_0.png",
                 "phase_map.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    text = page.read_text()
    assert "timeline.png" in text and "frame_0.png" in text and "extra.png" in text
    assert "succeeded" in text and "Pouring with" in text and "approach" in text
    assert json.loads((tmp_path / "metrics.json").read_text())["poured_ml"] == result["poured_ml"]


def test_stream_points_follow_the_ballistic_arc(world):
    import itertools
    import math

    from phast import geometry as g
    from phast.sim.liquid import stream_points
    from phast.tasks.pour import PourTask

    liquid = PourTask(load_scene(), world).liquid
    upright = world.pose_of("bottle")
    liquid.step(upright, 0.01)
    assert stream_points(liquid, upright, 0.0) == []  # an upright bottle does not pour
    tipped = g.Pose(upright.position, g.quat_from_axis_angle((1.0, 0.0, 0.0), math.radians(100)))
    liquid.step(tipped, 0.01)
    assert liquid.flow_ml_s > 0
    pts = stream_points(liquid, tipped, 0.0)
    assert len(pts) > 2
    zs = [p[2] for p in pts]
    # Leaves at the lip, below the neck's centre, and falls to the table (it misses the cup).
    neck = world.get("bottle").keypoint_world("neck", tipped)
    assert zs[0] < neck[2] and g.distance(pts[0], neck) < 0.02
    assert not liquid.into_cup and abs(zs[-1]) < 1e-9
    # Horizontal speed is constant along a ballistic arc: equal steps in x-y.
    steps = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(pts)]
    assert max(steps) - min(steps) < 1e-9


@pytest.mark.slow
def test_phast_run_writes_a_report(tmp_path, pour_path):
    from typer.testing import CliRunner

    from phast.cli import app

    out = tmp_path / "rep"
    result = CliRunner().invoke(app, ["run", str(pour_path), "--operator", "joystick",
                                      "--report", str(out)])
    assert result.exit_code == 0, result.output
    assert f"report: {out / 'report.html'}" in result.output
    for name in ("metrics.json", "timeline.png", "liquid.png", "path.png", "phase_map.png"):
        assert (out / name).is_file(), name
    assert "phase_map.png" in (out / "report.html").read_text()


def test_the_start_sample_takes_the_first_ticks_phase(world, pour_path):
    trace = TraceObserver()
    run_trial(TrialConfig(load_controller(pour_path), operator="ideal", duration_s=0.5),
              observers=[trace])
    tr = trace.trace
    assert tr.phase[0] == -1 and tr.phase[1] >= 0
    assert trace.trace.arrays()["phase"][0] == tr.phase[1]


@pytest.mark.slow
def test_a_trial_stopped_on_purpose_is_reported_as_stopped_not_failed(tmp_path):
    from dataclasses import replace as _replace

    from phast.observers.trace import TraceObserver
    from phast.report.page import write_trial_report
    from phast.runtime.trial import TrialConfig, run_trial
    from phast.scene import load_scene

    tracer = TraceObserver()
    scene = load_scene()
    result = run_trial(TrialConfig(load_controller("direct"), scene, "joystick",
                                   duration_s=0.2), observers=[tracer])
    stopped = _replace(result, success=False, reason="stopped by the user after 9.2 s")
    page = write_trial_report(tmp_path, stopped, tracer.trace, scene).read_text()
    title = page[page.index("<h1>"):page.index("</h1>")]
    assert "stopped by the user after 9.2 s" in title and "did not succeed" not in title
    assert "took longer. A tick at 100 Hz has 10,000 µs" in page
