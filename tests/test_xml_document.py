"""Files kept whole and written back in canonical form: only whitespace changes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from phast.formats.btcpp import dump_tree, read_tree, write_tree
from phast.formats.xml_document import DocumentError, read_document, write_document

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / "fixtures" / "btcpp"


def squeeze(text: str) -> str:
    return re.sub(r"\s+", "", text)


@pytest.mark.parametrize("path", [FIXTURES / "groot2_style.xml", FIXTURES / "groot2_approach.xml",
                                  ROOT / "activities" / "pour.xml",
                                  ROOT / "activities" / "pour_paper.xml"])
def test_a_document_written_back_differs_only_in_whitespace(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    out = write_document(read_document(text.encode()))
    assert squeeze(out) == squeeze(text)
    assert write_document(read_document(out.encode())) == out  # canonical: a fixed point


def test_an_editor_saved_tree_written_back_keeps_everything(tmp_path: Path) -> None:
    src = FIXTURES / "groot2_style.xml"
    tree = read_tree(src)
    out = tmp_path / "written.xml"
    write_tree(tree, out)
    written = out.read_text(encoding="utf-8")
    assert squeeze(written) == squeeze(src.read_text(encoding="utf-8"))
    for kept in ("<!-- Far from the cup: free motion. -->", '<include path="groot2_approach.xml"/>',
                 '<SubTree ID="Pouring" _autoremap="true" _uid="5" _fullpath="Pouring::5"',
                 '_description="The pouring activity, phases in priority order"',
                 "<MetadataFields>", '<Metadata unit="m"/>', 'value="0.30"'):
        assert kept in written
    # And it reads back as the same tree (its include found beside it).
    (tmp_path / "groot2_approach.xml").write_bytes((FIXTURES / "groot2_approach.xml").read_bytes())
    again = read_tree(out)
    assert [p.name for p in again.phases] == [p.name for p in tree.phases]


def test_a_changed_tree_is_written_fresh() -> None:
    tree = read_tree(FIXTURES / "groot2_style.xml")
    tree.phases[0].scans[0].params["speed"] = 0.2
    text = dump_tree(tree)
    assert "<SubTree" not in text and "<!--" not in text  # the phases, inlined, as PHAST writes
    assert 'speed="0.2"' in text
    assert read_tree(ROOT / "activities" / "pour.xml").document is not None


def test_a_file_without_main_or_model_gets_them() -> None:
    tree = read_tree(ROOT / "activities" / "pour.xml")
    text = dump_tree(tree)
    assert "<TreeNodesModel>" in text and "<!--" in text
    assert text.index("<TreeNodesModel>") > text.index("</BehaviorTree>")


@pytest.mark.parametrize("data", [b"<root><unclosed></root>",
                                  b'<!DOCTYPE r [<!ENTITY e "x">]><root>&e;</root>'])
def test_bad_documents_are_refused(data: bytes) -> None:
    with pytest.raises(DocumentError):
        read_document(data)


def test_special_characters_survive() -> None:
    text = ('<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4">\n'
            '  <BehaviorTree ID="T" _description="a &lt; b &amp; &quot;c&quot;&#10;next"/>\n'
            '</root>\n')
    doc = read_document(text.encode())
    assert doc.root[0].get("_description") == 'a < b & "c"\nnext'
    assert write_document(doc) == text
