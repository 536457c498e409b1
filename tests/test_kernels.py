"""Each kernel against the reference component it reproduces, on random states: the
kinematic arm, the input and safety stages, the controllers, the modal input interface."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from phast.arith.assist import STANCE_MARGIN_M, STANCE_UP_M
from phast.arith.operator import OPERATOR
from phast.baselines import blend as reference_blend
from phast.baselines.blend import AutoController, BlendController, cup_candidates
from phast.baselines.direct import DirectController, autoswitch, direct6
from phast.baselines.fsm import StateMachine, tree_to_fsm
from phast.baselines.registry import load_controller
from phast.baselines.sct import SCTController
from phast.eval.batch.assist import fill_assist
from phast.eval.batch.engine import start_state
from phast.eval.batch.nodes import PairModels, fill_nodes, node_arrays
from phast.eval.batch.program import Layout, compile_controller, compile_machine
from phast.eval.batch.scenes import fill_objects, fill_trial
from phast.geometry import Pose, quat_from_axis_angle, quat_mul, quat_normalize
from phast.inputs.operators import operator_constants
from phast.inputs.presets import PRESETS
from phast.kernels.policy import SCRATCH, hand_input, policy_tick
from phast.kernels.records import STATE_TYPE, TRIAL
from phast.kernels.robot import robot_step
from phast.kernels.stages import input_update, safety_apply
from phast.runtime.input_stage import InputStage
from phast.runtime.safety import SafetyStage
from phast.scene import Scene, load_scene, scene_from_dict
from phast.sim.kinematic import KinematicRobot
from phast.tasks.base import DataBank

ACTIVITIES = Path(__file__).resolve().parents[1] / "activities"
SCENE_ = load_scene()
DT = 0.01


class Trial:
    """The records and world arrays of one trial (100 Hz) of ``scene`` (default: the default
    scene)."""

    def __init__(self, interface: str = "assisted", scene: Scene = SCENE_) -> None:
        world = scene.build_world()
        self.world = world
        self.scene = scene
        self.layout = Layout.of(world)
        self.trial = np.zeros(1, TRIAL)
        self.oper = OPERATOR.zeros(1)
        self.state = STATE_TYPE.zeros(1)
        n = len(self.layout.objects)
        self.obj = np.zeros((1, n, 7))
        self.radius = np.zeros((1, n))
        self.kps = np.zeros((1, n, self.layout.max_keypoints, 3))
        fill_trial(self.trial[0], scene, world, self.layout, 100.0, None)
        fill_objects(self.obj[0], self.radius[0], self.kps[0], world, self.layout)
        OPERATOR.put(operator_constants(PRESETS.get("ideal"), interface, DT), self.oper[0])
        self.data = np.zeros(1)

    def start(self, program) -> None:
        bank = DataBank()
        fill_assist(self.trial[0], self.world, self.layout, program, bank)
        self.nodes = node_arrays(program, 1)
        self.models = PairModels()
        fill_nodes(self.nodes, 0, program, self.scene, bank, self.models,
                   int(self.trial[0]["n_goals"]))
        self.data = bank.array()
        start_state(self.state[0], self.trial[0], self.obj[0], program)


def _unit_quat(v: list[float]) -> tuple[float, float, float, float]:
    n = math.sqrt(sum(c * c for c in v))
    if n < 1e-3:
        return (1.0, 0.0, 0.0, 0.0)
    return tuple(c / n for c in v)  # type: ignore[return-value]


unit = st.floats(-1.0, 1.0)
quats = st.lists(unit, min_size=4, max_size=4).map(_unit_quat)


# --- robot ------------------------------------------------------------------------------------

@njit(cache=False)
def _robot(state, scene, obj, targets, out):
    s = state[0]
    for k in range(targets.shape[0]):
        for j in range(7):
            s.target[j] = targets[k, j]
        robot_step(s, scene[0], obj[0])
        for j in range(7):
            out[k, j] = s.ee[j]
            out[k, 7 + j] = obj[0, 1, j]


def test_the_kernels_count_no_references():
    """Every compiled function of the kernels runs without numba's reference counts (they
    allocate nothing); an allocation in one fails to compile."""
    import importlib
    import pkgutil

    from numba.core.registry import CPUDispatcher

    import phast.kernels

    dispatchers = []
    for info in pkgutil.iter_modules(phast.kernels.__path__):
        module = importlib.import_module(f"phast.kernels.{info.name}")
        dispatchers += [(f"{info.name}.{name}", f) for name, f in vars(module).items()
                        if isinstance(f, CPUDispatcher) and f.__module__ == module.__name__]
    assert len(dispatchers) > 20
    assert [name for name, f in dispatchers if f.targetoptions.get("_nrt") is not False] == []

    from phast.kernels.compiled import kernel

    @kernel
    def allocates(n):
        return np.zeros(n).sum()

    with pytest.raises(Exception, match=r"(?i)nrt|allocat|Only accept returning"):
        allocates(3)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.03, 0.03), st.floats(-0.03, 0.03), st.floats(-0.03, 0.03),
                          quats, st.booleans()), min_size=1, max_size=40))
def test_robot_follows_setpoints_like_the_kinematic_arm(moves):
    tr = Trial()
    world = tr.world
    robot = KinematicRobot.from_scene(SCENE_)
    robot.connect(world)
    targets = []
    pose = world.ee_pose
    for dx, dy, dz, q, hold in moves:
        if not hold:  # a new setpoint (streaming); otherwise the same one again (a goal)
            p = pose.position
            pose = Pose((p[0] + dx, p[1] + dy, p[2] + dz),
                        quat_normalize(quat_mul(quat_from_axis_angle(q[1:], 0.05 * q[0])
                                                if any(q[1:]) else (1.0, 0.0, 0.0, 0.0),
                                                pose.quat)))
        targets.append((*pose.position, *pose.quat))
    tr.start(compile_controller(DirectController(), tr.layout))
    got = np.zeros((len(targets), 14))
    _robot(tr.state, tr.trial, tr.obj, np.array(targets), got)
    for k, t in enumerate(targets):
        robot.command(Pose(tuple(t[:3]), tuple(t[3:])))
        robot.step(DT)
        want = (*robot.pose.position, *robot.pose.quat)
        assert tuple(got[k, :7]) == want
        b = world.get("bottle").pose
        assert tuple(got[k, 7:]) == (*b.position, *b.quat)


# --- input stage ------------------------------------------------------------------------------

@njit(cache=False)
def _inputs(state, scene, ts, present, dims, values, out):
    s = state[0]
    sample = np.zeros(8)
    for k in range(ts.shape[0]):
        for j in range(6):
            sample[2 + j] = values[k, j]
        ok = input_update(s, scene[0], ts[k], present[k], dims[k], sample, ts[k])
        out[k, 0] = 1.0 if ok else 0.0
        for j in range(6):
            out[k, 1 + j] = s.u[j] if ok else 0.0
        out[k, 7] = s.rejected
        out[k, 8] = s.stale_ticks


component = st.one_of(st.floats(-1.2, 1.2), st.sampled_from([math.nan, math.inf, 0.0, 1.0, -1.0]))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.sampled_from([3, 6, 6, 3, 4]),
                          st.lists(component, min_size=6, max_size=6),
                          st.sampled_from([0.01, 0.01, 0.3])), min_size=1, max_size=50))
@pytest.mark.slow
def test_input_stage_validates_deadbands_and_watches_like_the_reference(ticks):
    tr = Trial()
    tr.start(compile_controller(DirectController(), tr.layout))
    stage = InputStage(SCENE_.input.deadband, SCENE_.input.timeout_s)
    t = 0.0
    ts, present, dims, values = [], [], [], []
    for here, n, v, gap in ticks:
        t += gap
        ts.append(t)
        present.append(here)
        dims.append(n)
        values.append(v)
    got = np.zeros((len(ts), 9))
    _inputs(tr.state, tr.trial, np.array(ts), np.array(present), np.array(dims, dtype=np.int64),
            np.array(values), got)
    for k in range(len(ts)):
        samples = [(ts[k], tuple(values[k][:dims[k]]))] if present[k] else []
        u, ok = stage.update(ts[k], samples)
        assert bool(got[k, 0]) == ok
        assert tuple(got[k, 1:1 + len(u)]) == (u if ok else (0.0,) * len(u))
        assert (got[k, 7], got[k, 8]) == (stage.rejected, stage.stale_ticks)


# --- safety stage -----------------------------------------------------------------------------

@njit(cache=False)
def _safety(state, scene, cmd):
    return safety_apply(state[0], scene[0], cmd)


wild = st.one_of(st.floats(-2.0, 2.0), st.sampled_from([math.nan, math.inf, -math.inf, 0.0,
                                                        1e-7]))


@settings(max_examples=300, deadline=None)
@given(st.lists(wild, min_size=7, max_size=7), st.floats(-0.1, 0.1), quats)
@pytest.mark.slow
def test_safety_stage_bounds_commands_like_the_reference(cmd, shift, q):
    tr = Trial()
    tr.start(compile_controller(DirectController(), tr.layout))
    stage = SafetyStage(SCENE_.safety, DT)
    cur = tr.world.ee_pose
    current = Pose((cur.position[0] + shift, cur.position[1], cur.position[2]), q)
    tr.state[0]["ee"] = (*current.position, *current.quat)
    got = _safety(tr.state, tr.trial, tuple(float(c) for c in cmd))
    want = stage.apply(Pose(tuple(cmd[:3]), tuple(cmd[3:])), current)
    assert got == (*want.position, *want.quat)
    assert (int(tr.state[0]["limited"]), int(tr.state[0]["rejected_commands"])) == \
        (stage.limited, stage.rejected)


# --- controllers ------------------------------------------------------------------------------

@njit(cache=False)
def _tick(prog, state, scene, obj, radius, kps, nodes, u, dims, out, dt, data):
    hu = np.zeros(6)
    hand_input(prog.frame, obj[0], scene[0].controlled, u, dims, hu)
    active, cmd = policy_tick(prog, state[0], scene[0], obj[0], radius[0], kps[0], 0, nodes,
                              hu, dims, dt, np.zeros(SCRATCH), data)
    for j in range(7):
        out[j] = cmd[j]
    return active


@dataclass(frozen=True)
class _Machine:
    """A state machine as a controller (the kernels compile any machine of built-in nodes)."""

    machine: StateMachine
    name: str = "machine"
    interface: str = "assisted"

    def bind(self, world):
        return self.machine.compile(world)


def _paper_machine() -> _Machine:
    """``pour_paper`` translated to a machine: it has a hold state where the tree has a gap."""
    tree = load_controller(ACTIVITIES / "pour_paper.xml").tree
    machine = tree_to_fsm(tree, wiring="adjacent")
    assert any(s.hold for s in machine.states)
    return _Machine(machine)


CONTROLLERS = {
    "pour": lambda: load_controller(ACTIVITIES / "pour.xml"),
    "pour_paper": lambda: load_controller(ACTIVITIES / "pour_paper.xml"),
    "direct": DirectController,
    "direct6": direct6,
    "autoswitch": autoswitch,
    "sct": SCTController,
    "paper_machine": _paper_machine,
}


@pytest.mark.parametrize("name", list(CONTROLLERS))
@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.2, 0.8), st.floats(-0.5, 0.2), st.floats(0.12, 0.4),
                          st.floats(0.0, 2.0), st.floats(-math.pi, math.pi),
                          st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
                          st.sampled_from([3, 6])), min_size=1, max_size=25))
@pytest.mark.slow
def test_controllers_tick_like_the_reference(name, states):
    tr = Trial()
    controller = CONTROLLERS[name]()
    if isinstance(controller, _Machine):
        program = compile_machine(controller.machine, tr.layout)
    else:
        program = compile_controller(controller, tr.layout)
    tr.start(program)
    policy = controller.bind(tr.world)
    bottle = tr.world.get("bottle")
    out = np.zeros(7)
    for x, y, z, tilt, azimuth, u, dims in states:
        axis = (-math.sin(azimuth), math.cos(azimuth), 0.0)
        bottle.pose = Pose((x, y, z), quat_from_axis_angle(axis, tilt))
        tr.obj[0, 1] = (*bottle.pose.position, *bottle.pose.quat)
        uu = tuple(u[:dims])
        tick = policy.tick(uu, 0.01)
        active = _tick(program.arrays, tr.state, tr.trial, tr.obj, tr.radius, tr.kps, tr.nodes,
                       np.array(u[:dims] + [0.0] * (6 - dims)), dims, out, 0.01, tr.data)
        assert active == tick.active
        assert tuple(out) == (*tick.command.position, *tick.command.quat)


# --- shared autonomy (blend, auto) ---------------------------------------------------------------

def _scene_with(**objects: dict) -> Scene:
    data = tomllib.loads(resources.files("phast.data").joinpath("default_scene.toml")
                         .read_text("utf-8"))
    data.setdefault("objects", {}).update(objects)
    return scene_from_dict(data, "variant")


ASSIST_SCENES = {
    "default": SCENE_,
    # A box on the way from the bottle's start to the cup, and a ball beside it.
    "obstacle": _scene_with(box={"shape": "box", "size_m": [0.06, 0.06, 0.12],
                                 "position_m": [0.43, 0.07]},
                            ball={"shape": "sphere", "radius_m": 0.03,
                                  "position_m": [0.5, -0.1]}),
    # Three cups and an obstacle (its task has no compiled form; the policy is compared).
    "pour_any": load_scene(ACTIVITIES / "pour_any.toml"),
    # Two cups, one behind a tall box from the start.
    "two_cups": _scene_with(mug={"shape": "cylinder", "open": True, "radius_m": 0.045,
                                 "height_m": 0.12, "position_m": [0.7, 0.1]},
                            wall={"shape": "box", "size_m": [0.04, 0.2, 0.25],
                                  "position_m": [0.5, 0.22]}),
    # The carried cup among closed objects: no candidate goal.
    "no_cup": load_scene(ACTIVITIES / "serve.toml"),
}
_TILTED = tomllib.loads(resources.files("phast.data").joinpath("default_scene.toml")
                        .read_text("utf-8"))
_TILTED["grasp"] = {"offset_m": [0.0, 0.01, -0.03], "rpy_deg": [4.0, -3.0, 10.0]}
_TILTED["objects"] = {"box": {"shape": "box", "size_m": [0.06, 0.06, 0.12],
                              "position_m": [0.43, 0.07]}}
ASSIST_SCENES["tilted_grasp"] = scene_from_dict(_TILTED, "variant")
ASSIST = {
    "blend": BlendController,
    "auto": AutoController,
    "blend_eager": lambda: BlendController(alpha_max=1.0, p0=0.0),
    "blend_blind": lambda: BlendController(avoid=False),
    "auto_eager": lambda: AutoController(confidence=0.45, gate=0.0, tilt_rate=1.0),
    "auto_blind": lambda: AutoController(avoid=False, confidence=0.5),
    "auto_named": lambda: AutoController(candidates=("cup_c", "cup_a"), confidence=0.6),
    "blend_named": lambda: BlendController(candidates=("cup_b",)),
}
ASSIST_CASES = [(c, sc) for c in ASSIST for sc in ASSIST_SCENES
                if sc == "pour_any" or ("named" not in c and (c in ("blend", "auto") or sc not in
                                                              ("no_cup", "tilted_grasp")))]


where = st.one_of(
    st.just(("keep",)),
    st.tuples(st.just("random"), st.floats(0.2, 0.8), st.floats(-0.5, 0.5), st.floats(0.12, 0.4),
              st.floats(0.0, 1.5), st.floats(-math.pi, math.pi)),
    # Near the pouring stance of candidate k, seen from direction theta: the last
    # centimetres, where auto tips and the approach slows.
    st.tuples(st.just("stance"), st.integers(0, 7), st.floats(-math.pi, math.pi),
              st.lists(st.floats(-0.03, 0.03), min_size=3, max_size=3), st.floats(0.0, 1.2)),
)


@pytest.mark.parametrize(("name", "scene_id"), ASSIST_CASES)
@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(where, st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
                          st.integers(-1, 7), st.sampled_from([3, 6, 6]),
                          st.integers(1, 40), st.sampled_from([0.01, 0.01, 0.02, 0.005])),
                min_size=1, max_size=12))
def test_shared_autonomy_ticks_like_the_reference(name, scene_id, steps):
    """``blend`` and ``auto`` in the kernel and the reference policy, closed loop (the bottle
    goes where the command puts it, for a run of ticks with one input), from random poses
    and from near a cup's stance, with inputs towards a cup or anywhere: the same command,
    belief and locked goal every tick."""
    scene = ASSIST_SCENES[scene_id]
    tr = Trial("six", scene)
    controller = ASSIST[name]()
    program = compile_controller(controller, tr.layout)
    tr.start(program)
    policy = controller.bind(tr.world)
    bottle = tr.world.get(tr.world.controlled)
    c = tr.layout.index(tr.world.controlled)
    cands = ([tr.world.get(n) for n in controller.candidates] if controller.candidates
             else cup_candidates(tr.world))
    assert int(tr.trial[0]["n_goals"]) == len(cands)
    belief = policy._belief
    out = np.zeros(7)
    ticks = 0
    for place, u, aim, dims, repeats, dt in steps:
        if place[0] == "random":
            _, x, y, z, tilt, azimuth = place
            axis = (-math.sin(azimuth), math.cos(azimuth), 0.0)
            bottle.pose = Pose((x, y, z), quat_from_axis_angle(axis, tilt))
        elif place[0] == "stance" and cands:
            _, k, theta, off, tilt = place
            cup = cands[k % len(cands)].pose.position
            back = 0.5 * bottle.height_m + STANCE_MARGIN_M
            p = (cup[0] - back * math.cos(theta) + off[0], cup[1] - back * math.sin(theta) + off[1],
                 cup[2] + STANCE_UP_M + off[2])
            bottle.pose = Pose(p, quat_from_axis_angle((-math.sin(theta), math.cos(theta), 0.0),
                                                       tilt))
        if aim >= 0 and cands:
            g = cands[aim % len(cands)].pose.position
            x = bottle.pose.position
            d = [g[j] - x[j] for j in range(3)]
            n = math.sqrt(sum(v * v for v in d)) or 1.0
            u = [v / n for v in d] + u[3:]
        uu = tuple(u[:dims])
        padded = np.array(u[:dims] + [0.0] * (6 - dims))
        for _ in range(repeats):
            tr.obj[0, c] = (*bottle.pose.position, *bottle.pose.quat)
            tick = policy.tick(uu, dt)
            active = _tick(program.arrays, tr.state, tr.trial, tr.obj, tr.radius, tr.kps,
                           tr.nodes, padded, dims, out, dt, tr.data)
            ticks += 1
            assert active == tick.active
            assert tuple(out) == (*tick.command.position, *tick.command.quat), ticks
            s = tr.state[0]
            b = tr.nodes.beliefs[0, 0]
            n = len(belief.probs)
            assert tuple(b["probs"][:n]) == tuple(belief.probs)
            assert tuple(b["logits"][:n]) == tuple(belief.record.logits[:n])
            if isinstance(controller, AutoController):
                goal = policy._goal
                locked = int(s["locked_goal"])
                assert (goal is None) == (locked < 0)
                if goal is not None:
                    assert cands[locked] is goal
            elif n:
                assert int(b["best"]) == belief.best
            bottle.pose = tick.pose


def test_each_candidate_gets_its_own_obstacles_per_trial():
    """The boxes of each candidate (every shaped object but the bottle and that cup), in the
    data array; without ``avoid``, none."""
    scene = ASSIST_SCENES["pour_any"]
    tr = Trial("six", scene)
    tr.start(compile_controller(BlendController(), tr.layout))
    rec = tr.trial[0]
    names = [c.name for c in cup_candidates(tr.world)]
    assert [tr.layout.objects[g] for g in rec["goal"][:rec["n_goals"]]] == names
    for k, cup in enumerate(names):
        first, count = int(rec["goal_boxes"][k]), int(rec["goal_n_boxes"][k])
        rows = tr.data[first:first + 4 * count].reshape(-1, 4)
        want = reference_blend.obstacle_boxes(tr.world, [cup])
        assert [tuple(r) for r in rows] == want
        assert len(want) == 3  # the two other cups and the obstacle
    tr.start(compile_controller(BlendController(avoid=False), tr.layout))
    assert list(tr.trial[0]["goal_n_boxes"][:3]) == [0, 0, 0]
