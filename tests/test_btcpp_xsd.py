"""Files PHAST writes validate against BehaviorTree.CPP 4.8.4's own XML schema.

``fixtures/btcpp-4.8.4-palette.xsd`` is what BT.CPP 4.8.4's ``writeTreeXSD`` produces for a
factory with its built-in nodes and PHAST's five contract nodes (Distance, Tilt, Direct,
ProjectToLine, RotateAbout) registered with PHAST's port declarations.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lxml import etree

from phast.formats.btcpp import dump_tree, format_tree_text, load_tree_string, read_tree
from phast.palette.conditions import Distance, Tilt
from phast.palette.scans import Direct, ProjectToLine, RotateAbout
from phast.tree import Phase, PhastTree

ROOT = Path(__file__).resolve().parents[1]
XSD = Path(__file__).resolve().parent / "fixtures" / "btcpp-4.8.4-palette.xsd"


@pytest.fixture(scope="module")
def schema() -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(XSD)))


def _errors(schema: etree.XMLSchema, xml: str) -> list[str]:
    doc = etree.fromstring(xml.encode())
    if schema.validate(doc):
        return []
    return [f"line {e.line}: {e.message}" for e in schema.error_log]


def test_the_schema_knows_the_contract_palette(schema: etree.XMLSchema) -> None:
    doc = etree.parse(str(XSD))
    names = set(doc.xpath("//xs:group[@name='oneNodeGroup']//xs:element/@name",
                          namespaces={"xs": "http://www.w3.org/2001/XMLSchema"}))
    assert {"Distance", "Tilt", "Direct", "ProjectToLine", "RotateAbout", "Fallback",
            "Sequence", "SubTree"} <= names
    # And it refuses what BT.CPP refuses: a port the node does not declare.
    bad = ('<root BTCPP_format="4"><BehaviorTree ID="T"><Fallback><Sequence>'
           '<Direct object="bottle" sped="0.1"/></Sequence></Fallback></BehaviorTree></root>')
    assert _errors(schema, bad)


@pytest.mark.parametrize("name", ["pour.xml", "pour_paper.xml"])
def test_shipped_trees_and_their_rewrites_validate(schema: etree.XMLSchema, name: str) -> None:
    path = ROOT / "activities" / name
    assert _errors(schema, path.read_text(encoding="utf-8")) == []
    assert _errors(schema, dump_tree(read_tree(path))) == []


@pytest.mark.parametrize("value", [0.0, 0.05, 0.3, 1.0, 42.125, 99.99999999])
def test_trees_built_in_python_validate(schema: etree.XMLSchema, value: float) -> None:
    tree = PhastTree("Built & <checked>", [
        Phase("near cup", [Distance("d", a="bottle", b="cup", op="le", value=value),
                           Tilt("t", object="bottle", op="gt", value=min(value, 180.0))],
              [ProjectToLine("p", object="bottle", target="cup", speed=0.2),
               RotateAbout("r", object="bottle", point="neck", target="cup", rate=45.5)]),
        Phase("free", [], [Direct("m", object="bottle", speed=0.25, rate=10.0)]),
    ], root_name="root fallback")
    text = dump_tree(tree)
    assert _errors(schema, text) == []
    assert 'main_tree_to_execute="Built &amp; &lt;checked&gt;"' in text


# --- every file PHAST writes ------------------------------------------------------------------

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "btcpp"
METADATA = ("_uid", "_fullpath", "_description")


def _value(port_low: float, port_high: float) -> st.SearchStrategy[float]:
    return st.one_of(st.floats(port_low, port_high, allow_nan=False),
                     st.sampled_from([port_low, port_high, 1e-7, 1e-5, 0.1, 0.3]).filter(
                         lambda v: port_low <= v <= port_high))


@settings(max_examples=60, deadline=None)
@given(distance=_value(0.0, 100.0), tilt=_value(0.0, 180.0), speed=_value(1e-6, 2.0),
       rate=_value(1e-6, 360.0), op=st.sampled_from(["lt", "le", "gt", "ge"]))
@pytest.mark.slow
def test_any_tree_built_in_python_validates(distance: float, tilt: float, speed: float,
                                            rate: float, op: str) -> None:
    tree = PhastTree("Any", [
        Phase("one", [Distance("d", a="bottle", b="cup", op=op, value=distance),
                      Tilt("t", object="bottle", op=op, value=tilt)],
              [ProjectToLine("p", object="bottle", target="cup", speed=speed),
               RotateAbout("r", object="bottle", point="neck", target="cup", rate=rate)]),
        Phase("two", [], [Direct("m", object="bottle", speed=speed, rate=rate)]),
    ])
    schema = etree.XMLSchema(etree.parse(str(XSD)))
    text = dump_tree(tree)
    assert _errors(schema, text) == []
    again = read_tree_text(text)
    assert again.phases[0].conditions[0].params["value"] == distance  # the shortest exact text


def read_tree_text(text: str) -> PhastTree:
    result = load_tree_string(text)
    assert result.tree is not None, [d.format() for d in result.diagnostics]
    return result.tree


@pytest.mark.parametrize("name", ["pour.xml", "pour_paper.xml"])
def test_formatted_shipped_trees_validate(schema: etree.XMLSchema, name: str) -> None:
    path = ROOT / "activities" / name
    assert _errors(schema, format_tree_text(path.read_bytes())) == []


def test_editor_metadata_is_what_the_schema_does_not_know(schema: etree.XMLSchema) -> None:
    """BT.CPP 4.8.4's schema has no room for the metadata BT.CPP and Groot2 write themselves
    (``_uid``, ``_fullpath``, ``_description`` on nodes and trees): a file that carries them,
    written back as it was, is refused for those attributes and nothing else."""
    text = dump_tree(read_tree(FIXTURES / "groot2_style.xml"))
    errors = _errors(schema, text)
    assert errors
    assert all(any(f"attribute '{m}'" in e for m in METADATA) or "MetadataFields" in e
               or "editable" in e for e in errors), errors
    stripped = text
    for m in (*METADATA, "editable"):
        stripped = re.sub(rf' {m}="[^"]*"', "", stripped)
    stripped = re.sub(r"\s*<MetadataFields>.*?</MetadataFields>", "", stripped,
                                    flags=re.S)
    assert _errors(schema, stripped) == []


def test_the_tree_groot2_is_served_differs_from_the_schema_only_in_uids(
        schema: etree.XMLSchema) -> None:
    from phast.interop.groot2 import monitored_tree
    from phast.scene import load_scene

    tree = read_tree(ROOT / "activities" / "pour.xml")
    served = monitored_tree(tree.compile(load_scene().build_world()).nodes, tree_id="Pour",
                            tree=tree).xml
    errors = _errors(schema, served)
    assert errors and all("'_uid'" in e or "'_fullpath'" in e for e in errors)
