"""Units of work (phast.eval.work) and the two engines in a sweep: batches as the unit for
processes and Dask, which trials ran where, resuming a sweep cut inside a batch."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from phast.baselines.direct import DirectController
from phast.controller import TreeController
from phast.eval import Columns, EvalOptions, TrialSpec, plan, read_rows, run_eval
from phast.eval import sweep as sweep_module
from phast.eval.sweep import resolve_baselines, resolve_trees
from phast.eval.trials import BATCH, REFERENCE
from phast.eval.work import MAX_BATCH, MIN_BATCH, WorkUnit, batch_size, plan_units, run_unit
from phast.palette.conditions import Distance
from phast.palette.scans import ProjectToLine
from phast.tasks.pour import PourTask
from phast.tree import Phase, PhastTree

ROOT = Path(__file__).resolve().parents[1]
POUR = str(ROOT / "activities" / "pour.xml")
COLUMNS = Columns.for_task(PourTask)


class _Nearer(Distance):
    """A user's own condition type: the kernels do not run it."""


def _user_tree() -> TreeController:
    return TreeController(PhastTree("Mine", [
        Phase("go", [_Nearer("near", a="bottle", b="cup", op="le", value=0.5)],
              [ProjectToLine("to_cup", object="bottle", target="cup")]),
        Phase("rest", [], [ProjectToLine("idle", object="bottle", target="cup", speed=0.01)])]),
        name="mine")


def _controllers():
    trees = resolve_trees([POUR])
    return [(n, c) for n, c, _ in trees] + resolve_baselines(["direct", "sct"])


# --- planning -------------------------------------------------------------------------------

def test_batch_size_has_bounds():
    assert batch_size(10, 2) == MIN_BATCH
    assert batch_size(10**6, 2) == MAX_BATCH
    assert batch_size(800, 2) == 100


def test_batches_group_by_controller_and_take_turns():
    specs = plan(_controllers(), ["ideal", "bci"], 10, 0)  # 3 controllers × 2 × 10
    units = plan_units(specs, BATCH, size=8)
    assert all(u.engine == BATCH for u in units.units) and not units.fallbacks
    assert sum(len(u.specs) for u in units.units) == 60
    for u in units.units:
        assert len({s.controller for s in u.specs}) == 1
        assert len(u.specs) <= 8
    firsts = [u.specs[0].controller for u in units.units[:3]]
    assert sorted(firsts) == ["direct", "pour", "sct"]  # turns, not one controller after another
    order = [s.key for u in units.units if u.specs[0].controller == "pour" for s in u.specs]
    assert order == [s.key for s in specs if s.controller == "pour"]


def test_what_the_kernels_cannot_run_becomes_reference_units_with_the_reason():
    mine = _user_tree()
    specs = [TrialSpec("mine", "ideal", i, i, policy=mine) for i in range(3)]
    specs += [TrialSpec("direct", "ideal", 0, 0, sim="mujoco", policy=DirectController())]
    units = plan_units(specs, BATCH)
    assert [u.engine for u in units.units] == [REFERENCE] * 4
    assert sum(units.fallbacks.values()) == 4
    assert any("not a built-in node" in r for r in units.fallbacks)
    assert any("mujoco" in r for r in units.fallbacks)


def test_the_reference_engine_runs_one_trial_per_unit():
    specs = plan(_controllers(), ["ideal"], 2, 0)
    units = plan_units(specs, REFERENCE)
    assert [len(u.specs) for u in units.units] == [1] * len(specs)
    with pytest.raises(ValueError, match="unknown engine"):
        plan_units(specs, "gpu")
    with pytest.raises(ValueError, match="unknown engine"):
        WorkUnit("gpu", ())


def test_a_unit_runs_to_rows_that_say_where_they_ran():
    specs = plan(_controllers(), ["joystick"], 2, 4, duration_s=3.0)
    batch = run_unit(WorkUnit(BATCH, tuple(specs)))
    reference = [run_unit(WorkUnit(REFERENCE, (s,))).rows[0] for s in specs]
    assert [r["engine"] for r in batch.rows] == [BATCH] * len(specs)
    assert [r["engine"] for r in reference] == [REFERENCE] * len(specs)
    strip = [{k: v for k, v in r.items() if k != "engine"} for r in batch.rows]
    assert strip == [{k: v for k, v in r.items() if k != "engine"} for r in reference]


# --- sweeps ---------------------------------------------------------------------------------

def _opts(out: Path, **kw) -> EvalOptions:
    base = dict(trees=[POUR], baselines=["direct", "sct"], operators=["ideal", "bci", "space"],
                trials=4, seed=7, out=out, duration_s=8.0, figures=False, progress=False,
                workers=1)
    base.update(kw)
    return EvalOptions(**base)


