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


# --- BT.CPP fidelity: metadata, the root's attributes, --main --------------------------------

FIXTURES = __import__("pathlib").Path(__file__).resolve().parent / "fixtures" / "btcpp"


@pytest.mark.parametrize("attrs", [
    '_uid="4"', '_fullpath="Sub::4"', '_description="a sub tree"', '_autoremap="true"',
    '_uid="4" _fullpath="Sub::4" _description="x" _autoremap="false"'])
def test_subtree_accepts_what_btcpp_writes_on_it(attrs):
    body = (f'<Fallback name="root"><SubTree ID="Sub" {attrs}/></Fallback></BehaviorTree>'
            f'<BehaviorTree ID="Sub">{PHASE}')
    result = load_tree_string(tree_xml(body, ' main_tree_to_execute="T"'))
    assert result.valid, [d.format() for d in result.diagnostics]
    assert [p.name for p in result.tree.phases] == ["go"]


def test_subtree_remapping_and_scripts_are_located_errors():
    body = ('<Fallback name="root">\n<SubTree ID="Sub" target="{goal}" _skipIf="true"/>\n'
            f'</Fallback></BehaviorTree><BehaviorTree ID="Sub">{PHASE}')
    result = load_tree_string(tree_xml(body, ' main_tree_to_execute="T"'))
    messages = {d.message for d in result.errors}
    assert any("remapping (target)" in m for m in messages)
    assert any("'_skipIf'" in m and "SubTree" in m for m in messages)
    assert all(d.line == 5 for d in result.errors)


@pytest.mark.parametrize("attr,words", [
    ('_skipIf="true"', "scripting attribute '_skipIf' on the root Fallback"),
    ('_while="x &lt; 1"', "scripting attribute '_while'"),
    ('speed="0.1"', "the root Fallback has no attribute 'speed'"),
])
def test_root_fallback_attributes_are_checked_like_phases(attr, words):
    result = load_tree_string(tree_xml(f'<Fallback name="root"\n {attr}>{PHASE}</Fallback>'))
    assert not result.valid
    [error] = result.errors
    assert words in error.message
    assert (error.line, error.node, error.rule) == (4, "root", "rule-6")


def test_root_and_phase_metadata_is_accepted():
    phase = PHASE.replace('name="go"', 'name="go" _uid="2" _description="the only phase"')
    xml = tree_xml(f'<Fallback name="root" _uid="1" _description="d">{phase}</Fallback>')
    assert load_tree_string(xml).valid


def test_a_subtree_fallback_is_checked_like_the_root():
    body = ('<Fallback name="root"><SubTree ID="Sub"/></Fallback></BehaviorTree>'
            f'<BehaviorTree ID="Sub"><Fallback _skipIf="true">{PHASE}</Fallback>')
    result = load_tree_string(tree_xml(body, ' main_tree_to_execute="T"'))
    assert any("Fallback of SubTree 'Sub'" in d.message for d in result.errors)


def test_main_picks_one_of_several_trees():
    path = FIXTURES / "two_trees.xml"
    without = load_tree(path)
    assert not without.valid and "--main Free" in without.errors[0].hint
    careful = load_tree(path, main="Careful")
    assert careful.valid and careful.tree.name == "Careful"
    assert careful.tree.phases[0].scans[0].params["speed"] == 0.05
    wrong = load_tree(path, main="Carefull")
    assert not wrong.valid and "did you mean 'Careful'" in wrong.errors[0].hint
    # --main overrides main_tree_to_execute
    approach = load_tree(FIXTURES / "groot2_style.xml", main="Approach")  # from its include
    assert approach.valid and [p.name for p in approach.tree.phases] == ["approach", "tip"]


def test_editor_saved_file_with_subtree_metadata_comments_and_model():
    result = load_tree(FIXTURES / "groot2_style.xml")
    assert result.valid, [d.format() for d in result.diagnostics]
    assert [p.name for p in result.tree.phases] == ["free_motion", "pour", "approach", "tip"]
    assert result.warnings == []
