"""What the command line says to a newcomer: the version, flags shown as flags, located XML
errors that name the tag left open, "did you mean" for a scene's names (phast.cli,
phast.formats.btcpp, phast.palette.base)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from phast.cli import run_command
from phast.cli.common import package_version
from phast.formats.btcpp import load_tree_string

ROOT = Path(__file__).resolve().parents[1]

UNCLOSED = """<root BTCPP_format="4">
  <BehaviorTree ID="T">
    <Fallback name="pour">
      <Sequence name="translate">
        <Distance name="near" a="bottle" b="cup" op="le" value="0.5">
        <Direct name="move" object="bottle"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
"""


def test_phast_version_prints_the_installed_version(capsys):
    assert run_command(["--version"]) == 0
    out = capsys.readouterr().out
    assert out == f"phast {package_version()}\n" and re.match(r"phast \d+\.\d+", out)


@pytest.mark.slow
def test_help_shows_flags_without_a_value_and_options_with_theirs():
    out = subprocess.run([sys.executable, "-m", "phast", "eval", "--help"], capture_output=True,
                         text=True, env={"COLUMNS": "120", "PATH": "/usr/bin:/bin"},
                         check=True).stdout
    assert "<bool>" not in out
    flag = next(ln for ln in out.splitlines() if "--json" in ln)
    assert "print the summary as JSON" in flag and "<" not in flag
    assert re.search(r"--trials\s+N", out)
    run = subprocess.run([sys.executable, "-m", "phast", "run", "--help"], capture_output=True,
                         text=True, env={"COLUMNS": "200", "PATH": "/usr/bin:/bin"},
                         check=True).stdout
    sim = next(ln for ln in run.splitlines() if ln.strip("│ ").startswith("--sim"))
    assert "kinematic, mujoco" in sim and "ros2" not in sim.split("(")[0]
    assert "--robot ros2 for an arm on a ROS 2 system" in " ".join(run.split())


def test_an_unclosed_tag_is_named_at_its_own_line():
    result = load_tree_string(UNCLOSED, "t.xml")
    (d,) = result.errors
    assert d.line == 5
    assert "<Distance name='near'> opened at line 5 is never closed" in d.message
    assert "</Sequence> at line 7 closes another element" in d.message
    assert "</Distance>" in d.hint and "/>" in d.hint
    cut = load_tree_string(UNCLOSED[:UNCLOSED.index("</Sequence>")], "t.xml")
    (d,) = cut.errors
    assert "opened at line" in d.message and "the file ends before it is closed" in d.message
    # other syntax errors keep the parser's words and line
    (d,) = load_tree_string('<root a="1></root>', "t.xml").errors
    assert d.message.startswith("not well-formed XML") and "never closed" not in d.message


def test_a_misspelt_object_gets_a_did_you_mean(tmp_path, capsys):
    path = tmp_path / "typo.xml"
    path.write_text((ROOT / "activities" / "pour.xml").read_text().replace('b="cup"', 'b="cpu"'))
    assert run_command(["check", str(path)]) == 1
    err = capsys.readouterr()
    text = err.out + err.err
    assert "names object 'cpu', which the scene does not have; did you mean 'cup'?" in text


def test_missed_deadlines_are_said_with_what_they_mean(capsys):
    assert run_command(["run", "direct", "--realtime", "--duration", "0.3"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if "real time:" in ln)
    assert re.search(r"real time: \d+ of 30 ticks \(\d+\.\d %\) missed their deadline "
                     r"\(started later than their slot of 10 ms", line)
