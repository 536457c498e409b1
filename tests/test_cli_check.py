"""``phast check`` and ``phast show`` on good and broken files (docs/design.md §6)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from phast.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

PHASE = ('<Sequence name="go"><Distance a="bottle" b="cup" op="lt" value="0.5"/>'
         '<ProjectToLine object="bottle" target="cup"/></Sequence>')


def tree(body: str, attrs: str = "") -> str:
    return (f'<?xml version="1.0"?>\n<root BTCPP_format="4"{attrs}>\n'
            f'  <BehaviorTree ID="T">\n{body}\n  </BehaviorTree>\n</root>\n')


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
]>
<root BTCPP_format="4"><BehaviorTree ID="T"><Fallback name="&lol4;"/></BehaviorTree></root>
"""

XXE = """<?xml version="1.0"?>
<!DOCTYPE root [<!ENTITY secret SYSTEM "file:///etc/passwd">]>
<root BTCPP_format="4"><BehaviorTree ID="T"><Fallback name="&secret;"/></BehaviorTree></root>
"""

CASES = {
    "four_levels": (tree('<Fallback><Sequence name="p"><Sequence name="inner">'
                         '<Direct object="bottle"/></Sequence><Direct object="bottle"/></Sequence>'
                         "</Fallback>"), "rule-3", "three levels", 4),
    "sequence_root": (tree(f"{PHASE}"), "rule-1", "must be a Fallback", 4),
    "decorator": (tree('<Fallback><Sequence name="p"><Inverter><Tilt object="bottle" op="lt" '
                       'value="3"/></Inverter><Direct object="bottle"/></Sequence></Fallback>'),
                  "rule-3", "decorator Inverter", 4),
    "decorator_as_phase": (tree(f"<Fallback><ForceSuccess>{PHASE}</ForceSuccess></Fallback>"),
                           "rule-2", "decorator ForceSuccess", 4),
    "unknown_id": (tree('<Fallback><Sequence name="p"><Distanse a="bottle" b="cup" op="lt" '
                        'value="1"/><Direct object="bottle"/></Sequence></Fallback>'),
                   "rule-5", "did you mean 'Distance'", 4),
    "missing_port": (tree('<Fallback><Sequence name="p"><Distance a="bottle" op="lt" value="1"/>'
                          '<Direct object="bottle"/></Sequence></Fallback>'),
                     "rule-6", "missing required port 'b'", 4),
    "undeclared_port": (tree('<Fallback><Sequence name="p"><Direct object="bottle" sped="0.1"/>'
                             "</Sequence></Fallback>"), "rule-6", "no port 'sped'", 4),
    "unparseable_port": (tree('<Fallback><Sequence name="p"><Direct object="bottle" '
                              'speed="fast"/></Sequence></Fallback>'),
                         "rule-6", "not a number", 4),
    "out_of_range_port": (tree('<Fallback><Sequence name="p"><Tilt object="bottle" op="lt" '
                               'value="270"/><Direct object="bottle"/></Sequence></Fallback>'),
                          "rule-6", "outside the allowed range [0, 180] deg", 4),
    "bad_op": (tree('<Fallback><Sequence name="p"><Tilt object="bottle" op="<=" '
                    'value="20"/><Direct object="bottle"/></Sequence></Fallback>'.replace(
                        'op="<="', 'op="lte"')), "rule-6", "expected one of lt, le, gt, ge", 4),
    "condition_after_scan": (tree('<Fallback><Sequence name="p"><Direct object="bottle"/>'
                                  '<Tilt object="bottle" op="lt" value="3"/></Sequence>'
                                  "</Fallback>"), "rule-4", "comes after SCAN", 4),
    "phase_without_scan": (tree('<Fallback><Sequence name="p"><Tilt object="bottle" op="lt" '
                                'value="3"/></Sequence></Fallback>'), "rule-4", "has no SCAN", 4),
    "duplicate_phase": (tree(f"<Fallback>{PHASE}{PHASE}</Fallback>"), "rule-7",
                        "used twice", 4),
    "subtree_cycle": ('<?xml version="1.0"?>\n<root BTCPP_format="4" main_tree_to_execute="A">\n'
                      '<BehaviorTree ID="A"><Fallback><SubTree ID="B"/></Fallback></BehaviorTree>\n'
                      '<BehaviorTree ID="B"><Fallback><SubTree ID="A"/></Fallback></BehaviorTree>\n'
                      "</root>\n", "subtree-cycle", "A -> B -> A", 4),
    "several_trees": ('<?xml version="1.0"?>\n<root BTCPP_format="4">\n'
                      f'<BehaviorTree ID="A"><Fallback>{PHASE}</Fallback></BehaviorTree>\n'
                      f'<BehaviorTree ID="B"><Fallback>{PHASE}</Fallback></BehaviorTree>\n</root>\n',
                      "main-tree", "no main_tree_to_execute", 2),
    "empty_file": ("", "xml", "empty", 0),
    "not_xml": ("phases:\n  - translate\n", "xml", "not well-formed", 1),
    "truncated_xml": (tree(f"<Fallback>{PHASE}")[:-30], "xml", "not well-formed", None),
    "billion_laughs": (BILLION_LAUGHS, "xml-security", "entity-expansion", 0),
    "external_entity": (XXE, "xml-security", "external", 0),
    "btcpp_v3": (tree(f"<Fallback>{PHASE}</Fallback>").replace('"4"', '"3"'), "format",
                 "v4", 2),
    "scripting_attr": (tree('<Fallback><Sequence name="p"><Direct object="bottle" '
                            '_skipIf="x &gt; 1"/></Sequence></Fallback>'), "rule-6",
                       "scripting", 4),
    "blackboard_ref": (tree('<Fallback><Sequence name="p"><Direct object="{obj}"/></Sequence>'
                            "</Fallback>"), "rule-6", "blackboard", 4),
    "leaf_under_root": (tree('<Fallback><Direct object="bottle"/></Fallback>'), "rule-2",
                        "directly under the root", 4),
    "missing_subtree": (tree('<Fallback><SubTree ID="Rotat"/></Fallback>'), "subtree",
                        "names no", 4),
    "wrong_kind": (tree('<Fallback><Sequence name="p"><Condition ID="Direct" object="bottle"/>'
                        "</Sequence></Fallback>"), "rule-3", "is a Action", 4),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_broken_file_is_located_and_exits_1(case, tmp_path):
    text, rule, fragment, line = CASES[case]
    path = tmp_path / f"{case}.xml"
    path.write_text(text)
    result = runner.invoke(app, ["check", str(path)])
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert f"[{rule}]" in result.output, result.output
    assert fragment in result.output, result.output
    assert str(path) in result.output
    if line is not None and line > 0:
        assert f"{path}:{line}:" in result.output, result.output
    data = json.loads(runner.invoke(app, ["check", "--json", str(path)]).output)
    assert data["valid"] is False
    assert data["errors"] and all({"line", "node", "message"} <= set(e) for e in data["errors"])


def test_shipped_trees_are_valid():
    files = [str(p) for p in sorted((ROOT / "activities").glob("*.xml"))]
    result = runner.invoke(app, ["check", *files])
    assert result.exit_code == 0, result.output
    data = json.loads(runner.invoke(app, ["check", "--json", *files]).output)
    assert [d["valid"] for d in data] == [True] * len(files)
    assert all(d["errors"] == [] for d in data)


def test_scene_names_are_checked(tmp_path):
    path = tmp_path / "t.xml"
    path.write_text(tree('<Fallback><Sequence name="p"><Distance a="bottle" b="mug" op="lt" '
                         'value="1"/><RotateAbout object="bottle" point="cap" target="cup"/>'
                         "</Sequence></Fallback>"))
    scene = ROOT / "src" / "phast" / "data" / "default_scene.toml"
    for args in (["check", "--scene", str(scene), str(path)], ["check", str(path)]):
        # without --scene (and no scene beside the tree), the default scene is the scene
        result = runner.invoke(app, args)
        assert result.exit_code == 1
        assert "'mug'" in result.output and "'cap'" in result.output


def test_usage_errors_exit_2(tmp_path):
    assert runner.invoke(app, ["check", str(tmp_path / "missing.xml")]).exit_code == 2
    assert runner.invoke(app, ["check", "--frobnicate", "x.xml"]).exit_code == 2
    assert runner.invoke(app, ["check", str(tmp_path)]).exit_code == 2
    bad_scene = tmp_path / "scene.toml"
    bad_scene.write_text("[cup]\nradius_m = 'wide'\n")
    r = runner.invoke(app, ["check", "--scene", str(bad_scene),
                            str(ROOT / "activities" / "pour.xml")])
    assert r.exit_code == 2


def test_show_lists_phases_conditions_and_scans():
    result = runner.invoke(app, ["show", str(ROOT / "activities" / "pour_paper.xml")])
    assert result.exit_code == 0
    out = result.output
    assert out.index("translate") < out.index("rotate_base") < out.index("rotate_neck")
    assert "Distance(bottle, cup) ≤ 0.5 m" in out
    assert "RotateAbout(object=bottle, point=neck" in out


@pytest.mark.slow
def test_no_traceback_in_a_real_process(tmp_path):
    """The installed command, not the test runner: user errors never print a traceback."""
    bad = tmp_path / "bad.xml"
    bad.write_text(BILLION_LAUGHS)
    for args, code in [(["check", str(bad)], 1), (["check", str(tmp_path / "nope.xml")], 2),
                       (["show", str(bad)], 1)]:
        proc = subprocess.run([sys.executable, "-m", "phast", *args], capture_output=True,
                              text=True, timeout=60)
        assert proc.returncode == code, proc.stderr
        assert "Traceback" not in proc.stdout + proc.stderr
