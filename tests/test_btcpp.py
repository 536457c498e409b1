"""Reading and writing BT.CPP v4 tree files (docs/design.md §4)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from phast.formats.btcpp import dump_tree, load_tree, load_tree_string, read_tree
from phast.palette import PALETTE

HEAD = '<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4">\n'


def tree_xml(body: str, attrs: str = "") -> str:
    return (f'<?xml version="1.0"?>\n<root BTCPP_format="4"{attrs}>\n'
            f'<BehaviorTree ID="T">\n{body}\n</BehaviorTree>\n</root>\n')


PHASE = ('<Sequence name="go"><Distance a="bottle" b="cup" op="lt" value="0.5"/>'
         '<ProjectToLine object="bottle" target="cup"/></Sequence>')


def structure(tree):
    return [(p.name, [(c.ID, c.name, c.params) for c in p.conditions],
             [(s.ID, s.name, s.params) for s in p.scans]) for p in tree.phases]


@pytest.mark.parametrize("name", ["pour_paper.xml", "pour.xml"])
def test_round_trip(name, tmp_path):
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "activities" / name
    tree = read_tree(src)
    text = dump_tree(tree)
    out = tmp_path / name
    out.write_text(text)
    again = read_tree(out)
    assert structure(again) == structure(tree)
    assert again.name == tree.name and again.root_name == tree.root_name
    assert dump_tree(again) == text


def test_written_file_has_main_tree_and_full_model(pour_paper_path):
    root = ET.fromstring(dump_tree(read_tree(pour_paper_path)))
    assert root.get("BTCPP_format") == "4"
    assert root.get("main_tree_to_execute") == "PourPaper"
    model = root.find("TreeNodesModel")
    declared = {el.get("ID"): el for el in model}
    assert set(declared) == set(PALETTE.ids())
    assert declared["Distance"].tag == "Condition"
    assert declared["RotateAbout"].tag == "Action"
    ports = {p.get("name"): p for p in declared["RotateAbout"]}
    assert set(ports) == {p.name for p in PALETTE.get("RotateAbout").PORTS}
    assert ports["rate"].get("default") == "30"
    assert "deg/s" in ports["rate"].text


def test_compact_and_explicit_forms_are_equivalent():
    compact = load_tree_string(tree_xml(f"<Fallback>{PHASE}</Fallback>"))
    explicit = load_tree_string(tree_xml(
        '<Fallback><Sequence name="go">'
        '<Condition ID="Distance" a="bottle" b="cup" op="lt" value="0.5"/>'
        '<Action ID="ProjectToLine" object="bottle" target="cup"/>'
        "</Sequence></Fallback>"))
    assert compact.valid and explicit.valid
    assert structure(compact.tree) == structure(explicit.tree)


def test_reactive_forms_are_accepted():
    r = load_tree_string(tree_xml(f"<ReactiveFallback>{PHASE.replace('Sequence', 'ReactiveSequence')}"
                                  "</ReactiveFallback>"))
    assert r.valid, [d.format() for d in r.diagnostics]


def test_subtree_inlines_phases_from_an_include(tmp_path):
    (tmp_path / "phases.xml").write_text(HEAD + (
        '<BehaviorTree ID="Rotate"><Fallback>'
        '<Sequence name="tilt"><Tilt object="bottle" op="lt" value="90"/>'
        '<RotateAbout object="bottle" point="neck" target="cup"/></Sequence>'
        '</Fallback></BehaviorTree></root>'))
    main = tmp_path / "main.xml"
    main.write_text(HEAD.replace('format="4"', 'format="4" main_tree_to_execute="Main"') + (
        '<include path="phases.xml"/>'
        f'<BehaviorTree ID="Main"><Fallback>{PHASE}<SubTree ID="Rotate"/>'
        '<SubTree ID="Free"/></Fallback></BehaviorTree>'
        '<BehaviorTree ID="Free"><Sequence name="free"><Direct object="bottle"/></Sequence>'
        '</BehaviorTree></root>'))
    result = load_tree(main)
    assert result.valid, [d.format() for d in result.diagnostics]
    assert [p.name for p in result.tree.phases] == ["go", "tilt", "free"]
    assert result.tree.phases[1].source.endswith("phases.xml")


def test_partial_or_wrong_model_only_warns():
    xml = tree_xml(f"<Fallback>{PHASE}</Fallback>").replace("</root>", (
        '<TreeNodesModel><Condition ID="Distance"><input_port name="a"/>'
        '<input_port name="colour"/></Condition>'
        '<Action ID="Teleport"/><Condition ID="ProjectToLine"/></TreeNodesModel></root>'))
    r = load_tree_string(xml)
    assert r.valid
    messages = " ".join(d.message for d in r.warnings)
    assert "colour" in messages and "Teleport" in messages and "ProjectToLine" in messages


def test_defaults_are_not_written_and_values_are_exact(tmp_path):
    xml = tree_xml('<Fallback><Sequence name="p"><Distance a="bottle" b="cup" op="lt" '
                   'value="0.123456789"/><ProjectToLine object="bottle" target="cup"/>'
                   "</Sequence></Fallback>")
    tree = load_tree_string(xml).tree
    text = dump_tree(tree)
    assert 'value="0.123456789"' in text
    assert "speed=" not in text.split("<TreeNodesModel>")[0]


def broken(body: str, attrs: str = "") -> list:
    r = load_tree_string(tree_xml(body, attrs), file="t.xml")
    assert not r.valid
    assert r.errors
    return r.errors


def test_all_errors_are_reported_at_once():
    errors = broken('<Fallback><Sequence name="a"><Distanse a="bottle" b="cup" op="lt" value="1"/>'
                    '<Direct object="bottle"/></Sequence>'
                    '<Sequence name="a"><Direct object="bottle" speed="fast"/></Sequence>'
                    '<Sequence name="b"><Tilt object="bottle" op="lt" value="10"/></Sequence>'
                    "</Fallback>")
    rules = sorted(e.rule for e in errors)
    assert rules == ["rule-4", "rule-5", "rule-6"] or {"rule-5", "rule-6", "rule-4"} <= set(rules)
    assert all(e.file == "t.xml" and e.line > 0 for e in errors)


def test_duplicate_phase_names_found_when_phases_are_valid():
    errors = broken(f"<Fallback>{PHASE}{PHASE}</Fallback>")
    assert [e.rule for e in errors] == ["rule-7"]
    assert "'go'" in errors[0].message


def test_line_numbers_point_at_the_node():
    xml = tree_xml("<Fallback>\n<Sequence name=\"p\">\n<Direct object=\"bottle\"/>\n"
                   "<Tilt object=\"bottle\" op=\"lt\" value=\"4\"/>\n</Sequence>\n</Fallback>")
    r = load_tree_string(xml, file="t.xml")
    (err,) = r.errors
    assert err.rule == "rule-4" and err.line == 7 and err.node == "Tilt"
