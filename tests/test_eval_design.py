"""The study's design: every controller meets the same scenes, participants and seeds."""

from __future__ import annotations

from pathlib import Path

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


@pytest.mark.slow
def test_a_small_study_writes_its_comparisons_and_page_with_the_hypotheses_first(tmp_path):
    import json

    from phast.eval.outcome import EvalOptions
    from phast.eval.sweep import EvalError, run_eval

    out = tmp_path / "study"
    with pytest.raises(EvalError, match="baseline 'sct' cannot run in scene random:0"):
        run_eval(EvalOptions(trees=[], baselines=["sct"], operators=["ideal"], trials=1,
                             scenes="random:2", workers=1, out=tmp_path / "sct"))
    root = Path(__file__).resolve().parents[1]
    opts = EvalOptions(trees=[str(root / "activities" / "pour_any.xml")], baselines=["direct"],
                       operators=["ideal", "bci"], trials=1, scenes="random:2", participants=2,
                       workers=1, out=out, progress=False)
    outcome = run_eval(opts)
    assert len(outcome.rows) == 2 * 2 * 2 * 2  # scenes × participants × controllers × ops
    comps = json.loads((out / "comparisons.json").read_text())
    assert [(c["a"], c["b"], c["operator"]) for c in comps] == [
        ("pour_any", "direct", "ideal"), ("pour_any", "direct", "bci")]
    for c in comps:
        assert set(c) >= {"a", "b", "operator", "n_pairs", "only_a", "only_b", "diff",
                          "diff_ci95", "p", "p_holm"}
        assert c["n_pairs"] == 4 and c["p_holm"] >= c["p"]
    page = (out / "study.md").read_text()
    assert page.index("## Hypotheses") < page.index("## Main table")
    assert "H1." in page and (out / "headline.png").exists()
    rows = (out / "trials.csv").read_text().splitlines()
    assert rows[0].split(",")[5:7] == ["scene", "participant"]
    # resumable: running it again runs nothing and keeps the rows
    again = run_eval(opts)
    assert again.ran == 0 and len(again.rows) == len(outcome.rows)
