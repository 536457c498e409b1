"""Whole teleoperation sessions in-process: a scripted virtual gamepad pours, in real time."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from phast.baselines.registry import load_controller
from phast.devices import open_device
from phast.devices.source import DeviceSource
from phast.devices.virtual import VirtualGamepad
from phast.formats.recording import read_recording, recorded_input
from phast.inputs.replay import ReplaySource
from phast.runtime.observer import Observer
from phast.runtime.trial import TrialConfig, run_trial
from phast.scene import load_scene
from phast.teleop import run_teleop
from stick_script import StickScript

POUR = "activities/pour.xml"


@pytest.fixture
def pad():
    with VirtualGamepad() as p:
        yield p


@pytest.mark.slow
def test_a_person_with_a_gamepad_pours_in_the_kinematic_world(pad, tmp_path):
    source = DeviceSource(open_device("gamepad"))
    script = StickScript(pad)
    record = tmp_path / "teleop.mcap"
    try:
        session = run_teleop(load_controller(POUR), source, scene=load_scene(), rate_hz=100.0,
                             duration_s=40.0, record=record, live=False, observers=[script])
    finally:
        source.close()
    r = session.result
    assert r.success, r.reason
    assert r.reason == "target reached"
    assert r.realtime
    assert r.metrics["poured_ml"] >= 150.0
    assert {"free_motion", "approach", "pour"} <= {k for k, v in r.phase_time_s.items() if v > 0}
    assert r.rejected_inputs == 0 and r.held_ticks == 0
    d = session.device
    assert d["samples"] == r.ticks and d["dropouts"] == 0 and d["stuck"] == 0
    # The recording replays through another controller: the same input, another outcome.
    rows = recorded_input(read_recording(record))
    assert len(rows) == r.ticks
    replay = run_trial(TrialConfig(load_controller("direct"), load_scene(),
                                   ReplaySource.from_mcap(record), duration_s=r.time_s))
    # Direct teleoperation does not tip on a push towards the cup: the bottle goes on towards
    # it, and since collisions count (docs/design.md §7) the trial ends when it hits the cup.
    assert replay.rejected_inputs == 0 and not replay.success
    assert replay.ticks == r.ticks or replay.metrics["collision"] == 1
    again = run_trial(TrialConfig(load_controller(POUR), load_scene(),
                                  ReplaySource.from_mcap(record), duration_s=r.time_s + 1.0))
    assert again.success and abs(again.metrics["poured_ml"] - r.metrics["poured_ml"]) < 5.0


class UnplugAt(Observer):
    """Unplugs the virtual pad after tick ``k`` and plugs it back in ``gap`` ticks later; keeps
    whether the robot was held on each tick."""

    def __init__(self, pad: VirtualGamepad, k: int, gap: int) -> None:
        self.pad, self.k, self.gap = pad, k, gap
        self.held: list[bool] = []

    def on_start(self, trial):
        self.pad.set_axis("lefty", -1.0)

    def on_tick(self, trial):
        self.held.append(not trial.ok)
        if trial.k == self.k:
            self.pad.detach()
        if trial.k == self.k + self.gap:
            self.pad.attach()
            self.pad.set_axis("lefty", -1.0)


@pytest.mark.slow
def test_unplugging_holds_within_one_tick_and_resumes(pad):
    source = DeviceSource(open_device("gamepad"))
    unplug = UnplugAt(pad, k=20, gap=15)
    try:
        session = run_teleop(load_controller(POUR), source, scene=load_scene(), duration_s=0.8,
                             live=False, observers=[unplug])
    finally:
        source.close()
    held = unplug.held
    assert not any(held[:21])             # moving up to the tick it was unplugged after
    assert all(held[21:36])               # the very next tick holds, until it is back
    assert not any(held[37:])             # and moves again
    d = session.device
    assert d["dropouts"] == 1 and d["reconnects"] == 1 and d["holds"]["disconnected"] == 15
    assert [text for _, text in session.notices] == [
        "gamepad disconnected: holding until it is back", "gamepad is back"]
    assert session.result.source_holds == 15


@pytest.mark.slow
def test_the_stop_button_and_ctrl_c_end_the_session_with_a_result(pad):
    class PressStart(Observer):
        def on_tick(self, trial):
            if trial.k == 10:
                pad.set_button("start", True)

    source = DeviceSource(open_device("gamepad"))
    try:
        session = run_teleop(load_controller(POUR), source, scene=load_scene(), duration_s=5.0,
                             live=False, observers=[PressStart()])
    finally:
        source.close()
    assert session.result.reason == "stopped with the gamepad stop button"
    assert session.result.ticks == 11  # pressed after tick 10; the read of tick 11 stops
    pad.set_button("start", False)

    class CtrlC(Observer):
        def on_tick(self, trial):
            if trial.k == 5:
                os.kill(os.getpid(), signal.SIGINT)

    assert threading.current_thread() is threading.main_thread()
    source = DeviceSource(open_device("gamepad"))
    try:
        session = run_teleop(load_controller(POUR), source, scene=load_scene(), duration_s=5.0,
                             live=False, observers=[CtrlC()])
    finally:
        source.close()
    assert session.result.reason == "stopped with Ctrl-C"
    assert session.result.ticks < 20
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.slow
def test_direct_teleoperation_switches_modes_with_the_mode_button(pad):
    class Jaco(Observer):
        """Translate, press mode, rotate."""

        def on_tick(self, trial):
            k = trial.k
            pad.set_axis("lefty", -1.0 if k < 10 or k >= 30 else 0.0)
            pad.set_button("a", 15 <= k < 20)

    source = DeviceSource(open_device("gamepad"))
    try:
        session = run_teleop(load_controller("direct"), source, scene=load_scene(),
                             duration_s=0.6, live=False, observers=[Jaco()])
    finally:
        source.close()
    r = session.result
    assert r.mode_switches == 1
    d = session.device
    assert d["mode_switches"] == 1
    assert d["mode_switch_s"] == pytest.approx(0.15, abs=0.011)  # pressed at 0.16 s, moving at 0.31 s
    assert 0.0 < d["mode_switch_share"] < 1.0
