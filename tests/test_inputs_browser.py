"""Input from a browser page (phast.inputs.browser): one sample per message, through the same
input stage and watchdog as every source."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from phast.baselines.registry import load_controller
from phast.inputs import SourceError
from phast.inputs.browser import LINKS, BrowserInput, BrowserLink, close_link, open_link
from phast.runtime import TrialConfig, run_trial
from phast.runtime.observer import Observer, RunningTrial
from phast.runtime.sources import make_source

POUR = Path(__file__).resolve().parents[1] / "activities" / "pour.xml"


def test_a_message_is_one_sample_stamped_with_the_tick():
    link = BrowserLink("t")
    source = BrowserInput(link)
    source.start()
    assert source.read(0.0) == ()
    link.push([0.5, 0, 0, 0, 0, 0], ["mode"])
    assert source.read(0.01) == ((0.01, (0.5, 0.0, 0.0, 0.0, 0.0, 0.0)),)
    assert source.read(0.02) == ()
    assert link.reading().buttons == {"mode"}


def test_what_is_not_a_number_becomes_nan_and_a_closed_page_sends_nothing():
    link = BrowserLink("t")
    source = BrowserInput(link)
    source.start()
    link.push(["x", None, True, 1e400])
    (_, values), = source.read(0.0)
    assert [math.isnan(v) for v in values[:3]] == [True, True, True] and values[3] == math.inf
    link.push([0.1, 0, 0])
    link.disconnect()
    assert source.read(0.1) == ()


def test_the_spec_names_an_open_link():
    link = open_link("run-1")
    try:
        source = make_source("browser:run-1")
        assert isinstance(source, BrowserInput) and source.link is link
        assert open_link("run-1") is link
    finally:
        close_link("run-1")
    assert "run-1" not in LINKS
    with pytest.raises(SourceError, match="no browser page is connected as 'run-1'"):
        make_source("browser:run-1")


class Pusher(Observer):
    """Plays a page: pushes ``plan(t)`` after every tick (``None``: sends nothing)."""

    def __init__(self, link: BrowserLink, plan) -> None:
        self.link, self.plan = link, plan
        self.held: list[tuple[float, bool]] = []
        self.x: list[float] = []

    def on_start(self, trial: RunningTrial) -> None:
        self.on_tick(trial)

    def on_tick(self, trial: RunningTrial) -> None:
        self.held.append((trial.t, trial.ok))
        self.x.append(trial.world.ee.pose.position[0])
        axes = self.plan(trial.t)
        if axes is not None:
            self.link.push(axes)


def run_with(plan, duration_s: float = 1.5) -> tuple[object, Pusher]:
    link = open_link("trial")
    try:
        pusher = Pusher(link, plan)
        result = run_trial(TrialConfig(load_controller(POUR), operator=BrowserInput(link),
                                       duration_s=duration_s), observers=[pusher])
    finally:
        close_link("trial")
    return result, pusher


def test_pressing_moves_and_a_silent_page_holds_after_the_watchdog():
    # forward for 0.5 s, then the page falls silent: after the scene's 0.25 s the robot holds
    result, pusher = run_with(lambda t: [1.0, 0, 0, 0, 0, 0] if t < 0.5 else None)
    moved = pusher.x[50] - pusher.x[0]
    assert moved > 0.02
    after = [ok for t, ok in pusher.held if t > 0.8]
    assert after and not any(after)
    assert result.stale_ticks > 0


def test_bad_samples_are_rejected_and_the_robot_does_not_move_on_them():
    result, pusher = run_with(lambda t: [math.nan, 0, 0, 0, 0, 0] if t < 1.0 else [2.0, 0, 0])
    assert result.rejected_inputs > 100
    assert max(pusher.x) - min(pusher.x) < 1e-9
