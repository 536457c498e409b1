"""phast eval: seeds, sweeps end to end, the command line (phast.eval.sweep, phast.cli.study)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from phast.baselines.direct import DirectController
from phast.cli import run_command
from phast.eval import (
    Columns,
    EvalError,
    EvalOptions,
    plan,
    read_rows,
    run_eval,
    trial_seed,
)
from phast.tasks.pour import PourTask

ROOT = Path(__file__).resolve().parents[1]
POUR = str(ROOT / "activities" / "pour.xml")
PAPER = str(ROOT / "activities" / "pour_paper.xml")


COLUMNS = Columns.for_task(PourTask)


def main(args: list[str]) -> int:
    return run_command(["eval", *args])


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


# --- a sweep end to end ----------------------------------------------------------------------

@pytest.mark.slow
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
    ["--engine", "gpu"],
    ["--batch-size", "0"],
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


def test_a_controller_that_does_not_fit_the_scene_is_refused_before_any_trial(tmp_path, capsys):
    out = tmp_path / "o"
    code = main(["--scene", str(ROOT / "activities" / "pour_choice.toml"), "--trees",
                 str(ROOT / "activities" / "pour_choice.xml"), "--baselines", "direct,sct",
                 "--trials", "1", "--workers", "1", "--out", str(out), "--no-figures"])
    assert code == 1
    err = capsys.readouterr().err
    assert "sct cannot run in the scene" in err and "'cup'" in err
    assert "Traceback" not in err
    assert not (out / "trials.csv").exists()
