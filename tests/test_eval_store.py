"""``trials.csv``: its columns, rows round-tripped, resumed after an interruption
(phast.eval.store)."""

from __future__ import annotations

import csv

import pytest

from phast.baselines.direct import DirectController
from phast.eval import Columns, EvalError, EvalOptions, ResultStore, TrialSpec, read_rows, run_eval, run_spec
from phast.tasks.pour import PourTask


def _spec(seed: int = 1, operator: str = "ideal") -> TrialSpec:
    return TrialSpec("direct", operator, 0, seed, duration_s=1.0, policy=DirectController())


COLUMNS = Columns.for_task(PourTask)


def test_the_columns_are_the_loops_and_the_tasks():
    assert COLUMNS.names == (
        "controller", "operator", "trial", "seed", "sim", "scene", "participant", "engine",
        "success", "reason", "time_s", "poured_ml", "spilled_ml", "left_bottle_ml", "spill_pct",
        "collision", "min_clearance_m", "path_m", "mode_switches", "mode_switch_s",
        "phase_transitions", "input_effort", "no_phase_s", "rejected_inputs", "held_ticks",
        "max_tilt_deg", "max_tilt_far_deg", "phase_time_s")


def test_rows_round_trip_through_the_csv(tmp_path):
    row = run_spec(_spec())
    with ResultStore(tmp_path / "t.csv", COLUMNS) as store:
        assert store.append(row)
        assert not store.append(row)  # a key is written once
    rows, dropped = read_rows(tmp_path / "t.csv", COLUMNS)
    assert dropped == 0 and rows == [row]
    with open(tmp_path / "t.csv", newline="") as f:
        assert tuple(next(csv.reader(f))) == COLUMNS.names


def test_a_batch_of_rows_is_written_at_once_and_keys_once(tmp_path):
    rows = [run_spec(_spec(seed)) for seed in (1, 2, 3)]
    with ResultStore(tmp_path / "t.csv", COLUMNS) as store:
        assert store.extend(rows[:2]) == 2
        assert store.extend(rows) == 1  # the first two are there already
    again, dropped = read_rows(tmp_path / "t.csv", COLUMNS)
    assert dropped == 0 and again == rows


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


def test_a_trial_written_twice_is_read_once_and_the_copy_dropped(tmp_path):
    a, b = run_spec(_spec(1)), run_spec(_spec(2))
    path = tmp_path / "t.csv"
    with ResultStore(path, COLUMNS) as store:
        store.append(a)
        store.append(b)
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join(lines + lines[1:] + lines[1:2]), encoding="utf-8")  # a, b, a, b, a
    rows, dropped = read_rows(path, COLUMNS)
    assert rows == [a, b] and dropped == 3
    store = ResultStore(path, COLUMNS)
    assert store.rows == [a, b] and store.dropped == 3
    assert path.read_text(encoding="utf-8").splitlines(keepends=True) == lines  # rewritten
