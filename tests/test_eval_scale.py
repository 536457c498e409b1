"""phast eval at scale: the same rows in one process, in worker processes and on a Dask
cluster; a sweep killed mid-way resumes without losing or repeating trials."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from phast.eval import Columns, EvalOptions, read_rows, run_eval
from phast.tasks.pour import PourTask

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = Columns.for_task(PourTask)
POUR = str(ROOT / "activities" / "pour.xml")


def _sorted_lines(path: Path) -> list[str]:
    header, *rows = path.read_text().splitlines()
    return [header, *sorted(rows)]


def _opts(out: Path, **kw) -> EvalOptions:
    base = dict(trees=[POUR], baselines=["direct", "sct"], operators=["ideal", "bci"],
                trials=2, seed=11, out=out, duration_s=6.0, figures=False, progress=False)
    base.update(kw)
    return EvalOptions(**base)


@pytest.mark.slow
def test_same_rows_in_process_in_workers_and_on_dask(tmp_path):
    distributed = pytest.importorskip("distributed")
    serial = run_eval(_opts(tmp_path / "serial", workers=1))
    pool = run_eval(_opts(tmp_path / "pool", workers=2))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        on_dask = run_eval(_opts(tmp_path / "dask", dask=cluster.scheduler_address))
    assert serial.ran == pool.ran == on_dask.ran == 12
    reference = _sorted_lines(tmp_path / "serial" / "trials.csv")
    assert len(reference) == 13
    assert _sorted_lines(tmp_path / "pool" / "trials.csv") == reference
    assert _sorted_lines(tmp_path / "dask" / "trials.csv") == reference
    assert serial.summary == pool.summary == on_dask.summary


def test_an_unreachable_scheduler_is_a_usage_error(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    from phast.cli import run_command
    from phast.eval import executors

    monkeypatch.setattr(executors, "DASK_CONNECT_TIMEOUT_S", 1.0)

    code = run_command(["eval", "--trees", POUR, "--operators", "ideal", "--trials", "1",
                        "--duration", "1", "--out", str(tmp_path), "--dask",
                        "tcp://127.0.0.1:9", "--no-figures"])
    assert code == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


def _count_rows(path: Path) -> int:
    try:
        return max(0, path.read_text().count("\n") - 1)
    except FileNotFoundError:
        return 0


@pytest.mark.slow
def test_a_killed_sweep_resumes_without_lost_or_repeated_trials(tmp_path):
    out = tmp_path / "killed"
    args = ["--trees", POUR, "--baselines", "direct", "--operators", "ideal", "bci", "tremor",
            "--trials", "8", "--seed", "3", "--duration", "10", "--workers", "1",
            "--no-figures", "--out"]
    code = ("import sys; from phast.cli import run_command; "
            "sys.exit(run_command(['eval', *sys.argv[1:]]))")
    log = tmp_path / "stderr.txt"
    with open(log, "w") as err:
        proc = subprocess.Popen([sys.executable, "-c", code, *args, str(out)],
                                stdout=subprocess.DEVNULL, stderr=err)
    csv_path = out / "trials.csv"
    deadline = time.monotonic() + 120.0
    while _count_rows(csv_path) < 5 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, \
        f"the sweep ended before it could be killed: {log.read_text()[-2000:]}"
    before, _ = read_rows(csv_path, COLUMNS)
    assert 5 <= len(before) < 48
    resumed = run_eval(EvalOptions(trees=[POUR], baselines=["direct"],
                                   operators=["ideal", "bci", "tremor"], trials=8, seed=3,
                                   duration_s=10.0, workers=1, out=out, figures=False,
                                   progress=False))
    assert resumed.skipped == len(before) and resumed.ran == 48 - len(before)
    after, dropped = read_rows(csv_path, COLUMNS)
    assert dropped == 0
    keys = [(r["controller"], r["operator"], r["seed"]) for r in after]
    assert len(keys) == len(set(keys)) == 48
    assert after[: len(before)] == before  # finished trials kept as they were
    # ... and the whole equals a sweep that was never interrupted
    fresh = run_eval(EvalOptions(trees=[POUR], baselines=["direct"],
                                 operators=["ideal", "bci", "tremor"], trials=8, seed=3,
                                 duration_s=10.0, workers=2, out=tmp_path / "fresh",
                                 figures=False, progress=False))
    assert _sorted_lines(csv_path) == _sorted_lines(tmp_path / "fresh" / "trials.csv")
    assert resumed.summary == fresh.summary


@pytest.mark.slow
def test_a_terminated_parallel_sweep_stops_cleanly_and_resumes(tmp_path):
    """SIGTERM (like Ctrl-C) stops the worker processes and keeps every finished trial."""
    out = tmp_path / "stopped"
    args = ["--trees", POUR, "--baselines", "direct", "--operators", "ideal", "bci",
            "--trials", "40", "--seed", "5", "--duration", "10", "--workers", "2",
            "--no-figures", "--out", str(out)]
    code = ("import sys\nfrom phast.cli import run_command\n"
            "if __name__ == '__main__':\n    sys.exit(run_command(['eval', *sys.argv[1:]]))\n")
    script = tmp_path / "run_eval.py"
    script.write_text(code)
    proc = subprocess.Popen([sys.executable, str(script), *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120.0
    while _count_rows(out / "trials.csv") < 3 and proc.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    before, _ = read_rows(out / "trials.csv", COLUMNS)
    assert 3 <= len(before) < 160
    resumed = run_eval(EvalOptions(trees=[POUR], baselines=["direct"], operators=["ideal", "bci"],
                                   trials=40, seed=5, duration_s=10.0, workers=1, out=out,
                                   figures=False, progress=False))
    assert resumed.ran + resumed.skipped == 160 and resumed.skipped == len(before)
    after, _ = read_rows(out / "trials.csv", COLUMNS)
    assert len({(r["controller"], r["operator"], r["seed"]) for r in after}) == len(after) == 160
