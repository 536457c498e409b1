"""Files PHAST writes validate against BehaviorTree.CPP 4.8.4's own XML schema.

``fixtures/btcpp-4.8.4-palette.xsd`` is what BT.CPP 4.8.4's ``writeTreeXSD`` produces for a
factory with its built-in nodes and PHAST's five contract nodes (Distance, Tilt, Direct,
ProjectToLine, RotateAbout) registered with PHAST's port declarations.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from lxml import etree

from phast.formats.btcpp import dump_tree, read_tree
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
