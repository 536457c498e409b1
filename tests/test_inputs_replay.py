"""Replaying a recording's input (``--input replay:FILE.mcap``): the same samples, at the same
times, with their bad values and holds, through any controller."""

from __future__ import annotations

import math

import pytest

from phast.baselines.registry import load_controller
from phast.inputs.base import HOLD
from phast.inputs.replay import ReplayError, ReplaySource
from phast.observers.recorder import Recorder
from phast.runtime.observer import Observer
from phast.runtime.sources import make_source
from phast.runtime.trial import TrialConfig, run_trial

POUR = "activities/pour.xml"


class Inputs(Observer):
    def __init__(self) -> None:
        self.samples: list[tuple[float, tuple]] = []
        self.ok: list[bool] = []

    def on_tick(self, trial) -> None:
        self.samples.extend((t, tuple(v)) for t, v in trial.samples)
        self.ok.append(trial.ok)


def test_a_recorded_operator_replays_sample_for_sample(tmp_path):
    path = tmp_path / "run.mcap"
    seen = Inputs()
    first = run_trial(TrialConfig(load_controller(POUR), operator="joystick", seed=4,
                                  duration_s=3.0), observers=[Recorder(path), seen])
    again = Inputs()
    replay = run_trial(TrialConfig(load_controller(POUR), operator=make_source(f"replay:{path}"),
                                   duration_s=3.0), observers=[again])
    assert again.samples == seen.samples
    assert again.ok == seen.ok
    assert replay.path_m == pytest.approx(first.path_m)
    assert replay.phase_time_s == first.phase_time_s


def test_bad_samples_and_holds_replay_as_they_were(tmp_path):
    rows = [(0.0, (0.3, 0.0, 0.0)), (0.05, (math.nan, 0.0, 0.0)), (0.1, (0.3, 0.0, 0.0)),
            (0.15, HOLD), (0.2, (0.3, 0.0, 0.0))]
    path = tmp_path / "bad.mcap"
    first = run_trial(TrialConfig(load_controller(POUR), operator=ReplaySource(rows),
                                  duration_s=0.3), observers=[Recorder(path)])
    source = ReplaySource.from_mcap(path)
    assert [t for t, _ in source.rows] == [0.0, 0.05, 0.1, 0.15, 0.2]
    assert math.isnan(source.rows[1][1][0]) and source.rows[3][1] == ()
    replay = run_trial(TrialConfig(load_controller("direct"), operator=source, duration_s=0.3))
    assert (replay.rejected_inputs, replay.source_holds) == (1, 1)
    assert (first.rejected_inputs, first.source_holds) == (1, 1)
    assert replay.held_ticks == first.held_ticks


def test_a_file_that_is_no_recording(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(ReplayError, match="not an MCAP file"):
        ReplaySource.from_mcap(junk)
