"""Trials in the closed loop: outcomes, metrics, faults, registered robots
(phast.runtime.trial, phast.runtime.loop)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from phast.baselines.direct import DirectController
from phast.baselines.registry import load_controller
from phast.geometry import Pose
from phast.inputs.base import InputError
from phast.inputs.replay import ReplaySource
from phast.robots import ROBOTS, RobotFault, RobotUnavailable, make_robot
from phast.runtime import TrialConfig, TrialError, run_trial
from phast.runtime.observer import Observer
from phast.scene import load_scene
from phast.sim.kinematic import KinematicRobot

ROOT = Path(__file__).resolve().parents[1]
POUR = ROOT / "activities" / "pour.xml"
PAPER = ROOT / "activities" / "pour_paper.xml"
JSON_KEYS = {"success", "time_s", "poured_ml", "spilled_ml", "ticks", "phase_time_s",
             "rejected_inputs", "tick_us"}


def test_pour_succeeds_with_the_ideal_operator():
    r = run_trial(TrialConfig(load_controller(POUR), operator="ideal"))
    assert r.success and r.reason == "target reached"
    assert r["poured_ml"] >= r["target_ml"]
    assert r["spilled_ml"] <= 0.05 * r["left_bottle_ml"]
    assert set(r.to_json()) >= JSON_KEYS
    assert set(r.phase_time_s) == {"free_motion", "approach", "tip", "pour", "none"}
    assert sum(r.phase_time_s.values()) == pytest.approx(r.time_s)
    assert r.no_phase_s == 0.0 and r.mode_switches == 0
    assert r["min_rim_clearance_m"] is not None and r["min_rim_clearance_m"] > 0.0


@pytest.mark.parametrize("operator", ["joystick", "tremor"])
def test_pour_succeeds_with_noisy_operators(operator):
    results = [run_trial(TrialConfig(load_controller(POUR), operator=operator, seed=s))
               for s in range(3)]
    assert all(r.success for r in results)


def test_pour_paper_tilts_far_from_the_cup_and_gets_stuck():
    # The paper's tree: far and upright, rotate_neck is active, so pushing towards the cup
    # tips the bottle; past 30° far away, no phase is active and the robot holds.
    r = run_trial(TrialConfig(load_controller(PAPER), operator="ideal"))
    assert not r.success and r.reason == "time limit"
    assert r["max_tilt_far_deg"] > 30.0
    assert r["distance_at_max_tilt_m"] > 0.5
    assert r.no_phase_s > 0.9 * r.time_s
    assert r.phase_time_s["translate"] == 0.0


def test_direct_baseline_pours_with_mode_switches():
    r = run_trial(TrialConfig(DirectController(), operator="ideal"))
    assert r.success
    assert r.mode_switches >= 1
    assert set(r.phase_time_s) == {"direct", "none"}


def test_same_seed_same_trial():
    a = run_trial(TrialConfig(load_controller(POUR), operator="bci", seed=11))
    b = run_trial(TrialConfig(load_controller(POUR), operator="bci", seed=11))
    ja, jb = a.to_json(), b.to_json()
    for noisy in ("tick_us", "wall_s"):
        ja.pop(noisy)
        jb.pop(noisy)
    assert ja == jb


@pytest.mark.parametrize("rate", [50.0, 500.0])
def test_other_rates_pour_too(rate):
    r = run_trial(TrialConfig(load_controller(POUR), operator="ideal", rate_hz=rate))
    assert r.success
    assert r.ticks == round(r.time_s * rate)


def test_replay_with_bad_samples_and_a_gap_holds_and_never_commands_garbage():
    rows = []
    for k in range(600):
        t = k * 0.01
        if 2.0 <= t < 4.0:
            continue  # a 2-second gap
        u = (0.37, -0.92, -0.12)
        if k == 50:
            u = (math.nan, 0.0, 0.0)
        elif k == 60:
            u = (math.inf, 0.0, 0.0)
        elif k == 70:
            u = (1e300, -1e300, 0.0)
        elif k == 80:
            u = (0.1, 0.2)
        rows.append((t, u))
    poses: list[tuple[float, Pose, bool]] = []

    class Watch(Observer):
        def on_tick(self, trial):
            assert all(math.isfinite(v) for v in (*trial.command.position, *trial.command.quat))
            poses.append((trial.t, trial.world.ee_pose, trial.ok))

    r = run_trial(TrialConfig(load_controller(POUR), operator=ReplaySource(rows),
                              duration_s=6.0), observers=[Watch()])
    assert r.rejected_inputs == 4
    assert r.stale_ticks == round((2.0 - 0.25) / 0.01)
    # During the gap, once the watchdog fires, the arm comes to rest and stays there.
    held = [p for t, p, ok in poses if 2.5 <= t <= 3.99]
    assert all(math.dist(p.position, held[0].position) < 1e-9 for p in held)
    assert all(not ok for t, _, ok in poses if 2.26 <= t <= 3.99)


class FaultyRobot(KinematicRobot):
    def __init__(self, after: int) -> None:
        super().__init__()
        self.after = after

    def step(self, dt: float) -> None:
        self.after -= 1
        if self.after < 0:
            raise RobotFault("joint 3 over temperature")
        super().step(dt)


def test_a_robot_fault_ends_the_trial_cleanly():
    r = run_trial(TrialConfig(load_controller(POUR), robot=FaultyRobot(after=20)))
    assert not r.success
    assert r.reason == "robot fault: joint 3 over temperature"
    assert r.ticks == 20


class UnreachableStart(KinematicRobot):
    def connect(self, world) -> None:
        raise RobotFault("the start pose is out of reach")


def test_a_fault_before_the_first_tick_ends_the_trial_cleanly():
    r = run_trial(TrialConfig(load_controller(POUR), robot=UnreachableStart()))
    assert r.reason == "robot fault: the start pose is out of reach"
    assert r.ticks == 0 and not r.success


class BrokenDevice:
    name = "broken"
    mode_switches = 0

    def start(self, view, seed): self.k = 0

    def read(self, t):
        self.k += 1
        if self.k > 5:
            raise InputError("USB device unplugged")
        return [(t, (0.0, 0.0, 0.0))]


def test_a_failing_device_ends_the_trial_cleanly():
    r = run_trial(TrialConfig(load_controller(POUR), operator=BrokenDevice()))
    assert r.reason == "input device failed: USB device unplugged" and r.ticks == 5


def test_a_raising_controller_ends_the_trial_cleanly():
    class Raising:
        name = "raising"
        interface = "assisted"

        def bind(self, world):
            policy = load_controller(POUR).bind(world)

            class P:
                phase_names = policy.phase_names
                nodes = policy.nodes
                tree = None

                def tick(self, u, dt):
                    raise ZeroDivisionError("user SCAN divided by zero")

            return P()

    r = run_trial(TrialConfig(Raising(), operator="ideal"))
    assert r.reason == "controller error: ZeroDivisionError: user SCAN divided by zero"


def test_unknown_simulation_is_reported():
    with pytest.raises(RobotUnavailable, match="unknown robot"):
        make_robot("gazebo", load_scene())
    assert {"kinematic", "mujoco", "ros2"} <= set(ROBOTS)


@pytest.mark.parametrize(("rate", "duration"), [(0.0, None), (math.nan, None), (20000.0, None),
                                                (100.0, 0.0), (100.0, -1.0), (100.0, 3601.0),
                                                (100.0, math.inf)])
def test_rates_and_durations_out_of_range_are_refused(rate, duration):
    with pytest.raises(TrialError):
        run_trial(TrialConfig(load_controller(POUR), rate_hz=rate, duration_s=duration))


def test_duration_shorter_than_the_time_limit():
    r = run_trial(TrialConfig(load_controller(PAPER), operator="ideal", duration_s=1.0))
    assert r.reason == "duration over" and r.ticks == 100 and r.time_s == pytest.approx(1.0)


def test_realtime_trial_reports_its_timing():
    r = run_trial(TrialConfig(load_controller(PAPER), operator="ideal", duration_s=0.1,
                              realtime=True))
    assert r.realtime and r.ticks == 10
    assert set(r.lateness_us) == {"median", "p99", "max"}


def test_observers_are_closed_when_a_trial_cannot_start():
    import dataclasses

    from phast.tasks import TaskError

    closed = []

    class Closing(Observer):
        def close(self) -> None:
            closed.append(True)

    scene = dataclasses.replace(load_scene(), task="juggle")
    with pytest.raises(TaskError, match="unknown task"):
        run_trial(TrialConfig(load_controller(POUR), scene), observers=[Closing()])
    assert closed == [True]


def test_a_registered_robot_is_found_by_name_and_held_at_the_end():
    from phast.scene import RobotLimits

    made: list[KinematicRobot] = []

    class Slow(KinematicRobot):
        held = False

        def hold(self) -> None:
            self.held = True
            super().hold()

    def slow(scene):
        made.append(Slow(RobotLimits(max_speed_m_s=0.02)))
        return made[-1]

    ROBOTS.add("slow", slow)
    try:
        r = run_trial(TrialConfig(load_controller(POUR), sim="slow", duration_s=2.0))
        fast = run_trial(TrialConfig(load_controller(POUR), duration_s=2.0))
    finally:
        ROBOTS.remove("slow")
    assert r.sim == "slow" and made and made[0].held
    assert r.path_m < fast.path_m
