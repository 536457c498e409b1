"""phast eval: statistics, seeds, the streamed trials.csv, outputs and the command line."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from phast.baselines.direct import DirectController
from phast.cli import run_command
from phast.eval import (
    Columns,
    EvalError,
    EvalOptions,
    ResultStore,
    TrialSpec,
    plan,
    read_rows,
    run_eval,
    run_spec,
    summarize,
    trial_seed,
    wilson_interval,
)
from phast.tasks.pour import PourTask

ROOT = Path(__file__).resolve().parents[1]
POUR = str(ROOT / "activities" / "pour.xml")
PAPER = str(ROOT / "activities" / "pour_paper.xml")


# --- Wilson interval ---------------------------------------------------------------------------

@pytest.mark.parametrize(("k", "n", "lo", "hi"), [
    # (p + z²/2n ± z √(p(1−p)/n + z²/4n²)) / (1 + z²/n), z = 1.96, worked by hand
    (0, 10, 0.0, 0.2775),
    (5, 10, 0.2366, 0.7634),
    (8, 10, 0.4902, 0.9433),
    (10, 10, 0.7225, 1.0),
    (1, 1, 0.2065, 1.0),
    (95, 100, 0.8882, 0.9785),
    (30, 200, 0.1071, 0.2061),
])
def test_wilson_interval_hand_computed(k, n, lo, hi):
    a, b = wilson_interval(k, n)
    assert a == pytest.approx(lo, abs=5e-5)
    assert b == pytest.approx(hi, abs=5e-5)


def test_wilson_interval_edges():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert wilson_interval(0, 50)[0] == 0.0
    assert wilson_interval(50, 50)[1] == 1.0
    for bad in ((-1, 5), (6, 5), (1, -1)):
        with pytest.raises(ValueError):
            wilson_interval(*bad)


def _row(controller: str, operator: str, trial: int, success: bool, time_s: float,
         spilled: float = 0.0) -> dict:
    return {"controller": controller, "operator": operator, "trial": trial, "seed": trial,
            "success": success, "time_s": time_s, "poured_ml": 150.0 if success else 20.0,
            "spilled_ml": spilled, "left_bottle_ml": 160.0, "mode_switches": 2,
            "path_m": 1.0, "input_effort": 3.0, "no_phase_s": 0.0,
            "reason": "target reached" if success else "time limit"}


def test_summary_fields():
    rows = [_row("pour", "bci", 0, True, 20.0), _row("pour", "bci", 1, True, 30.0),
            _row("pour", "bci", 2, False, 60.0, spilled=16.0),
            _row("direct", "bci", 0, False, 60.0)]
    s = {(x["controller"], x["operator"]): x
         for x in summarize(rows, ["pour", "direct"], ["bci"], PourTask)}
    pour = s[("pour", "bci")]
    assert pour["trials"] == 3 and pour["successes"] == 2
    assert pour["success_rate"] == pytest.approx(2 / 3, abs=1e-4)
    assert pour["success_ci95"] == [round(x, 4) for x in wilson_interval(2, 3)]
    assert pour["median_time_s"] == 25.0  # successful trials only
    assert pour["median_time_all_s"] == 30.0
    assert pour["mean_spilled_ml"] == pytest.approx(16.0 / 3, abs=1e-3)
    assert pour["max_spill_pct"] == pytest.approx(10.0)
    assert pour["reasons"] == {"target reached": 2, "time limit": 1}
    assert s[("direct", "bci")]["median_time_s"] is None


# --- seeds -------------------------------------------------------------------------------------

def test_trial_seeds_are_derived_from_the_base_seed_and_index_only():
    seeds = [trial_seed(0, i) for i in range(100)]
    assert seeds == [trial_seed(0, i) for i in range(100)]
    assert len(set(seeds)) == 100
    assert not set(seeds) & {trial_seed(1, i) for i in range(100)}
    assert all(0 <= s < 2**31 for s in seeds)
    ctrl = DirectController()
    specs = plan([("a", ctrl), ("b", ctrl)], ["ideal", "bci"], 3, 5)
    for s in specs:
        assert s.seed == trial_seed(5, s.trial)
    # interleaved by trial index: every cell has its trial 0 before any cell has trial 1
    assert [s.trial for s in specs] == [0] * 4 + [1] * 4 + [2] * 4


# --- trials.csv --------------------------------------------------------------------------------

def _spec(seed: int = 1, operator: str = "ideal") -> TrialSpec:
    return TrialSpec("direct", operator, 0, seed, duration_s=1.0, policy=DirectController())


COLUMNS = Columns.for_task(PourTask)


def main(args: list[str]) -> int:
    return run_command(["eval", *args])


def test_the_columns_are_the_loops_and_the_tasks():
    assert COLUMNS.names == (
        "controller", "operator", "trial", "seed", "sim", "success", "reason", "time_s",
        "poured_ml", "spilled_ml", "left_bottle_ml", "spill_pct", "path_m", "mode_switches",
        "input_effort", "no_phase_s", "rejected_inputs", "held_ticks", "max_tilt_deg",
        "max_tilt_far_deg", "phase_time_s")


def test_rows_round_trip_through_the_csv(tmp_path):
    row = run_spec(_spec())
    with ResultStore(tmp_path / "t.csv", COLUMNS) as store:
        assert store.append(row)
        assert not store.append(row)  # a key is written once
    rows, dropped = read_rows(tmp_path / "t.csv", COLUMNS)
    assert dropped == 0 and rows == [row]
    with open(tmp_path / "t.csv", newline="") as f:
        assert tuple(next(csv.reader(f))) == COLUMNS.names


def test_a_cut_short_last_line_is_dropped_and_the_rest_kept(tmp_path):
    path = tmp_path / "t.csv"
    rows = [run_spec(_spec(seed)) for seed in (1, 2, 3)]
    with ResultStore(path, COLUMNS) as store:
        for r in rows:
            store.append(r)
    text = path.read_text()
    path.write_text(text[: len(text) - 25])  # the last write interrupted mid-line
    store = ResultStore(path, COLUMNS)
    assert store.dropped == 1
    assert store.rows == rows[:2]
    assert not store.has(("direct", "ideal", 3)) and store.has(("direct", "ideal", 2))
    assert path.read_text().endswith("\n") and path.read_text().count("\n") == 3


def test_a_foreign_csv_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "trials.csv").write_text("a,b\n1,2\n")
    with pytest.raises(EvalError, match="header"):
        run_eval(EvalOptions(trees=[], baselines=["direct"], operators=["ideal"], trials=1,
                             out=out, duration_s=1.0, figures=False, workers=1))


# --- a sweep end to end ----------------------------------------------------------------------

def test_tiny_sweep_writes_every_output(tmp_path, capsys):
    out = tmp_path / "ev"
    code = main(["--trees", POUR, PAPER, "--baselines", "direct,sct", "--operators", "ideal",
                 "--trials", "2", "--workers", "1", "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert [(s["controller"], s["operator"]) for s in summary] == [
        ("pour", "ideal"), ("pour_paper", "ideal"), ("direct", "ideal"), ("sct", "ideal")]
    for s in summary:
        assert s["trials"] == 2
        lo, hi = s["success_ci95"]
        assert 0.0 <= lo <= s["success_rate"] <= hi <= 1.0
        for key in ("median_time_s", "mean_spilled_ml"):
            assert key in s
    assert json.loads((out / "summary.json").read_text()) == summary
    rows, _ = read_rows(out / "trials.csv", COLUMNS)
    assert len(rows) == 8
    by = {(r["controller"], r["trial"]): r for r in rows}
    # the ideal operator pours with the corrected tree and not with the paper's
    assert by[("pour", 0)]["success"] and not by[("pour_paper", 0)]["success"]
    assert by[("direct", 0)]["mode_switches"] > 0 and by[("pour", 0)]["mode_switches"] == 0
    assert by[("pour", 0)]["seed"] == by[("direct", 0)]["seed"] == trial_seed(0, 0)
    for name in ("report.html", "authoring.json", "sweep.json", "success_rate.png",
                 "time_spill.png", "mode_switches.png", "phase_timeline.png"):
        assert (out / name).stat().st_size > 0, name
    authoring = json.loads((out / "authoring.json").read_text())
    assert authoring["pour"]["tree"]["total"] < authoring["pour"]["sct"]["total"]
    assert "Does PHAST help?" in (out / "report.html").read_text()
    # a rerun runs nothing and changes nothing
    before = (out / "trials.csv").read_text()
    assert main(["--trees", POUR, PAPER, "--baselines", "direct,sct", "--operators", "ideal",
                 "--trials", "2", "--workers", "1", "--out", str(out), "--no-figures"]) == 0
    assert "0 trials run, 8 already" in capsys.readouterr().out
    assert (out / "trials.csv").read_text() == before


def test_more_trials_later_adds_only_the_new_ones(tmp_path):
    opts = dict(trees=[], baselines=["direct"], operators=["ideal", "bci"], out=tmp_path,
                duration_s=1.0, figures=False, workers=1)
    first = run_eval(EvalOptions(trials=2, **opts))
    assert first.ran == 4
    second = run_eval(EvalOptions(trials=3, **opts))
    assert (second.ran, second.skipped) == (2, 4)
    rows, _ = read_rows(tmp_path / "trials.csv", COLUMNS)
    assert sorted((r["operator"], r["trial"]) for r in rows) == sorted(
        (o, i) for o in ("ideal", "bci") for i in range(3))


def test_results_of_another_setup_are_not_mixed(tmp_path):
    opts = dict(trees=[], baselines=["direct"], operators=["ideal"], trials=1, out=tmp_path,
                figures=False, workers=1)
    run_eval(EvalOptions(duration_s=1.0, **opts))
    with pytest.raises(EvalError, match="duration_s"):
        run_eval(EvalOptions(duration_s=2.0, **opts))


# --- command line errors -----------------------------------------------------------------------

@pytest.mark.parametrize("args", [
    ["--trials", "0"],
    ["--trials", "many"],
    ["--workers", "0"],
    ["--trees", "no/such/tree.xml"],
    ["--baselines", "direct,telepathy"],
    ["--operators", "nobody"],
    ["--sim", "unreal"],
    ["--scene", "no/such/scene.toml"],
    ["--rate", "-5"],
    ["--frobnicate"],
    ["--trees"],
])
def test_usage_errors_exit_2_with_a_message(args, tmp_path, capsys):
    try:
        code = main([*args, "--out", str(tmp_path / "o")])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert "phast eval: error:" in err
    assert "Traceback" not in err


def test_an_invalid_tree_exits_1(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text("<root BTCPP_format='4'><BehaviorTree ID='B'><Sequence/></BehaviorTree></root>")
    assert main(["--trees", str(bad), "--out", str(tmp_path / "o")]) == 1
    assert "not a valid PHAST tree" in capsys.readouterr().err


def test_phast_eval_is_a_command_of_phast():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "phast", "eval", "--trials", "0"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "--trials" in r.stderr and "Traceback" not in r.stderr
