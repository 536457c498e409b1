"""``phast fmt``: canonical form, ``--check``, ``--stdout``, errors (docs/design.md §6)."""

from __future__ import annotations

from pathlib import Path

import pytest

from phast.cli import run_command

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "btcpp"
MESSY = ('<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4" main_tree_to_execute="T">'
         '<!-- keep me --><BehaviorTree ID="T"><Fallback name="r">\n\n\n     <Sequence name="go">'
         '<Direct object="bottle" _description="free"  />'
         '</Sequence></Fallback></BehaviorTree></root>')


def test_fmt_rewrites_into_canonical_form(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "messy.xml"
    path.write_text(MESSY)
    assert run_command(["fmt", "--check", str(path)]) == 1
    assert "would be reformatted" in capsys.readouterr().out
    assert path.read_text() == MESSY  # --check changes nothing
    assert run_command(["fmt", str(path)]) == 0
    text = path.read_text()
    assert text.splitlines()[:5] == [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<root BTCPP_format="4" main_tree_to_execute="T">',
        "  <!-- keep me -->",
        '  <BehaviorTree ID="T">',
        '    <Fallback name="r">']
    assert '      <Sequence name="go">' in text
    assert '        <Direct object="bottle" _description="free"/>' in text
    assert run_command(["fmt", "--check", str(path)]) == 0
    assert run_command(["check", str(path)]) == 0
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_fmt_stdout_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "messy.xml"
    path.write_text(MESSY)
    assert run_command(["fmt", "--stdout", str(path)]) == 0
    assert capsys.readouterr().out.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<root ')
    assert path.read_text() == MESSY


def test_shipped_and_editor_files_are_already_formatted() -> None:
    root = Path(__file__).resolve().parents[1]
    files = [*sorted((root / "activities").glob("*.xml")), *sorted(FIXTURES.glob("*.xml"))]
    assert run_command(["fmt", "--check", *map(str, files)]) == 0


def test_fmt_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text("<root><oops></root>")
    assert run_command(["fmt", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "bad.xml" in err and "not well-formed" in err and "Traceback" not in err
    assert bad.read_text() == "<root><oops></root>"
    assert run_command(["fmt", str(tmp_path / "missing.xml")]) == 2


def test_main_on_check_and_show(capsys: pytest.CaptureFixture[str]) -> None:
    two = str(FIXTURES / "two_trees.xml")
    assert run_command(["check", two]) == 1
    assert run_command(["check", two, "--main", "Careful"]) == 0
    assert "tree 'Careful'" in capsys.readouterr().out
    assert run_command(["show", two]) == 1
    assert run_command(["show", two, "--main", "Careful"]) == 0
    assert "move_slowly" in capsys.readouterr().out


def test_check_accepts_editor_files_and_locates_root_errors(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run_command(["check", str(FIXTURES / "groot2_style.xml")]) == 0
    root_skip = tmp_path / "skip.xml"
    root_skip.write_text(MESSY.replace('<Fallback name="r">', '<Fallback name="r" _skipIf="true">'))
    assert run_command(["check", "--json", str(root_skip)]) == 1
    out = capsys.readouterr().out
    assert '"node": "r"' in out and "_skipIf" in out and '"line": 2' in out


def test_run_main(tmp_path: Path) -> None:
    two = str(FIXTURES / "two_trees.xml")
    assert run_command(["run", two, "--duration", "0.1", "--main", "Careful", "--json"]) == 0
    assert run_command(["run", two, "--duration", "0.1"]) == 1
