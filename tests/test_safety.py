"""The safety stage bounds every command, whatever the input or a SCAN produced."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from phast.controller import TreeController
from phast.geometry import Pose, quat_angle
from phast.inputs.replay import ReplaySource
from phast.palette.base import Scan, ScanFn
from phast.palette.ports import Port
from phast.runtime import TrialConfig, run_trial
from phast.runtime.observer import Observer
from phast.runtime.safety import SafetyStage
from phast.scene import SafetyLimits, load_scene
from phast.tree import Phase, PhastTree
from phast.world import World

LIMITS = SafetyLimits(max_speed_m_s=0.25, max_rate_deg_s=90.0,
                      workspace_min_m=(-0.2, -0.8, 0.12), workspace_max_m=(1.0, 0.8, 0.9))
DT = 0.01
TOL = 1e-9

wild = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-10.0, max_value=10.0),
    st.sampled_from([0.0, 1e-300, -1e-300, 1e300, -1e300, math.nan, math.inf, -math.inf]),
)
wild_pose = st.builds(lambda p, q: Pose(tuple(p), tuple(q)),
                      st.lists(wild, min_size=3, max_size=3), st.lists(wild, min_size=4, max_size=4))


@st.composite
def inside_pose(draw: st.DrawFn) -> Pose:
    lo, hi = LIMITS.workspace_min_m, LIMITS.workspace_max_m
    p = tuple(draw(st.floats(min_value=lo[i], max_value=hi[i])) for i in range(3))
    q = [draw(st.floats(min_value=-1.0, max_value=1.0)) for _ in range(4)]
    n = math.sqrt(sum(c * c for c in q))
    if n < 1e-3:
        q, n = [1.0, 0.0, 0.0, 0.0], 1.0
    return Pose(p, tuple(c / n for c in q))


def assert_bounded(cmd: Pose, current: Pose, stage: SafetyStage) -> None:
    values = (*cmd.position, *cmd.quat)
    assert all(math.isfinite(v) for v in values), cmd
    assert math.isclose(sum(c * c for c in cmd.quat), 1.0, abs_tol=1e-9)
    lo, hi = stage.lo, stage.hi
    assert all(lo[i] - TOL <= cmd.position[i] <= hi[i] + TOL for i in range(3)), cmd
    assert math.dist(cmd.position, current.position) <= stage.max_step_m + TOL
    assert quat_angle(cmd.quat, current.quat) <= stage.max_angle_rad + 1e-7


@settings(max_examples=400, deadline=None)
@given(wild_pose, inside_pose())
@pytest.mark.slow
def test_every_command_is_finite_bounded_and_in_the_box(command, current):
    stage = SafetyStage(LIMITS, DT)
    assert_bounded(stage.apply(command, current), current, stage)


@settings(max_examples=200, deadline=None)
@given(inside_pose(), inside_pose())
def test_a_reachable_command_passes_unchanged(current, target):
    stage = SafetyStage(LIMITS, DT)
    # Scale the target into one step of the current pose: then nothing is cut.
    p = tuple(c + 0.5 * stage.max_step_m * (t - c) / max(1.0, math.dist(target.position,
                                                                        current.position))
              for c, t in zip(current.position, target.position, strict=True))
    cmd = stage.apply(Pose(p, current.quat), current)
    assert cmd.position == p
    assert stage.limited == 0 and stage.rejected == 0


def test_non_finite_commands_hold_and_count():
    stage = SafetyStage(LIMITS, DT)
    current = Pose((0.3, 0.3, 0.3), (1.0, 0.0, 0.0, 0.0))
    assert stage.apply(Pose((math.nan, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)), current) == current
    assert stage.apply(Pose((0.3, 0.3, 0.3), (0.0, 0.0, 0.0, 0.0)), current) == current
    assert stage.rejected == 2
    far = stage.apply(Pose((5.0, 0.3, 0.3), (1.0, 0.0, 0.0, 0.0)), current)
    assert math.dist(far.position, current.position) <= stage.max_step_m + TOL
    assert far.position[0] > current.position[0]
    assert stage.limited == 1


# --- the whole loop: hostile SCANs and hostile input -----------------------------------------


class Hostile(Scan):
    """A user's SCAN that returns whatever it is given (not registered in the palette)."""

    ID = "Hostile"
    PORTS = (Port("object", "object", "the controlled object"),)

    def __init__(self, outputs: Sequence[Pose], **ports: str) -> None:
        super().__init__("hostile", **ports)
        self.outputs = list(outputs)

    def compile(self, world: World) -> ScanFn:
        outputs = self.outputs

        def hostile(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            return outputs.pop(0) if outputs else pose

        return hostile


class CommandCheck(Observer):
    """Checks every command the loop sends against the pose the robot had before the step."""

    def __init__(self, stage_limits: SafetyLimits, dt: float) -> None:
        self.stage = SafetyStage(stage_limits, dt)
        self.before: Pose | None = None
        self.checked = 0
        self.held_on_bad_input = 0

    def on_start(self, trial) -> None:
        self.before = trial.world.ee_pose

    def on_tick(self, trial) -> None:
        assert self.before is not None and trial.command is not None
        assert_bounded(trial.command, self.before, self.stage)
        if not trial.ok:
            assert trial.command == self.before  # the robot holds
            self.held_on_bad_input += 1
        self.before = trial.world.ee_pose
        self.checked += 1

    def on_event(self, trial, kind, data) -> None:
        pass

    def on_end(self, trial, result) -> None:
        pass


sample_values = st.lists(wild, min_size=2, max_size=7)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(wild_pose, min_size=1, max_size=25), st.lists(sample_values, min_size=1,
                                                                max_size=25))
@pytest.mark.slow
def test_no_input_and_no_scan_output_escapes_the_bounds(outputs, rows):
    scene = load_scene()
    tree = PhastTree("hostile", [Phase("anything", [], [Hostile(outputs, object="bottle")])])
    source = ReplaySource([(k * DT, tuple(v)) for k, v in enumerate(rows)])
    check = CommandCheck(scene.safety, DT)
    result = run_trial(TrialConfig(TreeController(tree), scene, source, duration_s=0.3),
                       observers=[check])
    assert check.checked == result.ticks == 30
    assert not result.reason.startswith("controller error")
