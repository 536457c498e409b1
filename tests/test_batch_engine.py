"""The batch engine against the reference engine (the specification).

Both engines run the same specs (every shipped tree and baseline × every operator preset ×
the same seeds); every trial must have the same outcome and every figure of its row must
agree within 1e-6 relative. A mismatch is reported with the trial and both values, so a
threshold that float order flips shows up as such instead of being hidden by a tolerance.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

import pytest

from phast.baselines.direct import DirectController
from phast.controller import TreeController
from phast.eval import TrialSpec, plan, run_spec
from phast.eval.batch import run_batch, support, unsupported_reason
from phast.eval.sweep import resolve_baselines, resolve_operators, resolve_trees
from phast.eval.trials import BATCH, REFERENCE
from phast.inputs.participants import draw_participant, draw_participants, participant_name
from phast.inputs.presets import PRESETS, OperatorPreset
from phast.palette.base import Condition
from phast.palette.conditions import Distance
from phast.palette.scans import ProjectToLine
from phast.scene import Scene, load_scene, scene_from_dict
from phast.scene.file import scene_beside
from phast.tasks.pour import PourTask
from phast.tree import Phase, PhastTree

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(str(p) for p in (ROOT / "activities").glob("*.xml"))
REL = 1e-6
OUTCOME = ("success", "reason", "mode_switches", "rejected_inputs", "held_ticks")


def _close(a: float, b: float) -> bool:
    return a == b or math.isclose(a, b, rel_tol=REL, abs_tol=0.0)


def row_problems(ref: dict[str, Any], got: dict[str, Any]) -> list[str]:
    """Every difference between a reference row and a batch row, with both values."""
    out = []
    for key, want in ref.items():
        have = got.get(key)
        if key == "engine":
            continue
        if key == "phase_time_s":
            if set(want) != set(have):
                out.append(f"phases {sorted(want)} vs {sorted(have)}")
                continue
            out.extend(f"phase_time_s[{p}] {want[p]!r} vs {have[p]!r}"
                       for p in want if not _close(want[p], have[p]))
        elif isinstance(want, float) and isinstance(have, float):
            if not _close(want, have):
                out.append(f"{key} {want!r} vs {have!r}")
        elif want != have:
            kind = "outcome" if key in OUTCOME else "field"
            out.append(f"{kind} {key} {want!r} vs {have!r}")
    return out


def differences(specs: list[TrialSpec], batch_rows: list[dict[str, Any]]) -> list[str]:
    report = []
    for spec, row in zip(specs, batch_rows, strict=True):
        problems = row_problems(run_spec(spec), row)
        if problems:
            report.append(f"{spec.controller} × {spec.operator} trial {spec.trial} (seed "
                          f"{spec.seed}): " + "; ".join(problems))
    return report


POURING = ("pour", "pour_paper")
"""The shipped trees of the default (pouring) scene; the other activities bring their scene."""
BASELINES = ("direct", "direct6", "autoswitch", "blend", "auto", "sct")
"""Every shipped baseline: direct teleoperation through each of its interfaces (modal in the
hand's frame, simultaneous 6-D, automatic mode switching), the shared-autonomy baselines and
the state machine."""


def _controllers() -> list[tuple[str, Any]]:
    """The pouring trees and the baselines the kernels run, on the default scene."""
    trees = resolve_trees([t for t in SHIPPED if Path(t).stem in POURING])
    return [(n, c) for n, c, _ in trees] + resolve_baselines(list(BASELINES))


def _fits(controller: Any, scene: Scene) -> bool:
    try:
        controller.bind(scene.build_world())
    except ValueError:
        return False
    return True


def _activities(trials: int, seed: int) -> list[TrialSpec]:
    """Every other shipped tree on its own scene (``activities/NAME.toml``) with the baselines
    that can run there (the state machine pours into a ``cup``: not among ``pour_choice``'s
    three cups, where ``phast eval`` refuses it), every operator preset."""
    specs: list[TrialSpec] = []
    for tree in SHIPPED:
        if Path(tree).stem in POURING:
            continue
        scene_file = scene_beside(tree)
        assert scene_file is not None, tree
        scene = load_scene(scene_file)
        controllers = [(n, c) for n, c, _ in resolve_trees([tree])]
        controllers += [(n, c) for n, c in resolve_baselines(list(BASELINES))
                        if _fits(c, scene)]
        assert [n for n, _ in controllers][:2] == [Path(tree).stem, "direct"], controllers
        specs += plan(controllers, resolve_operators(None), trials, seed, scene=scene)
    return specs


def test_the_activities_cover_every_shipped_tree():
    stems = {Path(t).stem for t in SHIPPED}
    covered = {s.controller for s in _activities(1, 0)} | set(POURING)
    assert stems <= covered and {"serve", "pour_choice"} <= stems
    assert {(s.controller, s.scene.task) for s in _activities(1, 0)  # type: ignore[union-attr]
            if s.controller == "sct"} == {("sct", "serve")}


def _differential(trials: int, seed: int) -> None:
    specs = plan(_controllers(), resolve_operators(None), trials, seed)
    others = _activities(max(1, trials // 3), seed)
    everything = [*specs, *others]
    run = run_batch(everything, chunk_ticks=250)
    # The pouring trees and the baselines are built-in nodes or compiled baselines on a
    # compiled task: every pouring trial runs in the kernels.
    assert run.engines[:len(specs)] == [BATCH] * len(specs), run.reasons
    # The other activities need nodes or tasks the kernels lack: where they ran on the
    # reference engine (whose rows are the specification), the reason is recorded.
    for i in range(len(specs), len(everything)):
        assert run.engines[i] == BATCH or run.reasons.get(i), (everything[i].key, run.reasons)
        assert run.rows[i]["engine"] == run.engines[i]
    batched = [i for i, e in enumerate(run.engines) if e == BATCH]
    report = differences([everything[i] for i in batched], [run.rows[i] for i in batched])
    assert not report, f"{len(report)} of {len(batched)} trials differ:\n" + "\n".join(report)


@pytest.mark.slow
def test_every_shipped_controller_and_preset_matches_the_reference():
    _differential(trials=3, seed=11)


@pytest.mark.slow
def test_many_trials_match_the_reference():
    """400 trials: every controller × preset × 20 seeds."""
    _differential(trials=20, seed=2026)


# --- scenes that differ from trial to trial --------------------------------------------------

def _scene_data() -> dict[str, Any]:
    text = resources.files("phast.data").joinpath("default_scene.toml").read_text("utf-8")
    return tomllib.loads(text)


def _variant(**changes: dict[str, Any]) -> Scene:
    data = _scene_data()
    for section, values in changes.items():
        if section == "top":
            data.update(values)
        else:
            data.setdefault(section, {}).update(values)
    return scene_from_dict(data, "variant")


VARIANTS = {
    "cup_moved": _variant(cup={"position_m": [0.6, -0.15]}, bottle={"fill_ml": 500.0}),
    "wider_bottle": _variant(bottle={"radius_m": 0.04, "height_m": 0.2, "fill_ml": 800.0,
                                     "neck_radius_m": 0.013}),
    "tilted_grasp": _variant(grasp={"offset_m": [0.0, 0.01, -0.03], "rpy_deg": [4.0, -3.0, 10.0]}),
    "slow_arm": _variant(robot={"max_speed_m_s": 0.2, "max_accel_m_s2": 0.8},
                         safety={"max_rate_deg_s": 45.0}, input={"deadband": 0.12}),
    "short_limit": _variant(top={"time_limit_s": 14.0, "target_ml": 200.0}),
    # A box on the way from the start to the cup: the operator lifts the bottle over it, and a
    # bottle that touches it ends the trial.
    "obstacle": _variant(objects={"box": {"shape": "box", "size_m": [0.06, 0.06, 0.12],
                                          "position_m": [0.43, 0.07]}}),
}


@pytest.mark.slow
def test_scenes_that_differ_per_trial_in_one_batch():
    """One batch mixing scenes (other cup position, bottle shape, grasp, limits, time
    limit), two rates and a shorter duration: per-trial arrays, not constants."""
    controllers = _controllers()
    specs = []
    for k, (name, scene) in enumerate(VARIANTS.items()):
        for ctrl_name, ctrl in controllers:
            for j, op in enumerate(resolve_operators(None)):
                rate = 50.0 if (k + j) % 3 == 0 else 100.0
                duration = 25.0 if name == "cup_moved" and j % 2 else None
                specs.append(TrialSpec(ctrl_name, op, k, 1000 + 7 * k + j, rate_hz=rate,
                                       duration_s=duration, policy=ctrl, scene=scene))
    run = run_batch(specs, chunk_ticks=173, max_trials=33)
    assert run.engines == [BATCH] * len(specs), run.reasons
    reasons = {r["reason"] for r in run.rows}
    assert "duration over" in reasons  # the shorter duration was honoured
    report = differences(specs, run.rows)
    assert not report, "\n".join(report)


@pytest.mark.slow
def test_virtual_participants_with_their_own_plans_in_one_batch():
    """Operators drawn as participants: their own delays, noise and plan settings, each a
    row of the batch's operator and task records."""
    people = [
        OperatorPreset("p_slow", "a slow, careful participant", reaction_s=0.45,
                       motor_sigma=0.05, signal_noise=0.08,
                       plan=(("stance_margin_m", 0.03), ("tilt_slow", 0.2), ("caution_deg", 12.0))),
        OperatorPreset("p_bold", "a quick participant with a tremor", reaction_s=0.15,
                       tremor_amplitude=0.1, plan=(("tilt_fast", 1.0), ("margin_deg", 4.0))),
        OperatorPreset("p_bci", "a decoder with drop-outs", reaction_s=0.25, decoder_sigma=0.25,
                       decoder_cutoff_hz=3.0, dropout_rate_hz=0.4, plan=(("near_m", 0.03),)),
    ]
    for p in people:
        PRESETS.add(p.name, p)
    try:
        specs = plan(_controllers(), [p.name for p in people] + ["joystick"], 3, 77)
        run = run_batch(specs, chunk_ticks=300)
        assert run.engines == [BATCH] * len(specs), run.reasons
        report = differences(specs, run.rows)
        assert not report, "\n".join(report)
    finally:
        for p in people:
            PRESETS.remove(p.name)


@pytest.mark.slow
def test_the_studys_virtual_participants_match_the_reference():
    """Participants drawn from the shipped distributions (perception errors, judged fill and
    onset, lognormal and failed mode switches, unmeant switches, lapses, fatigue) on the
    default scene and the scene with an obstacle, each participant's trials in one batch."""
    specs = []
    for name in ("joystick", "space", "bci"):
        people = draw_participants(PRESETS.get(name), 3, seed=5)
        for m, person in enumerate(people):
            for scene_id in ("default", "obstacle"):
                scene = None if scene_id == "default" else VARIANTS["obstacle"]
                for ctrl_name, ctrl in _controllers():
                    specs.append(TrialSpec(ctrl_name, name, m, 4000 + 10 * m + len(specs) % 7,
                                           policy=ctrl, scene=scene, scene_id=scene_id,
                                           participant=participant_name(name, m),
                                           preset=person))
    run = run_batch(specs, chunk_ticks=400)
    assert run.engines == [BATCH] * len(specs), run.reasons
    assert {r["participant"] for r in run.rows} == {participant_name(n, m) for n in
                                                    ("joystick", "space", "bci") for m in range(3)}
    report = differences(specs, run.rows)
    assert not report, f"{len(report)} of {len(specs)} trials differ:\n" + "\n".join(report)


SHARED_AUTONOMY_SCENES = {"default": None, "obstacle": VARIANTS["obstacle"]}
"""The default scene, and a box on the way from the bottle's start to the cup: the robot's
stance velocity lifts the bottle over it."""


@pytest.mark.slow
def test_shared_autonomy_baselines_match_the_reference():
    """``blend`` and ``auto`` (and both without the lift over obstacles) in the kernels, on
    the default scene and with a box on the way, every operator preset."""
    from phast.baselines.blend import AutoController, BlendController

    controllers = [*resolve_baselines(["blend", "auto"]),
                   ("blend_blind", BlendController(name="blend_blind", avoid=False)),
                   ("auto_blind", AutoController(name="auto_blind", avoid=False))]
    specs = []
    for scene_id, scene in SHARED_AUTONOMY_SCENES.items():
        for spec in plan(controllers, resolve_operators(None), 2, 31, scene=scene):
            specs.append(spec if scene is None else replace(spec, scene_id=scene_id))
    assert support(specs) == [None] * len(specs)
    run = run_batch(specs, chunk_ticks=250)
    assert run.engines == [BATCH] * len(specs), run.reasons
    report = differences(specs, run.rows)
    assert not report, f"{len(report)} of {len(specs)} trials differ:\n" + "\n".join(report)


@pytest.mark.slow
def test_the_operator_and_the_direct_baselines_match_the_reference_in_short_trials():
    """Short trials of every pouring controller and direct baseline (modal in the hand frame,
    six-axis in the world frame, automatic switching) × every preset, and participants with
    frequent lapses, unmeant and failed switches and fatigue, give the reference's rows: the
    operator's interfaces, noise, switches, lapses, intended effort, switch time and phase
    transitions as the reference's, trial for trial."""
    controllers = _controllers() + resolve_baselines(["direct6", "autoswitch"])
    specs = [dataclasses.replace(s, duration_s=12.0)
             for s in plan(controllers, resolve_operators(None), 1, 3)]
    # participants with every effect of a person but the perception errors (the compiled
    # plan's), often: lapses, unmeant and failed switches, lognormal switch times, fatigue
    people = [dataclasses.replace(draw_participant(PRESETS.get(name), 0, seed=9),
                                  perception_sigma_m=(0.0, 0.0), fill_sigma=0.0,
                                  onset_sigma_deg=0.0, lapse_rate_hz=0.3,
                                  spurious_switch_hz=0.3, wrong_mode_p=0.3,
                                  fatigue_per_min=2.0)
              for name in PRESETS.names()]
    specs += [TrialSpec(name, p.name, i, 40 + i, duration_s=12.0, policy=c,
                        participant=participant_name(p.name, 0), preset=p)
              for name, c in controllers for i, p in enumerate(people)]
    run = run_batch(specs)
    assert run.engines == [BATCH] * len(specs), run.reasons
    report = []
    for spec, row in zip(specs, run.rows, strict=True):
        want = run_spec(spec)
        problems = row_problems(want, row)
        if problems:
            report.append(f"{spec.controller} × {spec.operator}: " + "; ".join(problems))
    assert not report, "\n".join(report)
    switching = [r for r in run.rows if r["controller"] == "direct"]
    assert any(r["mode_switches"] for r in switching)
    assert len({r["mode_switch_s"] for r in switching}) > 3  # drawn durations
    assert any(r["phase_transitions"] for r in run.rows)


def test_the_plan_is_handed_the_participants_settings_as_the_reference_hands_them(monkeypatch):
    """A drawn participant (the spec's ``preset``) is the batch trial's operator, and the
    batch's task object is handed the settings the reference operator hands its task's plan:
    the preset's, then the perception errors drawn from the trial's seed (what the plan makes
    of them is its own test). Both engines are asked on trials of a few ticks."""
    seen: list[dict[str, float]] = []
    operator_plan = PourTask.operator_plan

    def spy_plan(self, settings):  # type: ignore[no-untyped-def]
        seen.append(dict(settings))
        return operator_plan(self, settings)

    monkeypatch.setattr(PourTask, "operator_plan", spy_plan)
    base = dataclasses.replace(PRESETS.get("bci"), plan=(("near_m", 0.03),))
    people = [draw_participant(base, i, seed=5) for i in range(3)]
    direct = DirectController()
    specs = [TrialSpec("direct", "bci", i, 100 + i, duration_s=0.05, policy=direct,
                       participant=participant_name("bci", i), preset=p)
             for i, p in enumerate(people)]
    specs.append(TrialSpec("direct", "joystick", 3, 103, duration_s=0.05, policy=direct))
    run = run_batch(specs)
    assert run.engines == [BATCH] * len(specs), run.reasons
    filled = list(seen)
    assert len(filled) == len(specs)
    seen.clear()
    for spec in specs:
        run_spec(spec)
    assert filled == seen
    assert all({"seen_offset_x_m", "fill_error", "onset_error_deg", "near_m"} <= set(f)
               for f in filled[:3])
    assert filled[3] == dict(PRESETS.get("joystick").plan)
    assert len({f["fill_error"] for f in filled[:3]}) == 3  # per participant and seed


@pytest.mark.slow
def test_chunk_and_batch_sizes_do_not_change_rows():
    specs = plan(_controllers(), ["bci", "space"], 2, 5)
    a = run_batch(specs, chunk_ticks=1, max_trials=3).rows
    b = run_batch(specs, chunk_ticks=10_000).rows
    assert a == b


# --- what the kernels cannot run ---------------------------------------------------------------

class _Nearer(Distance):
    """A user's subclass: it may measure differently, so the kernels must not assume."""


def _user_tree_controller() -> TreeController:
    tree = PhastTree("UserTree", [Phase("go", [_Nearer("near", a="bottle", b="cup", op="le",
                                                        value=0.5)],
                                        [ProjectToLine("to_cup", object="bottle", target="cup")]),
                                  Phase("rest", [], [ProjectToLine("idle", object="bottle",
                                                                   target="cup", speed=0.01)])])
    return TreeController(tree, name="user_tree")


def test_unsupported_specs_run_on_the_reference_engine_and_say_why():
    pour = _controllers()[0][1]
    specs = [
        TrialSpec("pour", "ideal", 0, 3, policy=pour),
        TrialSpec("user_tree", "joystick", 0, 3, policy=_user_tree_controller()),
        TrialSpec("pour", "ideal", 0, 3, sim="mujoco", policy=pour),
    ]
    assert unsupported_reason(specs[0]) is None
    assert "not a built-in node" in (unsupported_reason(specs[1]) or "")
    assert "mujoco" in (unsupported_reason(specs[2]) or "")
    run = run_batch(specs[:2])
    assert run.engines == [BATCH, REFERENCE]
    assert 0 not in run.reasons and "not a built-in node" in run.reasons[1]
    assert run.rows[1] == run_spec(specs[1])


def test_an_operator_that_is_not_a_preset_is_not_batched():
    pour = _controllers()[0][1]
    spec = TrialSpec("pour", "replay:input.csv", 0, 1, policy=pour)
    assert "not a simulated operator preset" in (unsupported_reason(spec) or "")


def test_rows_come_back_in_spec_order():
    ctrls = _controllers()
    specs = plan(ctrls[::-1], ["ideal", "bci"], 2, 9)
    run = run_batch(specs, max_trials=2)
    assert [(r["controller"], r["operator"], r["seed"]) for r in run.rows] == \
        [s.key for s in specs]


def test_every_shipped_tree_and_baseline_runs_on_the_batch_engine():
    specs = _activities(1, 4) + plan(_controllers(), ["ideal"], 1, 4)
    assert {(s.controller, s.scene.task if s.scene else "pour") for s in specs} >= {  # type: ignore[union-attr]
        ("serve", "serve"), ("pour_any", "pour_choice"), ("pour_choice", "pour_choice"),
        ("direct", "serve"), ("sct", "serve"), ("pour", "pour"), ("pour_paper", "pour")}
    assert support(specs) == [None] * len(specs)


def test_trees_fitted_to_randomised_scenes_run_on_the_batch_engine_like_the_reference():
    """A study's tree is fitted to each randomised scene (one to three cups; what a scene
    lacks is left out of the tree, docs/design.md §16): the kernels run the fitted tree with
    the reference's rows."""
    from phast.eval.design import make_design
    from phast.eval.fitting import FittedTree
    from phast.tasks.pour_choice import PourChoiceTask

    (name, tree, _), = resolve_trees([str(ROOT / "activities" / "pour_any.xml")])
    base = load_scene(ROOT / "activities" / "pour_any.toml")
    design = make_design(base, PourChoiceTask, "random:8", None, ["joystick", "bci"], 3)
    cups = {sum(o.startswith("cup") for o in (x.name for x in sc.objects))
            for _, sc in design.scenes}
    assert len(cups) > 1  # scenes with different numbers of cups: different fitted trees
    fitted = FittedTree(tree.tree, name)
    specs = [TrialSpec(name, op, 0, 50 + j, policy=fitted, scene=sc, scene_id=sid)
             for j, (sid, sc) in enumerate(design.scenes) for op in ("joystick", "bci")]
    run = run_batch(specs)
    assert run.engines == [BATCH] * len(specs), run.reasons
    report = differences(specs, run.rows)
    assert not report, f"{len(report)} of {len(specs)} trials differ:\n" + "\n".join(report)


class _Mine(Condition):
    """A user's own condition (compiled in Python only)."""

    ID = "Mine"

    def compile(self, world, board=None):  # type: ignore[no-untyped-def]
        return lambda: True


def test_a_users_node_runs_on_the_reference_engine_and_says_why():
    tree = PhastTree("Own", [Phase("go", [_Mine("mine")],
                                   [ProjectToLine("to_cup", object="bottle", target="cup")])])
    spec = TrialSpec("own", "ideal", 0, 1, duration_s=0.5, policy=TreeController(tree, name="own"))
    assert "a user's node" in (unsupported_reason(spec) or "")
    run = run_batch([spec])
    assert run.engines == [REFERENCE] and "a user's node" in run.reasons[0]
