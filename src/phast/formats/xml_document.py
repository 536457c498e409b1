"""An XML file kept whole, to write it back as it was: elements with their attributes in file
order, text, and comments (inside the root and around it).

:func:`read_document` parses with ``defusedxml`` (no entities, no external references) into
``xml.etree`` elements with comments kept; :func:`write_document` writes the document in one
canonical form — the XML declaration, an element per line indented by two spaces, attributes
in their order with double quotes, empty elements as ``<tag a="1"/>``, text and comments
trimmed of surrounding whitespace. Writing a file read this way changes only whitespace (and
the quoting style), which is what ``phast fmt`` relies on (docs/design.md §4).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

from defusedxml.common import DefusedXmlException
from defusedxml.ElementTree import DefusedXMLParser

MAX_DEPTH = 64
"""The deepest nesting of elements read (tree files need five levels)."""


class DocumentError(ValueError):
    """Bytes that are not a well-formed (and safe) XML document."""


class _TooDeep(Exception):
    pass


@dataclass
class Document:
    """A parsed XML file: the root element (comments inside it are ``ET.Comment`` elements),
    the comments before and after it, and what its reader wants to remember with it."""

    root: ET.Element
    before: list[str] = field(default_factory=list)
    after: list[str] = field(default_factory=list)
    fingerprint: Any = None


class _Builder:
    """A parser target keeping comments, also those outside the root element."""

    def __init__(self) -> None:
        self.builder = ET.TreeBuilder(insert_comments=True)
        self.depth = 0
        self.seen_root = False
        self.before: list[str] = []
        self.after: list[str] = []

    def start(self, tag: str, attrs: dict[str, str]) -> ET.Element:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise _TooDeep
        self.seen_root = True
        return self.builder.start(tag, attrs)

    def end(self, tag: str) -> ET.Element:
        self.depth -= 1
        return self.builder.end(tag)

    def data(self, text: str) -> None:
        self.builder.data(text)

    def comment(self, text: str) -> Any:
        if self.depth == 0:
            (self.after if self.seen_root else self.before).append(text)
            return None
        return self.builder.comment(text)

    def close(self) -> ET.Element:
        return self.builder.close()


def read_document(data: bytes) -> Document:
    """Parse ``data``; raises :class:`DocumentError` for XML that is not well formed or that
    declares entities or external references."""
    target = _Builder()
    parser = DefusedXMLParser(target=target, forbid_dtd=False, forbid_entities=True,
                                  forbid_external=True)
    try:
        parser.feed(data)
        root = parser.close()
    except DefusedXmlException as exc:
        raise DocumentError(f"entities or external references are refused ({type(exc).__name__})"
                            ) from None
    except ET.ParseError as exc:
        raise DocumentError(f"not well-formed XML: {exc}") from None
    except _TooDeep:
        raise DocumentError(f"elements nested deeper than {MAX_DEPTH} levels") from None
    return Document(root, target.before, target.after)


def _attr(value: str) -> str:
    return (value.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;").replace("\n", "&#10;").replace("\r", "&#13;")
            .replace("\t", "&#9;"))


def _text(value: str) -> str:
    return value.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _comment(text: str) -> str:
    return f"<!-- {text.strip()} -->" if text.strip() else "<!---->"


def _element(elem: ET.Element[Any], depth: int, out: list[str]) -> None:
    pad = "  " * depth
    if elem.tag is ET.Comment:
        text = elem.text or ""
        lines = text.strip().splitlines()
        if len(lines) <= 1:
            out.append(pad + _comment(text))
        else:  # a block comment keeps its lines, re-indented under the opening
            out.append(pad + "<!--")
            indent = min((len(x) - len(x.lstrip()) for x in lines[1:] if x.strip()), default=0)
            out.append(pad + "  " + lines[0].strip())
            out.extend((pad + "  " + x[indent:].rstrip()) if x.strip() else "" for x in lines[1:])
            out.append(pad + "-->")
        return
    attrs = "".join(f' {k}="{_attr(v)}"' for k, v in elem.attrib.items())
    text = (elem.text or "").strip()
    children = list(elem)
    if not children and not text:
        out.append(f"{pad}<{elem.tag}{attrs}/>")
    elif not children:
        out.append(f"{pad}<{elem.tag}{attrs}>{_text(text)}</{elem.tag}>")
    else:
        out.append(f"{pad}<{elem.tag}{attrs}>")
        if text:
            out.append(f"{pad}  {_text(text)}")
        for child in children:
            _element(child, depth + 1, out)
            tail = (child.tail or "").strip()
            if tail:
                out.append(f"{pad}  {_text(tail)}")
        out.append(f"{pad}</{elem.tag}>")


def write_document(doc: Document) -> str:
    """The document in canonical form (see the module docstring), ending in a newline."""
    out = ['<?xml version="1.0" encoding="UTF-8"?>']
    for text in doc.before:
        _element(ET.Comment(text), 0, out)
    _element(doc.root, 0, out)
    for text in doc.after:
        _element(ET.Comment(text), 0, out)
    return "\n".join(out) + "\n"
