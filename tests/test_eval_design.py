"""The study's design: every controller meets the same scenes, participants and seeds."""

from __future__ import annotations

import pytest

from phast.baselines.registry import make_baseline
from phast.eval.design import DesignError, make_design, parse_scenes
from phast.eval.sweep import plan
from phast.scene import load_scene
from phast.tasks.pour import PourTask


def test_scenes_option_is_parsed_and_checked():
    assert parse_scenes("default") is None
    assert parse_scenes("random:12") == 12
    for bad in ("random", "random:0", "random:x", "grid:3", ""):
        with pytest.raises(DesignError):
            parse_scenes(bad)


def test_every_controller_gets_the_same_scenes_participants_and_seeds():
    base = load_scene()
    design = make_design(base, PourTask, "random:3", 2, ["joystick", "bci"], seed=4)
    controllers = [(n, make_baseline(n)) for n in ("direct", "blend", "auto")]
    specs = plan(controllers, ["joystick", "bci"], 2, 4, design=design)
    assert len(specs) == 3 * 2 * 2 * 3 * 2  # scenes × participants × trials × controllers × ops
    by = {}
    for s in specs:
        by.setdefault((s.controller, s.operator), []).append((s.scene_id, s.participant, s.seed))
    for op in ("joystick", "bci"):
        keys = [sorted(v) for (c, o), v in by.items() if o == op]
        assert all(k == keys[0] for k in keys)
        assert len({seed for _, _, seed in keys[0]}) == len(keys[0])  # a seed per trial
    same = [s for s in specs if s.scene_id == "random:1" and s.participant == "bci-01"]
    assert len({id(s.scene) for s in same}) == 1 and len({s.preset for s in same}) == 1
    assert {s.participant for s in specs if s.operator == "joystick"} == {"joystick-00",
                                                                          "joystick-01"}


def test_a_larger_random_study_keeps_the_smaller_ones_trials():
    base = load_scene()
    small = make_design(base, PourTask, "random:2", 2, ["bci"], seed=1)
    large = make_design(base, PourTask, "random:4", 2, ["bci"], seed=1)
    ctrl = [("direct", make_baseline("direct"))]
    keys = {(s.scene_id, s.participant, s.seed) for s in plan(ctrl, ["bci"], 1, 1, design=small)}
    keys_large = {(s.scene_id, s.participant, s.seed)
                  for s in plan(ctrl, ["bci"], 1, 1, design=large)}
    assert keys < keys_large
    assert small.fingerprint(base, 1) == large.fingerprint(base, 1)
