"""Hostile and careless files and input (docs/robustness.md, "Files and input").

Every case runs ``phast`` in a subprocess under an address-space limit (``RLIMIT_AS``) and a
timeout, and asserts the exit code, the message, that no traceback is printed and that no
input file changed. The cases are generated per class: special files in every reader,
SubTrees and includes that grow or nest without end, names a scene lacks, numbers out of
range, impossible scenes, replay rows that do not match their header, an object's distance to
itself, user text that would act on the terminal, and trees too large to analyse.
"""

from __future__ import annotations

import hashlib
import os
import re
import resource
import socket
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
POUR = ROOT / "activities" / "pour.xml"
SERVE_SCENE = ROOT / "activities" / "serve.toml"
CHOICE_SCENE = ROOT / "activities" / "pour_choice.toml"
DEFAULT_SCENE = ROOT / "src" / "phast" / "data" / "default_scene.toml"
LIMIT_MB = 1536
"""Address space for one command: phast with numpy, scipy and MuJoCo maps about 1 GiB."""
TIMEOUT_S = 120


def _limit(mb: int) -> Callable[[], None]:
    def apply() -> None:
        size = mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (size, size))
    return apply


def phast(*args: object, cwd: Path, limit_mb: int = LIMIT_MB,
          timeout: float = TIMEOUT_S) -> subprocess.CompletedProcess[str]:
    """``phast ARGS`` in a subprocess, bounded in memory and time."""
    env = {**os.environ, "COLUMNS": "200", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.run([sys.executable, "-m", "phast", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout,
                          preexec_fn=_limit(limit_mb), env=env, check=False)


def python(code: str, *, cwd: Path, limit_mb: int = LIMIT_MB) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True,
                          timeout=TIMEOUT_S, preexec_fn=_limit(limit_mb), check=False)


def hashes(root: Path) -> dict[str, str]:
    """The digest of every regular file under ``root``."""
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and not p.is_symlink():
            out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def assert_clean(res: subprocess.CompletedProcess[str], code: int, *needles: str) -> None:
    text = res.stdout + res.stderr
    assert res.returncode == code, text
    assert "Traceback" not in text, text
    for needle in needles:
        assert needle in text, (needle, text)


def tree_xml(body: str, extra: str = "", main: str = "Main") -> str:
    return (f'<root BTCPP_format="4" main_tree_to_execute="{main}">{extra}'
            f'<BehaviorTree ID="{main}"><Fallback name="root">{body}</Fallback>'
            "</BehaviorTree></root>")


PHASE = '<Sequence name="{name}"><Distance a="bottle" b="cup" op="gt" value="0.3"/>' \
        '<Direct object="bottle"/></Sequence>'


# --- special files -------------------------------------------------------------------------

@pytest.fixture
def specials(tmp_path: Path) -> Iterator[dict[str, Path]]:
    """Special files by kind: devices, a FIFO with no writer, a listening Unix socket, a
    directory."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    sock.listen(1)
    folder = tmp_path / "folder.xml"
    folder.mkdir()
    try:
        yield {"zero": Path("/dev/zero"), "urandom": Path("/dev/urandom"),
               "full": Path("/dev/full"), "fifo": fifo, "socket": sock_path, "dir": folder}
    finally:
        sock.close()


def _reader_args(reader: str, special: Path, tmp_path: Path) -> tuple[list[object], int]:
    """The command reading ``special`` as ``reader``, and the exit code it must give."""
    if reader == "include":
        tree = tmp_path / "inc.xml"
        tree.write_text(tree_xml(PHASE.format(name="p"), f'<include path="{special}"/>'))
        return ["check", tree], 1
    if reader == "tree":
        return ["check", special], 2
    if reader == "check-scene":
        return ["check", "--scene", special, POUR], 2
    if reader == "run-scene":
        return ["run", POUR, "--scene", special, "--duration", "0.1"], 2
    if reader == "eval-scene":
        return ["eval", "--trees", POUR, "--baselines", "", "--trials", "1", "--workers", "1",
                "--scene", special, "--out", tmp_path / "out", "--no-figures"], 2
    if reader == "replay-csv":
        return ["run", POUR, "--input", f"replay:{special}", "--duration", "0.1"], 2
    raise AssertionError(reader)


@pytest.mark.parametrize("kind", ["zero", "urandom", "fifo", "full", "socket", "dir"])
@pytest.mark.slow
def test_a_special_file_in_an_include_is_refused(specials, kind, tmp_path):
    args, code = _reader_args("include", specials[kind], tmp_path)
    before = hashes(tmp_path)
    res = phast(*args, cwd=tmp_path, timeout=60)
    assert_clean(res, code, "include")
    assert any(w in res.stdout for w in ("regular file", "directory")), res.stdout
    assert hashes(tmp_path) == before


@pytest.mark.parametrize("reader", ["tree", "check-scene", "run-scene", "eval-scene",
                                    "replay-csv"])
@pytest.mark.parametrize("kind", ["zero", "fifo", "socket"])
@pytest.mark.slow
def test_special_files_are_refused_by_every_reader(specials, reader, kind, tmp_path):
    args, code = _reader_args(reader, specials[kind], tmp_path)
    before = hashes(tmp_path)
    res = phast(*args, cwd=tmp_path, timeout=60)
    assert_clean(res, code, str(specials[kind]), "regular file")
    assert hashes(tmp_path) == before


@pytest.mark.parametrize("kind", ["zero", "fifo", "socket", "dir"])
@pytest.mark.slow
def test_a_device_config_or_robot_settings_that_is_a_special_file(specials, kind, tmp_path):
    path = specials[kind]
    code = f"""
from pathlib import Path
from phast.devices.config import load_device_config
from phast.devices.errors import MappingError
from phast.devices.registry import DEVICES
from phast.interop.ros2.config import Ros2ConfigError, load_ros2_settings
try:
    load_device_config(Path({str(path)!r}), DEVICES.get("gamepad"))
except MappingError as exc:
    print("device:", exc)
try:
    load_ros2_settings({str(path)!r})
except Ros2ConfigError as exc:
    print("ros2:", exc)
"""
    res = python(code, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("regular file") == 2, res.stdout


def test_a_file_over_the_size_limit_is_refused_without_reading_it(tmp_path):
    big = tmp_path / "big.xml"
    with open(big, "wb") as f:  # sparse: 64 MiB of nothing on disk
        f.truncate(64 * 1024 * 1024)
    res = phast("check", big, cwd=tmp_path, limit_mb=700, timeout=60)
    assert_clean(res, 1, "over the limit")


# --- SubTrees and includes that grow or nest without end -------------------------------------

def _doubling(levels: int, refs: int) -> str:
    """A few KB whose every level references the next ``refs`` times: refs**levels phases."""
    trees = []
    for k in range(levels):
        body = "".join(f'<SubTree ID="L{k + 1}"/>' for _ in range(refs))
        trees.append(f'<BehaviorTree ID="L{k}"><Fallback>{body}</Fallback></BehaviorTree>')
    trees.append(f'<BehaviorTree ID="L{levels}"><Fallback>{PHASE.format(name="leaf")}'
                 "</Fallback></BehaviorTree>")
    return f'<root BTCPP_format="4" main_tree_to_execute="L0">{"".join(trees)}</root>'


@pytest.mark.parametrize(("levels", "refs"), [(30, 2), (20, 3), (12, 7)])
@pytest.mark.slow
def test_exponential_subtree_inlining_is_bounded(tmp_path, levels, refs):
    path = tmp_path / "bomb.xml"
    path.write_text(_doubling(levels, refs))
    assert path.stat().st_size < 8000
    before = hashes(tmp_path)
    for command in ("check", "run"):
        res = phast(command, path, cwd=tmp_path, limit_mb=LIMIT_MB, timeout=60)
        assert_clean(res, 1, "bomb.xml:", "once its SubTrees are inlined")
    assert hashes(tmp_path) == before


@pytest.mark.parametrize("depth", [40, 490, 3000])
@pytest.mark.slow
def test_deeply_nested_subtrees_are_a_located_error(tmp_path, depth):
    trees = [f'<BehaviorTree ID="N{k}"><Fallback><SubTree ID="N{k + 1}"/></Fallback></BehaviorTree>'
             for k in range(depth)]
    trees.append(f'<BehaviorTree ID="N{depth}"><Fallback>{PHASE.format(name="p")}</Fallback>'
                 "</BehaviorTree>")
    path = tmp_path / "deep.xml"
    path.write_text(f'<root BTCPP_format="4" main_tree_to_execute="N0">{"".join(trees)}</root>')
    res = phast("check", path, cwd=tmp_path, timeout=60)
    assert_clean(res, 1, "deep.xml:", "nested deeper than")


@pytest.mark.parametrize("length", [40, 600])
@pytest.mark.slow
def test_chained_includes_are_a_located_error(tmp_path, length):
    for k in range(length):
        (tmp_path / f"c{k}.xml").write_text(
            f'<root BTCPP_format="4"><include path="c{k + 1}.xml"/></root>')
    (tmp_path / f"c{length}.xml").write_text(
        tree_xml(PHASE.format(name="p"), main="T"))
    before = hashes(tmp_path)
    res = phast("check", tmp_path / "c0.xml", cwd=tmp_path, timeout=60)
    assert_clean(res, 1, "<include>s nested deeper than")
    assert hashes(tmp_path) == before


def test_elements_nested_deeply_are_refused_by_fmt_too(tmp_path):
    path = tmp_path / "nest.xml"
    path.write_text('<root BTCPP_format="4">' + "<a>" * 5000 + "</a>" * 5000 + "</root>")
    before = hashes(tmp_path)
    res = phast("fmt", path, cwd=tmp_path, timeout=60)
    assert_clean(res, 1, "nested deeper than")
    assert hashes(tmp_path) == before


# --- names the scene lacks -------------------------------------------------------------------

NAME_CASES = {
    "object": ('target="cup"', 'target="dragon"', "'dragon'"),
    "keypoint": ('point="centre"', 'point="nose"', "'nose'"),
    "scan-on-cup": ('<ProjectToLine name="project_to_cup" object="bottle"',
                    '<ProjectToLine name="project_to_cup" object="cup"', "controlled object"),
    "scan-on-table": ('<ProjectToLine name="project_to_cup" object="bottle"',
                      '<ProjectToLine name="project_to_cup" object="table"', "'table'"),
    "condition-object": ('<Tilt name="tilted" object="bottle"', '<Tilt name="tilted" object="teapot"',
                         "'teapot'"),
}


@pytest.mark.parametrize("case", sorted(NAME_CASES))
@pytest.mark.slow
def test_names_the_scene_lacks_are_located_errors(tmp_path, case):
    old, new, needle = NAME_CASES[case]
    text = POUR.read_text()
    assert old in text
    path = tmp_path / "names.xml"
    path.write_text(text.replace(old, new, 1))
    before = hashes(tmp_path)
    res = phast("check", path, cwd=tmp_path)
    assert_clean(res, 1, "names.xml:", "[scene]", needle)
    res = phast("run", path, "--duration", "0.2", cwd=tmp_path)
    assert_clean(res, 1, "names.xml:", needle)
    assert hashes(tmp_path) == before


def test_a_path_the_scene_lacks_is_an_error_beside_its_scene(tmp_path):
    serve = (ROOT / "activities" / "serve.xml").read_text()
    assert 'path="route"' in serve
    (tmp_path / "serve.xml").write_text(serve.replace('path="route"', 'path="nowhere"'))
    (tmp_path / "serve.toml").write_text(SERVE_SCENE.read_text())
    res = phast("check", tmp_path / "serve.xml", cwd=tmp_path)
    assert_clean(res, 1, "'nowhere'")


# --- numbers ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("old", "new", "needle"), [
    ("time_limit_s = 60.0", "time_limit_s = " + "9" * 400, "time_limit_s"),
    ("time_limit_s = 60.0", "time_limit_s = -" + "9" * 5000, "not valid TOML"),
    ("radius_m = 0.04", "radius_m = " + "1" * 40, "radius_m"),
    ("time_limit_s = 60.0", "time_limit_s = 60.0\nx = " + "[" * 5000 + "]" * 5000, "TOML"),
])
@pytest.mark.slow
def test_numbers_too_large_in_a_scene(tmp_path, old, new, needle):
    text = DEFAULT_SCENE.read_text()
    assert old in text
    scene = tmp_path / "scene.toml"
    scene.write_text(text.replace(old, new, 1))
    before = hashes(tmp_path)
    res = phast("run", POUR, "--scene", scene, "--duration", "0.1", cwd=tmp_path)
    assert_clean(res, 1, "scene.toml", needle)
    assert hashes(tmp_path) == before


@pytest.mark.parametrize("args", [
    ("run", POUR, "--seed", "-5"),
    ("run", POUR, "--seed", str(2**40)),
    ("eval", "--seed", "-1", "--trials", "1"),
    ("demo", "--seed", "-3"),
    ("run", POUR, "--rate", "1e309"),
    ("run", POUR, "--duration", "nan"),
])
@pytest.mark.slow
def test_out_of_range_numbers_on_the_command_line_are_usage_errors(tmp_path, args):
    res = phast(*args, cwd=tmp_path, timeout=60)
    assert_clean(res, 2, "error")


@pytest.mark.parametrize("value", ["1_0", "+0.3", "0x1p-2", "0.3 m", "٣", "1e400", "nan"])
@pytest.mark.slow
def test_port_numbers_are_read_as_btcpp_reads_them(tmp_path, value):
    text = POUR.read_text()
    old = 'op="gt" value="0.30"'
    assert old in text
    path = tmp_path / "num.xml"
    path.write_text(text.replace(old, f'op="gt" value="{value}"'))
    res = phast("check", path, cwd=tmp_path)
    assert_clean(res, 1, "num.xml:", "rule-6", "value")


# --- impossible scenes -----------------------------------------------------------------------

POUR_SCENES = {
    "table-above-bottle": ("top_z_m = 0.0", "top_z_m = 0.5", "below the table top"),
    "bottle-inside-cup": ("position_m = [0.30, 0.38, 0.22]", "position_m = [0.55, -0.25, 0.12]",
                          "starts inside 'cup'"),
    "cup-under-bottle": ("position_m = [0.55, -0.25]", "position_m = [0.30, 0.38]",
                         "directly above 'cup'"),
    "cup-off-table": ("position_m = [0.55, -0.25]", "position_m = [0.55, -0.90]", "off the table"),
    "cup-outside-workspace": ("workspace_min_m = [-0.2, -0.8, 0.12]",
                              "workspace_min_m = [-0.2, -0.1, 0.12]", "outside the [safety] workspace"),
    "target-over-fill": ("target_ml = 150.0", "target_ml = 760.0", "more than the bottle holds"),
    "zero-fill": ("fill_ml = 750.0", "fill_ml = 0.0", "holds nothing"),
}


@pytest.mark.parametrize("case", sorted(POUR_SCENES))
@pytest.mark.slow
def test_impossible_pouring_scenes_name_file_and_key(tmp_path, case):
    old, new, needle = POUR_SCENES[case]
    text = DEFAULT_SCENE.read_text()
    assert old in text, case
    scene = tmp_path / "scene.toml"
    scene.write_text(text.replace(old, new, 1))
    before = hashes(tmp_path)
    res = phast("run", POUR, "--scene", scene, "--duration", "0.1", cwd=tmp_path)
    assert_clean(res, 1, "scene.toml", needle)
    assert "[" in res.stderr  # the key's table
    res = phast("check", "--scene", scene, POUR, cwd=tmp_path)
    assert "Traceback" not in res.stderr and res.returncode != 0 and needle in res.stderr
    assert hashes(tmp_path) == before


OTHER_SCENES = {
    "serve-path-outside-workspace": (SERVE_SCENE, "[0.60, 0.00, 0.21]", "[0.60, 0.00, 1.50]",
                                     "[paths.route] waypoints_m[3]"),
    "serve-tray-off-table": (SERVE_SCENE, "position_m = [0.66, -0.32]", "position_m = [0.66, -0.95]",
                             "[objects.tray] position_m"),
    "serve-empty-cup": (SERVE_SCENE, "fill_ml = 450.0", "fill_ml = 0.0", "fill_ml is 0"),
    "serve-cup-inside-vase": (SERVE_SCENE, "position_m = [0.68, 0.36, 0.13]",
                              "position_m = [0.73, 0.03, 0.13]", "starts inside 'vase'"),
}


@pytest.mark.parametrize("case", sorted(OTHER_SCENES))
@pytest.mark.slow
def test_impossible_scenes_of_other_tasks(tmp_path, case):
    source, old, new, needle = OTHER_SCENES[case]
    text = source.read_text()
    assert old in text, case
    scene = tmp_path / "scene.toml"
    scene.write_text(text.replace(old, new, 1))
    res = phast("run", ROOT / "activities" / "serve.xml", "--scene", scene, "--duration", "0.1",
                cwd=tmp_path)
    assert_clean(res, 1, "scene.toml", needle)


@pytest.mark.slow
def test_a_goal_of_pour_choice_off_the_table(tmp_path):
    text = CHOICE_SCENE.read_text()
    assert "position_m = [0.70, 0.40]" in text  # cup_c
    scene = tmp_path / "scene.toml"
    scene.write_text(text.replace("position_m = [0.70, 0.40]", "position_m = [0.70, 3.0]"))
    res = phast("run", ROOT / "activities" / "pour_choice.xml", "--scene", scene,
                "--duration", "0.1", cwd=tmp_path)
    assert_clean(res, 1, "scene.toml", "[objects.cup_c] position_m", "off the table")


# --- replay CSV ------------------------------------------------------------------------------

@pytest.mark.parametrize(("header", "row", "needle"), [
    ("t,ux,uy,uz", "0.1,0.5,0,0,0.9,0.9,0.9", "7 fields, but the header declares 4"),
    ("t,ux,uy,uz,wx,wy,wz", "0.1,0.5,0,0", "4 fields, but the header declares 7"),
    ("t,ux,uy,uz", "0.1,0.5", "2 fields"),
    ("t,ux,uy,uz", "0.1,1_0,0,0", "is not a number"),
    ("t,ux,uy,uz", "0x1,0,0,0", "is not a number"),
])
@pytest.mark.slow
def test_replay_rows_must_match_the_header(tmp_path, header, row, needle):
    csv = tmp_path / "in.csv"
    csv.write_text(f"{header}\n0.0,0,0,0{',0,0,0' if header.count(',') == 6 else ''}\n{row}\n")
    before = hashes(tmp_path)
    res = phast("run", POUR, "--input", f"replay:{csv}", "--duration", "0.5", cwd=tmp_path)
    assert_clean(res, 1, "in.csv:3:", needle)
    assert hashes(tmp_path) == before


@pytest.mark.slow
def test_a_large_replay_csv_is_read_in_about_its_size(tmp_path):
    """40 MB of samples: read as arrays of doubles, not a tuple a row (18 times the file)."""
    csv = tmp_path / "big.csv"
    row = "0.10000,0.25000,-0.50000\n"
    n = 40_000_000 // (len(row) + 10)
    with open(csv, "w") as f:
        f.write("t,ux,uy,uz\n")
        f.writelines(f"{k * 1e-4:.4f},{row}" for k in range(n))
    size_mb = csv.stat().st_size / 1e6
    code = f"""
import resource
from phast.inputs.replay import ReplaySource
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
source = ReplaySource.from_csv({str(csv)!r})
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(len(source.rows), before // 1024, after // 1024, source.rows[-1][0])
"""
    res = python(code, cwd=tmp_path, limit_mb=900)
    assert res.returncode == 0, res.stderr
    rows, before_mb, after_mb, _last = res.stdout.split()
    assert int(rows) == n
    assert int(after_mb) - int(before_mb) < 3 * size_mb, res.stdout


@pytest.mark.slow
def test_a_replay_csv_over_the_limit_is_refused(tmp_path):
    csv = tmp_path / "huge.csv"
    with open(csv, "wb") as f:
        f.write(b"t,ux,uy,uz\n")
        f.truncate(1024 * 1024 * 1024)  # 1 GiB, sparse
    res = phast("run", POUR, "--input", f"replay:{csv}", "--duration", "0.1", cwd=tmp_path,
                timeout=60)
    assert_clean(res, 1, "huge.csv", "over the limit")


# --- an object's distance to itself --------------------------------------------------------

@pytest.mark.parametrize("obj", ["bottle", "cup"])
@pytest.mark.slow
def test_a_distance_to_itself_warns_and_invents_no_witness(tmp_path, obj):
    path = tmp_path / "self.xml"
    path.write_text(POUR.read_text().replace('a="bottle" b="cup"', f'a="{obj}" b="{obj}"'))
    res = phast("check", path, cwd=tmp_path)
    assert_clean(res, 0, "[self-distance]", "always 0 m")
    assert re.search(rf"{obj} [0-9.]+ m from the {obj}", res.stdout) is None, res.stdout
    assert f"distance({obj},{obj}) ranges over [0, 0] m" in res.stdout


# --- user text on the terminal ---------------------------------------------------------------

@pytest.mark.parametrize(("name", "shown"), [
    ("far\u202emoc.txt", "far\\u202emoc.txt"),
    ("x\u2067y", "x\\u2067y"),
    ("a\u200fb", "a\\u200fb"),
    (":smile:", ":smile:"),
    ("[red]loud[/red]", "[red]loud[/red]"),
])
@pytest.mark.slow
def test_node_names_reach_the_terminal_as_written(tmp_path, name, shown):
    text = POUR.read_text().replace('name="far_from_cup"', f'name="{name}"')
    path = tmp_path / "names.xml"
    path.write_text(text, encoding="utf-8")
    bad = tmp_path / "bad.xml"  # the node's name in an error message
    bad.write_text(text.replace('op="gt" value="0.30"', 'op="gt" value="near"'), encoding="utf-8")
    for res, code in ((phast("show", path, cwd=tmp_path), 0), (phast("check", bad, cwd=tmp_path), 1)):
        assert_clean(res, code, shown)
        assert "😄" not in res.stdout and not any(ch in res.stdout for ch in "\u202e\u2067\u200f")


@pytest.mark.parametrize("folder", [":smile:", ":thumbs_up:", "[bold]x"])
@pytest.mark.slow
def test_paths_with_emoji_codes_and_markup_stay_as_written(tmp_path, folder):
    (tmp_path / folder).mkdir()
    path = tmp_path / folder / "t.xml"
    path.write_text(POUR.read_text())
    res = phast("check", path, cwd=tmp_path)
    assert res.returncode == 0
    assert f"{folder}/t.xml: ok" in res.stdout, res.stdout
    res = phast("check", tmp_path / folder / "missing.xml", cwd=tmp_path)
    assert_clean(res, 2, f"{folder}/missing.xml")


def test_file_contents_in_messages_are_escaped(tmp_path):
    csv = tmp_path / "in.csv"
    csv.write_text("t,ux,uy,\x1b[2Juz\u202e\n0,0,0,0\n")
    res = phast("run", POUR, "--input", f"replay:{csv}", cwd=tmp_path)
    assert_clean(res, 1, "\\x1b[2J", "\\u202e")
    assert "\x1b" not in res.stderr and "\u202e" not in res.stderr


# --- trees too large to analyse --------------------------------------------------------------

def _phases(n: int, features: int) -> str:
    out = []
    for i in range(n):
        conds = [f'<Distance a="bottle" b="cup" op="gt" value="{0.001 * i + 0.001:.3f}"/>']
        if features > 1:
            conds.append(f'<Tilt object="bottle" op="lt" value="{i % 170 + 1}"/>')
        if features > 2:
            conds.append(f'<Distance a="bottle" b="ee" op="lt" value="{0.002 * i + 0.001:.3f}"/>')
        out.append(f'<Sequence name="p{i}">{"".join(conds)}<Direct object="bottle"/></Sequence>')
    return "".join(out)


@pytest.mark.slow
def test_thirty_thousand_phases_are_a_located_error(tmp_path):
    path = tmp_path / "many.xml"
    path.write_text(tree_xml(_phases(30_000, 1)))
    assert path.stat().st_size < 4 * 1024 * 1024
    res = phast("check", path, cwd=tmp_path, timeout=60)
    assert_clean(res, 1, "many.xml:", "more than 1000 phases once its SubTrees are inlined")


def test_phases_split_over_subtrees_count_too(tmp_path):
    subs = "".join(f'<BehaviorTree ID="S{k}"><Fallback>{_phases(300, 1)}</Fallback></BehaviorTree>'
                   .replace('name="p', f'name="s{k}p') for k in range(4))
    body = "".join(f'<SubTree ID="S{k}"/>' for k in range(4))
    path = tmp_path / "split.xml"
    path.write_text(tree_xml(body, subs))
    res = phast("check", path, cwd=tmp_path, timeout=60)
    assert_clean(res, 1, "more than 1000 phases once its SubTrees are inlined")


@pytest.mark.slow
def test_the_coverage_of_a_fragmenting_tree_is_bounded(tmp_path):
    path = tmp_path / "frag.xml"
    path.write_text(tree_xml(_phases(1000, 3)))
    res = phast("check", path, cwd=tmp_path, timeout=90)
    assert_clean(res, 0, "[coverage-skipped]", "ok, tree")
