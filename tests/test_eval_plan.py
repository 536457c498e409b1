"""What a sweep says it will do before it starts (phast.eval.plan, phast.cli.study)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from phast.baselines.direct import DirectController
from phast.cli import run_command
from phast.eval import EvalOptions, plan, run_eval
from phast.eval.lock import LOCK_NAME
from phast.eval.outcome import DEFAULT_TRIALS, STUDY_TRIALS, default_trials
from phast.eval.plan import TRIALS_PER_MIN, SweepPlan, engine_counts, estimate_s

ROOT = Path(__file__).resolve().parents[1]
POUR_ANY = str(ROOT / "activities" / "pour_any.xml")


def test_trials_default_to_one_repetition_in_a_study_and_to_a_hundred_otherwise():
    assert default_trials("default", None) == DEFAULT_TRIALS == 100
    assert default_trials("random:6", None) == STUDY_TRIALS == 1
    assert default_trials("default", 2) == 1
    assert default_trials("random:6", 2) == 1


def test_the_plan_says_the_multiplication_the_engines_with_reasons_and_a_time():
    p = SweepPlan(trials=1, controllers=("pour_any", "direct", "blend"),
                  operators=("bci", "joystick"), total=72, scenes=6, participants=2,
                  engines={"batch": 48, "reference": 24},
                  reasons={"the tree has a user's node": 24}, workers=2, estimate_s=20.0)
    text = p.text()
    assert text.splitlines()[0] == ("plan: 6 scenes × 2 participants per operator × 1 "
                                    "repetition = 12 trials per controller and operator")
    assert ("× 3 controllers (pour_any, direct, blend) × 2 operators (bci, joystick) = 72 "
            "trials") in text
    assert "48 on the batch engine" in text and "24 on the reference engine" in text
    assert "24 because the tree has a user's node" in text
    assert "rough time: under a minute on 2 workers" in text
    assert "compile the batch kernels" in text
    one = SweepPlan(trials=100, controllers=("pour",), operators=("ideal",), total=100,
                    engine="reference", engines={"reference": 100}, estimate_s=600)
    assert one.text().splitlines()[0] == "plan: 100 trials per controller and operator"
    assert "(asked for with --engine reference)" in one.text()
    assert "about 10 min" in one.text() and "compile" not in one.text()


def test_the_rough_time_scales_the_measured_rates_to_the_trial_length_and_workers():
    full = estimate_s({"reference": 228}, 6000, 1)
    assert full == pytest.approx(60.0 * 228 / TRIALS_PER_MIN["reference"])
    assert estimate_s({"reference": 228}, 3000, 1) == pytest.approx(full / 2)
    assert estimate_s({"reference": 228}, 6000, 2) == pytest.approx(full / 2)
    assert estimate_s({"batch": 1000, "reference": 1000}, 6000, 1) > \
        estimate_s({"reference": 1000}, 6000, 1)


def test_engine_counts_ask_support_once_for_a_spec_of_every_cell():
    ctrl, other = DirectController(), DirectController()
    cells = [(s, 5) for s in plan([("a", ctrl), ("b", other)], ["ideal", "bci"], 1, 0)]
    cells[0] = (cells[0][0], 0)  # a cell already done is not asked about
    asked = []

    def support(batch):
        asked.append(list(batch))
        return ["a reason" if s.controller == "b" else None for s in batch]

    engines, reasons = engine_counts(cells, "batch", support)
    assert engines == {"batch": 5, "reference": 10}
    assert reasons == {"a reason": 10}
    assert len(asked) == 1 and len(asked[0]) == 3  # one call, a spec per cell to run
    assert engine_counts(cells, "reference") == ({"reference": 15}, {})


def test_a_billion_trials_are_planned_without_going_through_them(tmp_path):
    seen: list[SweepPlan] = []

    def never(spec):
        raise AssertionError("no trial runs: the plan stops the sweep first")

    def stop(plan: SweepPlan) -> None:
        seen.append(plan)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_eval(EvalOptions(trees=[], baselines=["direct"], operators=["ideal", "bci"],
                             trials=1_000_000_000, workers=1, out=tmp_path / "ev",
                             figures=False, progress=False, on_plan=stop, trial_fn=never))
    assert seen[0].total == 2_000_000_000 and seen[0].engines == {"reference": 2_000_000_000}


def test_a_sweep_hands_its_plan_over_before_the_first_trial_and_leaves_no_lock(tmp_path):
    seen: list[SweepPlan] = []
    ran_before_plan: list[int] = []

    def trial_fn(spec):
        ran_before_plan.append(len(seen))
        from phast.eval.trials import run_spec
        return run_spec(spec)

    out = tmp_path / "ev"
    outcome = run_eval(EvalOptions(trees=[], baselines=["direct"], operators=["ideal"],
                                   trials=2, workers=1, out=out, figures=False,
                                   progress=False, on_plan=seen.append, trial_fn=trial_fn))
    assert len(seen) == 1 and outcome.plan is seen[0]
    assert ran_before_plan == [1, 1]
    assert seen[0].total == 2 and seen[0].engines == {"reference": 2}
    assert not (out / LOCK_NAME).exists()
    # resumed: the plan says what is there already
    seen.clear()
    run_eval(EvalOptions(trees=[], baselines=["direct"], operators=["ideal"], trials=3,
                         workers=1, out=out, figures=False, progress=False,
                         on_plan=seen.append))
    assert seen[0].already == 2 and sum(seen[0].engines.values()) == 1
    assert "2 already in the results: 1 to run" in seen[0].text()


def test_the_study_command_prints_its_plan_before_any_progress(tmp_path, capsys):
    out = tmp_path / "st"
    code = run_command(["eval", "--scenes", "random:2", "--participants", "1", "--operators",
                        "ideal", "--trees", POUR_ANY, "--baselines", "direct", "--workers",
                        "1", "--no-figures", "--out", str(out)])
    assert code == 0
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert lines[0].startswith("plan: 2 scenes × 1 participant per operator × 1 repetition")
    assert "= 4 trials" in lines[1]
    assert any(" on the batch engine" in ln for ln in lines[:6])
    assert "4 trials run" in captured.out
    assert not (out / LOCK_NAME).exists()
    # --json keeps standard output for the summary: the plan goes to standard error
    code = run_command(["eval", "--scenes", "random:2", "--participants", "1", "--operators",
                        "ideal", "--trees", POUR_ANY, "--baselines", "direct", "--workers",
                        "1", "--no-figures", "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0 and json.loads(captured.out)
    assert captured.err.startswith("plan: ")


@pytest.mark.slow
def test_the_newcomers_study_runs_72_trials_after_saying_so(tmp_path, capsys):
    out = tmp_path / "newcomer"
    code = run_command(["eval", "--scenes", "random:6", "--participants", "2", "--operators",
                        "bci", "joystick", "--trees", POUR_ANY,
                        "--baselines", "direct,blend", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert text.startswith("plan: 6 scenes × 2 participants per operator × 1 repetition = 12 "
                           "trials per controller and operator\n")
    assert "= 72 trials" in text.splitlines()[1]
    assert "72 trials run" in text
    assert len((out / "trials.csv").read_text().splitlines()) == 73
    assert not (out / LOCK_NAME).exists()
    assert "report:" in text and str(out / "report.html") in text


@pytest.mark.parametrize("live", [False, True])
def test_the_progress_display_shows_the_kernels_loading_as_a_step_of_its_own(live):
    import io

    from phast.eval.executors import ProgressView

    stream = io.StringIO()
    with ProgressView(2, live=live, stream=stream) as view:
        with view.stage("loading the batch kernels (compiled on a first run: up to a minute)"):
            pass
        view.update({"success": True})
        view.update({"success": False})
    text = stream.getvalue()
    assert "loading the batch kernels" in text
    assert view.count == 2 and view.successes == 1
    if not live:
        lines = text.splitlines()
        assert lines[0] == "eval: 2 trials to run"
        assert lines[1].startswith("eval: loading the batch kernels") and \
            lines[2].startswith("eval: ready after ")
        assert lines[-1].startswith("eval: 2/2 trials (100 %)")