def _lines_without_engine(path: Path) -> list[str]:
    rows, dropped = read_rows(path, COLUMNS)
    assert dropped == 0
    return sorted(json.dumps({k: v for k, v in r.items() if k != "engine"}, sort_keys=True)
                  for r in rows)


@pytest.mark.slow
def test_both_engines_give_the_same_sweep(tmp_path):
    batch = run_eval(_opts(tmp_path / "batch", batch_size=5))
    reference = run_eval(_opts(tmp_path / "reference", engine=REFERENCE))
    assert batch.engines == {BATCH: 36} and reference.engines == {REFERENCE: 36}
    assert _lines_without_engine(tmp_path / "batch" / "trials.csv") == \
        _lines_without_engine(tmp_path / "reference" / "trials.csv")
    for a, b in zip(batch.summary, reference.summary, strict=True):
        assert a.pop("engines") == {BATCH: a["trials"]}
        assert b.pop("engines") == {REFERENCE: b["trials"]}
        assert a == b
    meta = json.loads((tmp_path / "batch" / "sweep.json").read_text())
    assert meta["engine"] == BATCH and meta["trials_by_engine"] == {BATCH: 36}
    assert meta["reference_because"] == {}


@pytest.mark.slow
def test_a_sweep_says_which_trials_ran_where(tmp_path, monkeypatch, capsys):
    out = tmp_path / "mixed"
    real_resolve = sweep_module.resolve_trees

    def with_mine(paths, *args, **kwargs):
        return [*real_resolve(paths, *args, **kwargs), ("mine", _user_tree(), Path(POUR))]

    monkeypatch.setattr(sweep_module, "resolve_trees", with_mine)  # a user's tree too
    outcome = run_eval(_opts(out, figures=True, trials=2, operators=["ideal"]))
    rows, _ = read_rows(out / "trials.csv", COLUMNS)
    by = {(r["controller"], r["engine"]) for r in rows}
    assert by == {("pour", BATCH), ("direct", BATCH), ("sct", BATCH), ("mine", REFERENCE)}
    cells = {s["controller"]: s["engines"] for s in outcome.summary}
    assert cells["mine"] == {REFERENCE: 2} and cells["pour"] == {BATCH: 2}
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["trials_by_engine"] == {BATCH: 6, REFERENCE: 2}
    [(reason, n)] = meta["reference_because"].items()
    assert n == 2 and "not a built-in node" in reason
    page = (out / "report.html").read_text()
    assert "6 on the batch engine, 2 on the reference engine" in page
    assert "not a built-in node" in page


class _Stop(Exception):
    pass


def _interrupted(opts: EvalOptions, after_rows: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Run a sweep that is cut after ``after_rows`` rows were written — inside a batch."""
    real = sweep_module.execute_units

    def cut(units, on_result, **kw):
        written = 0

        def partial(unit, result):
            nonlocal written
            keep = max(0, after_rows - written)
            if keep < len(result.rows):
                on_result(unit, type(result)(result.rows[:keep], result.fallbacks))
                raise _Stop
            on_result(unit, result)
            written += len(result.rows)

        return real(units, partial, **kw)

    with monkeypatch.context() as m:
        m.setattr(sweep_module, "execute_units", cut)
        with pytest.raises(_Stop):
            run_eval(opts)


@pytest.mark.parametrize("after_rows", [0, 3, 5, 11, 23])
@pytest.mark.slow
def test_a_sweep_cut_inside_a_batch_resumes_without_lost_or_repeated_rows(tmp_path, after_rows,
                                                                         monkeypatch):
    out = tmp_path / "cut"
    _interrupted(_opts(out, batch_size=5), after_rows, monkeypatch)
    before, _ = read_rows(out / "trials.csv", COLUMNS)
    assert len(before) == after_rows
    resumed = run_eval(_opts(out, batch_size=7))
    assert resumed.skipped == after_rows and resumed.ran == 36 - after_rows
    after, dropped = read_rows(out / "trials.csv", COLUMNS)
    assert dropped == 0
    keys = [(r["controller"], r["operator"], r["seed"]) for r in after]
    assert len(keys) == len(set(keys)) == 36
    assert after[:after_rows] == before
    fresh = run_eval(_opts(tmp_path / "fresh"))
    assert sorted(map(str, after)) == sorted(map(str, fresh.rows))
    assert resumed.summary == fresh.summary


@pytest.mark.slow
def test_the_batch_engine_works_through_worker_processes(tmp_path):
    serial = run_eval(_opts(tmp_path / "one", workers=1, batch_size=4))
    pool = run_eval(_opts(tmp_path / "two", workers=2, batch_size=4))
    assert serial.engines == pool.engines == {BATCH: 36}
    assert sorted(map(str, serial.rows)) == sorted(map(str, pool.rows))
