"""Runs, signals, recordings and concurrent sweeps, tried as a careless or hostile user would:
every case runs ``phast`` in a subprocess with a memory limit (``RLIMIT_AS``) and a timeout,
and asserts the exit status, the message, no traceback, and that no input file changed
(docs/robustness.md, "Runs, signals and concurrent sweeps")."""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from phast.formats.recording import read_recording

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "activities" / "pour.xml"
MEMORY_BYTES = 3 << 30
"""The address space a hostile case may use (3 GiB; a trial needs well under 1)."""


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))


def _limits_fsize(max_bytes: int):
    def apply() -> None:
        _limits()
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails: EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (max_bytes, max_bytes))
    return apply


def phast(*args: str | Path, timeout: float = 180, cwd: Path | None = None,
          preexec=_limits) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run([sys.executable, "-m", "phast", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, preexec_fn=preexec, cwd=cwd,
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


def start(*args: str | Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "phast", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_limits, start_new_session=True)


def digest(*paths: Path) -> dict[str, str]:
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


@pytest.fixture
def inputs(tmp_path: Path) -> dict[str, Path]:
    tree = tmp_path / "tree.xml"
    shutil.copy(TREE, tree)
    scene = tmp_path / "scene.toml"
    shutil.copy(ROOT / "src" / "phast" / "data" / "default_scene.toml", scene)
    replay = tmp_path / "input.csv"
    replay.write_text("t,ux,uy,uz\n0,0.1,0,0\n0.5,0.2,0,0\n", encoding="utf-8")
    old = tmp_path / "old.mcap"
    old.write_bytes(b"precious bytes")
    return {"tree": tree, "scene": scene, "replay": replay, "old": old}


# --- outputs that must not be written -----------------------------------------------------

@pytest.mark.slow
def test_record_never_overwrites_an_input_or_an_existing_file(tmp_path, inputs):
    before = digest(*inputs.values())
    tree, scene, replay = inputs["tree"], inputs["scene"], inputs["replay"]
    hard = tmp_path / "hard.mcap"
    os.link(replay, hard)
    sym = tmp_path / "sym.mcap"
    sym.symlink_to(scene)
    base = ("run", tree, "--scene", scene, "--input", f"replay:{replay}", "--duration", "1")
    cases = [
        (inputs["old"], False, "exists; give --force"),
        (tree, True, "the tree"),
        (scene, True, "the scene"),
        (replay, True, "the replayed input"),
        (hard, True, "the replayed input"),  # a hard link to the replayed CSV
        (sym, True, "the scene"),  # a symbolic link to the scene
        (tmp_path, False, "is a directory"),
        (tmp_path / "no" / "such" / "dir.mcap", False, "does not exist"),
    ]
    for target, force, said in cases:
        proc = phast(*base, "--record", target, *(["--force"] if force else []), timeout=60)
        assert proc.returncode == 2, (target, proc.stderr)
        assert said in proc.stderr, (target, proc.stderr)
    assert digest(*inputs.values()) == before


def test_record_to_a_fifo_is_refused_without_blocking(tmp_path, inputs):
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    proc = phast("run", inputs["tree"], "--duration", "1", "--record", fifo, timeout=60)
    assert proc.returncode == 2 and "FIFO" in proc.stderr


@pytest.mark.slow
def test_force_overwrites_an_old_recording_with_a_readable_one(tmp_path, inputs):
    old = inputs["old"]
    proc = phast("run", inputs["tree"], "--duration", "1", "--record", old, "--force")
    assert proc.returncode == 0, proc.stderr
    assert read_recording(old).messages("/tree/status")


@pytest.mark.slow
def test_teleop_record_and_report_are_checked_before_a_device_opens(tmp_path, inputs):
    before = digest(*inputs.values())
    proc = phast("teleop", inputs["tree"], "--view", "none", "--record", inputs["old"],
                 timeout=60)
    assert proc.returncode == 2 and "--force" in proc.stderr
    proc = phast("teleop", inputs["tree"], "--view", "none", "--report", inputs["scene"],
                 timeout=60)
    assert proc.returncode == 2 and "not a directory" in proc.stderr
    assert digest(*inputs.values()) == before


@pytest.mark.slow
def test_report_and_out_directories_that_cannot_be_written(tmp_path, inputs):
    before = digest(*inputs.values())
    proc = phast("run", inputs["tree"], "--duration", "1", "--report", inputs["old"])
    assert proc.returncode == 2 and "not a directory" in proc.stderr
    proc = phast("run", inputs["tree"], "--duration", "1", "--report", "/proc/phast-report")
    assert proc.returncode == 2 and "cannot write there" in proc.stderr
    proc = phast("demo", "--fast", "--sim", "kinematic", "--out", inputs["old"])
    assert proc.returncode == 2 and "not a directory" in proc.stderr
    proc = phast("demo", "--fast", "--sim", "kinematic", "--out", "/proc/x")
    assert proc.returncode == 2 and "--out /proc/x" in proc.stderr
    proc = phast("eval", "--trials", "1", "--operators", "ideal", "--out", "/proc/x")
    assert proc.returncode == 2 and "--out /proc/x" in proc.stderr
    # a sweep whose scene lies in its output directory under a name it writes
    out = tmp_path / "sweep"
    out.mkdir()
    shutil.copy(inputs["scene"], out / "summary.json")
    proc = phast("eval", "--trials", "1", "--operators", "ideal", "--out", out,
                 "--scene", out / "summary.json")
    assert proc.returncode == 2 and "would overwrite the scene" in proc.stderr
    assert digest(*inputs.values()) == before


# --- write errors while the trial runs ------------------------------------------------------

@pytest.mark.parametrize("target", ["/dev/full", "/proc/version"])
@pytest.mark.slow
def test_a_recording_that_cannot_be_written_ends_the_trial_cleanly(target, inputs):
    proc = phast("run", inputs["tree"], "--duration", "2", "--record", target, timeout=60)
    assert proc.returncode == 1, proc.stderr
    assert "cannot write the recording" in proc.stderr and "robot held" in proc.stderr


@pytest.mark.slow
def test_a_disk_that_fills_mid_run_leaves_a_readable_file(tmp_path, inputs):
    """RLIMIT_FSIZE makes the disk 'full' after 40 KB: well into the trial."""
    path = tmp_path / "full.mcap"
    proc = phast("run", inputs["tree"], "--duration", "20", "--record", path,
                 preexec=_limits_fsize(40_000), timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "cannot write the recording" in proc.stderr and "File too large" in proc.stderr
    with open(path, "rb") as f:
        n = sum(1 for _ in make_reader(f).iter_messages())
    assert n > 0


# --- signals -------------------------------------------------------------------------------

def _recording_run(path: Path, *extra: str) -> subprocess.Popen[str]:
    proc = start("run", TREE, "--realtime", "--duration", "60", "--record", path, *extra)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # until the trial has been recording for a while
        if path.exists() and path.stat().st_size > 20_000:
            return proc
        time.sleep(0.2)
    proc.kill()
    raise AssertionError("the recording did not grow")


def _all_messages(path: Path) -> int:
    with open(path, "rb") as f:
        reader = make_reader(f)
        n = sum(1 for _ in reader.iter_messages())
    with open(path, "rb") as f:
        records = list(StreamReader(f).records)
    assert records and n > 0
    return n


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_close_the_recording(tmp_path, sig):
    path = tmp_path / "run.mcap"
    proc = _recording_run(path)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err
    assert f"stopped by {sig.name}" in err
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes  # the summary and footer exist
        n = sum(1 for _ in reader.iter_messages())
    assert n > 0
    assert not read_recording(path).truncated


@pytest.mark.slow
def test_a_second_sigterm_does_not_cut_the_closing_short(tmp_path):
    path = tmp_path / "run.mcap"
    proc = _recording_run(path)
    proc.send_signal(signal.SIGTERM)
    proc.send_signal(signal.SIGTERM)
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err
    with open(path, "rb") as f:
        assert make_reader(f).get_summary() is not None


@pytest.mark.slow
def test_sigkill_leaves_a_file_both_readers_read_to_its_last_commit(tmp_path):
    path = tmp_path / "run.mcap"
    proc = _recording_run(path)
    time.sleep(1.5)
    proc.kill()
    proc.communicate(timeout=30)
    n = _all_messages(path)
    rec = read_recording(path)
    assert rec.truncated and len(rec.messages("/tree/status")) > 100
    assert n >= len(rec.messages("/tree/status"))
    proc = phast("replay", path)
    assert proc.returncode == 0 and "cut short" in proc.stdout


# --- concurrent sweeps -------------------------------------------------------------------

@pytest.mark.slow
def test_a_second_sweep_on_the_same_directory_is_refused(tmp_path):
    out = tmp_path / "sweep"
    out.mkdir()
    # Held by another process (this one), as another machine's sweep would hold it.
    fd = os.open(out / ".phast-eval.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    os.write(fd, json.dumps({"pid": 4242, "host": "elsewhere", "started": "then"}).encode())
    try:
        proc = phast("eval", "--trials", "1", "--operators", "ideal", "--duration", "1",
                     "--workers", "1", "--out", out, "--no-figures")
        assert proc.returncode == 2
        assert "in use by another phast eval" in proc.stderr
        assert "pid 4242 on elsewhere" in proc.stderr
        assert not (out / "trials.csv").exists()
    finally:
        os.close(fd)
    # Released (even by a process that was killed): the directory can be used again.
    proc = phast("eval", "--trials", "1", "--operators", "ideal", "--duration", "1",
                 "--workers", "1", "--out", out, "--no-figures")
    assert proc.returncode == 0, proc.stderr


@pytest.mark.slow
def test_two_sweeps_at_once_and_doubled_rows_count_once(tmp_path):
    out = tmp_path / "sweep"
    # The reference engine and enough trials that the first sweep still runs when the second
    # starts (the batch engine would finish them before the second had imported).
    args = ("eval", "--trials", "400", "--operators", "ideal", "--duration", "5",
            "--engine", "reference", "--baselines", "", "--trees", TREE, "--workers", "1",
            "--out", out, "--no-figures")
    first = start(*args)
    deadline = time.monotonic() + 60
    while not (out / "trials.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    second = phast(*args, timeout=60)
    assert second.returncode == 2 and f"pid {first.pid}" in second.stderr
    first.wait(timeout=300)
    assert first.returncode == 0
    # trials.csv rows written twice (two sweeps before the lock existed): counted once
    csv_path = out / "trials.csv"
    lines = csv_path.read_text(encoding="utf-8").splitlines(keepends=True)
    csv_path.write_text("".join(lines + lines[1:11]), encoding="utf-8")
    proc = phast(*args, "--json", timeout=120)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert [s["trials"] for s in summary] == [400]
    assert len(csv_path.read_text(encoding="utf-8").splitlines()) == 401


# --- workers of a killed sweep ----------------------------------------------------------

def _kill_sweep_and_count_survivors(tmp_path: Path, *extra: str) -> tuple[int, int]:
    proc = start("eval", "--trials", "400", "--operators", "ideal", "--duration", "5",
                 "--out", tmp_path / "sweep", "--no-figures", *extra)
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    children: list[psutil.Process] = []
    while time.monotonic() < deadline:  # until trials are running in the workers
        children = parent.children(recursive=True)
        rows = tmp_path / "sweep" / "trials.csv"
        if len(children) >= 2 and rows.exists() and len(rows.read_text().splitlines()) > 2:
            break
        time.sleep(0.3)
    assert len(children) >= 2, "the workers did not start"
    proc.kill()  # SIGKILL, the parent only
    proc.wait(timeout=30)
    time.sleep(5)
    alive = [c for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
    for c in alive:  # leave nothing behind, whatever the assertion says
        c.kill()
    return len(children), len(alive)


@pytest.mark.slow
def test_sigkill_of_a_sweep_leaves_no_worker_alive(tmp_path):
    started, alive = _kill_sweep_and_count_survivors(tmp_path, "--workers", "2")
    assert started >= 2 and alive == 0


@pytest.mark.slow
def test_sigkill_of_a_sweep_on_a_local_dask_cluster_leaves_no_worker_alive(tmp_path):
    started, alive = _kill_sweep_and_count_survivors(tmp_path, "--dask", "local:2")
    assert started >= 2 and alive == 0


# --- huge and impossible sweeps -------------------------------------------------------------

@pytest.mark.slow
def test_a_billion_trials_stream_and_stop_on_sigterm(tmp_path):
    out = tmp_path / "sweep"
    proc = start("eval", "--trials", "1000000000", "--operators", "ideal", "--duration", "1",
                 "--baselines", "", "--trees", TREE, "--workers", "1", "--out", out,
                 "--no-figures")
    deadline = time.monotonic() + 90
    rows = out / "trials.csv"
    while time.monotonic() < deadline:
        if rows.exists() and len(rows.read_text().splitlines()) > 5:
            break
        time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "1000000000 trials to run" in err
    assert len(rows.read_text().splitlines()) > 5  # what finished is kept


@pytest.mark.parametrize("address,said", [
    ("not a url", "not a scheduler address"),
    ("tcp://127.0.0.1:1", "cannot reach the Dask scheduler"),
    ("local:0", "local:N"),
    ("http://example.org:80", "unknown protocol"),
])
@pytest.mark.slow
def test_a_bad_dask_address_is_a_clean_usage_error(tmp_path, address, said):
    t0 = time.monotonic()
    proc = phast("eval", "--trials", "1", "--operators", "ideal", "--duration", "1",
                 "--out", tmp_path / "sweep", "--dask", address, timeout=90)
    assert proc.returncode == 2 and said in proc.stderr
    assert "TimeoutError" not in proc.stderr
    assert time.monotonic() - t0 < 60  # no late scheduler timeout after the message


# --- recordings that are not recordings ----------------------------------------------------

@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "good.mcap"
    proc = phast("run", TREE, "--duration", "3", "--record", path)
    assert proc.returncode == 0
    return path


def _variants(good: bytes) -> dict[str, tuple[bytes, int, str]]:
    """Damaged files: their bytes, the exit status and what stderr says."""
    corrupt = bytearray(good)
    mid = len(good) // 2
    corrupt[mid:mid + 64] = bytes(b ^ 0xFF for b in corrupt[mid:mid + 64])
    header_only = good[:8 + 9 + int.from_bytes(good[9:17], "little")]
    return {
        "empty": (b"", 1, "empty file"),
        "random": (os.urandom(4096), 1, "not an MCAP file"),
        "magic": (good[:8], 1, "not a readable recording"),
        "header only": (header_only, 1, "not a readable recording"),
        "corrupt chunk": (bytes(corrupt), 1, "damaged at byte"),
        "cut in two": (good[: len(good) * 2 // 3], 0, "ends early"),
        "zeros after the magic": (good[:8] + bytes(4096), 1, "not a readable recording"),
    }


@pytest.mark.slow
def test_replay_says_where_a_file_breaks(tmp_path, recording):
    good = recording.read_bytes()
    for name, (data, code, said) in _variants(good).items():
        path = tmp_path / f"{name.replace(' ', '_')}.mcap"
        path.write_bytes(data)
        proc = phast("replay", path, timeout=60)
        assert proc.returncode == code, (name, proc.stderr)
        assert said in proc.stderr, (name, proc.stderr)
        assert path.read_bytes() == data  # read, never changed
    proc = phast("replay", tmp_path / "corrupt_chunk.mcap")
    assert "recovered" in proc.stderr and "ticks" in proc.stdout


@pytest.mark.slow
def test_replay_input_of_a_damaged_recording_is_a_clear_error(tmp_path, recording):
    good = recording.read_bytes()
    path = tmp_path / "bad.mcap"
    path.write_bytes(_variants(good)["corrupt chunk"][0])
    proc = phast("run", TREE, "--duration", "1", "--input", f"replay:{path}")
    assert proc.returncode == 1 and "damaged at byte" in proc.stderr


@pytest.mark.slow
def test_replay_streams_a_long_recording(tmp_path):
    """A 10-minute recording is summarised (and its input replayed) in bounded memory."""
    path = tmp_path / "long.mcap"
    still = tmp_path / "still.csv"
    still.write_text("t,ux,uy,uz\n0,0,0,0\n", encoding="utf-8")  # never done: all 600 s
    proc = phast("run", TREE, "--duration", "600", "--record", path, "--input",
                 f"replay:{still}", timeout=900)
    assert proc.returncode == 0, proc.stderr

    def small() -> None:
        cap = 1536 << 20  # 1.5 GiB of address space: the interpreter and its imports
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    proc = phast("replay", path, "--json", preexec=small, timeout=600)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["ticks"] > 50_000
