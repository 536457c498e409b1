"""Tree files in BehaviorTree.CPP v4 XML (docs/design.md §4, contract).

Reading
    :func:`load_tree` parses a file (and the files it ``<include>``\\ s) with ``defusedxml``
    — entities, DTD tricks and external references are refused — keeping the line of every
    element, selects the main tree, expands ``SubTree`` phases, and checks every structural
    rule of docs/design.md §4. It never raises for a bad file: it returns every finding as a
    :class:`~phast.diagnostics.Diagnostic` naming file, line, node and rule, with a fix.
    :func:`read_tree` is the raising form.

    Leaves may be written compactly (``<Distance .../>``) or explicitly
    (``<Condition ID="Distance" .../>``, ``<Action ID="ProjectToLine" .../>``). A
    ``TreeNodesModel`` in a file is not authoritative (editors save partial ones): the palette
    is, and a model that disagrees with it produces warnings only.

    BT.CPP's and editors' metadata — ``_description``, ``_uid``, ``_fullpath`` on any node,
    ``_autoremap`` on a ``<SubTree>``, comments, ``<MetadataFields>`` in the model — is
    accepted where BT.CPP accepts it. Other attributes on composites (the root Fallback, the
    phases) are checked like leaf ports: a scripting attribute (``_skipIf``, ``_while``, ...)
    would change what BT.CPP ticks, an unknown one BT.CPP rejects; both are located errors.
    ``main`` picks the main tree by its ID (``--main``), over ``main_tree_to_execute``.

Writing
    :func:`dump_tree` writes a tree built in Python as BT.CPP v4 XML with
    ``main_tree_to_execute`` and a ``TreeNodesModel`` describing every node of the palette, so
    Groot2 shows the ports and py_trees 2.6's parser can read it; numbers are written in
    positional notation (``0.00001``, never ``1e-05``, which BT.CPP's schema refuses). A tree
    that was read and not changed since is written as its file was, in canonical form
    (:mod:`phast.formats.xml_document`): SubTrees, includes, descriptions, comments and the
    file's own model stay, only whitespace changes (:func:`format_file`, ``phast fmt``).
"""

from __future__ import annotations

import difflib
import errno
import os
import re
import xml.etree.ElementTree as ET
import xml.sax
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from xml.sax.handler import ContentHandler

import defusedxml.sax
from defusedxml.common import DefusedXmlException

from phast.diagnostics import Diagnostic, TreeFileError
from phast.files import UserFileError, read_bytes
from phast.formats.xml_document import Document, DocumentError, read_document, write_document
from phast.palette.base import Condition, Node, NodeError, Scan
from phast.palette.ports import PortValueError
from phast.palette.registry import PALETTE, Registry
from phast.tree import Phase, PhastTree

MAX_FILE_BYTES = 4 * 1024 * 1024
MAX_DEPTH = 64
MAX_INCLUDE_DEPTH = 32
"""The longest chain of ``<include>``\\ s (a file including a file including ...)."""
MAX_SUBTREE_DEPTH = 32
"""The deepest nesting of ``<SubTree>``\\ s under the main tree."""
MAX_EXPANDED_NODES = 20_000
"""The most nodes (phases and their leaves) a tree may have once its SubTrees are inlined."""
MAX_PHASES = 1_000
"""The most phases a tree may have once its SubTrees are inlined."""
MAX_TOTAL_BYTES = 4 * MAX_FILE_BYTES
"""The most bytes a tree file and all its includes may hold together."""

FALLBACKS = {"Fallback", "ReactiveFallback"}
SEQUENCES = {"Sequence", "ReactiveSequence"}
OTHER_CONTROLS = {
    "SequenceWithMemory", "Parallel", "ParallelAll", "IfThenElse", "WhileDoElse",
    "ManualSelector", "Switch2", "Switch3", "Switch4", "Switch5", "Switch6", "TryCatch",
}
DECORATORS = {
    "Inverter", "ForceSuccess", "ForceFailure", "Repeat", "RetryUntilSuccessful",
    "KeepRunningUntilFailure", "Delay", "RunOnce", "Timeout", "Precondition", "LoopDouble",
    "LoopString", "LoopInt", "LoopBool", "SkipUnlessUpdated", "WaitValueUpdate", "Decorator",
}
BTCPP_LEAVES = {
    "AlwaysSuccess", "AlwaysFailure", "SetBlackboard", "Sleep", "Script", "ScriptCondition",
    "UnsetBlackboard", "WasEntryUpdated", "EntryUpdated",
}
EXPLICIT_LEAF_TAGS = {"Condition": "Condition", "Action": "Action", "SyncAction": "Action"}
METADATA_ATTRS = {"_description", "_uid", "_fullpath"}
SUBTREE_ATTRS = {"ID", "name", "_autoremap"} | METADATA_ATTRS
"""What BT.CPP writes on a ``<SubTree>`` itself, besides port remappings."""
SCRIPT_ATTRS = {"_failureIf", "_skipIf", "_successIf", "_while", "_onSuccess", "_onFailure",
                "_post", "_onHalted"}
"""BT.CPP's pre- and post-condition scripts: they change what is ticked."""


# --- a minimal element tree that remembers lines -------------------------------------------


@dataclass
class XElem:
    tag: str
    attrib: dict[str, str]
    line: int
    children: list[XElem] = field(default_factory=list)
    text: str = ""


class _Builder(ContentHandler):
    def __init__(self) -> None:
        super().__init__()
        self.stack: list[XElem] = []
        self.root: XElem | None = None
        self._locator: xml.sax.xmlreader.Locator | None = None

    def setDocumentLocator(self, locator: xml.sax.xmlreader.Locator) -> None:  # noqa: N802
        self._locator = locator

    def startElement(self, name: str, attrs: xml.sax.xmlreader.AttributesImpl) -> None:  # noqa: N802
        line = (self._locator.getLineNumber() or 0) if self._locator else 0
        elem = XElem(name, dict(attrs.items()), line)
        if len(self.stack) >= MAX_DEPTH:
            raise _TooDeep(line)
        if self.stack:
            self.stack[-1].children.append(elem)
        else:
            self.root = elem
        self.stack.append(elem)

    def endElement(self, name: str) -> None:  # noqa: N802
        self.stack.pop()

    def characters(self, content: str) -> None:
        if self.stack:
            self.stack[-1].text += content


class _TooDeep(Exception):
    def __init__(self, line: int) -> None:
        self.line = line


_END_TAG = re.compile(rb"</\s*([^\s>]+)")


def _unclosed(builder: _Builder, exc: xml.sax.SAXParseException, data: bytes
              ) -> tuple[str, int, str] | None:
    """For a tag left open (the parser stops at a closing tag of another element, or at the end
    of the file): the message, the line of the element left open (the cause) and the fix."""
    what = exc.getMessage()
    if what not in ("mismatched tag", "no element found") or not builder.stack:
        return None
    open_elem = builder.stack[-1]
    name = open_elem.attrib.get("name")
    shown = f"<{open_elem.tag}{f' name={name!r}' if name else ''}>"
    line = exc.getLineNumber() or 0
    if what == "mismatched tag":
        text = data.splitlines()[line - 1] if 0 < line <= len(data.splitlines()) else b""
        col = exc.getColumnNumber() or 0
        found = _END_TAG.search(text, max(0, col - 2)) or _END_TAG.search(text)
        closing = f"</{found.group(1).decode(errors='replace')}>" if found else "a closing tag"
        where = f"{closing} at line {line} closes another element"
    else:
        where = "the file ends before it is closed"
    return (f"not well-formed XML: {shown} opened at line {open_elem.line} is never closed "
            f"({where})", open_elem.line,
            f"close it with </{open_elem.tag}> (or write it as <{open_elem.tag} .../> if it "
            "has no children)")


def parse_xml(data: bytes, file: str) -> tuple[XElem | None, list[Diagnostic]]:
    """Parse XML safely; returns the root element or the diagnostics explaining why not."""

    def err(rule: str, message: str, line: int = 0, hint: str = "") -> list[Diagnostic]:
        return [Diagnostic("error", rule, message, file, line, "", hint)]

    if not data.strip():
        return None, err("xml", "the file is empty",
                         hint='a tree file starts with <root BTCPP_format="4">')
    if len(data) > MAX_FILE_BYTES:
        return None, err("xml", f"the file is {len(data)} bytes, over the {MAX_FILE_BYTES} limit")
    builder = _Builder()
    try:
        defusedxml.sax.parseString(data, builder, forbid_dtd=False, forbid_entities=True,
                                   forbid_external=True)
    except DefusedXmlException as exc:
        return None, err(
            "xml-security",
            f"refused: the file declares XML entities or external references ({type(exc).__name__})."
            " Tree files never need them; this is how entity-expansion and external-entity"
            " attacks work",
            hint="remove the <!DOCTYPE ...> block and any &entity; references",
        )
    except xml.sax.SAXParseException as exc:
        unclosed = _unclosed(builder, exc, data)
        if unclosed is not None:
            return None, err("xml", *unclosed)
        return None, err("xml", f"not well-formed XML: {exc.getMessage()}", exc.getLineNumber() or 0,
                         "fix the XML syntax at that line")
    except _TooDeep as exc:
        return None, err("xml", f"elements nested deeper than {MAX_DEPTH} levels", exc.line)
    except (xml.sax.SAXException, ValueError, UnicodeError) as exc:
        return None, err("xml", f"cannot read the file as XML: {exc}")
    return builder.root, []


# --- loading ---------------------------------------------------------------------------------


@dataclass
class LoadResult:
    """What :func:`load_tree` found: the tree (if the file is valid) and every finding."""

    file: str
    tree: PhastTree | None
    diagnostics: list[Diagnostic]
    main_tree: str = ""

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "warning"]

    @property
    def valid(self) -> bool:
        return self.tree is not None and not self.errors


@dataclass
class _TreeDef:
    id: str
    elem: XElem
    file: str


class _Loader:
    def __init__(self, registry: Registry) -> None:
        self.registry = registry
        self.diags: list[Diagnostic] = []
        self.trees: dict[str, _TreeDef] = {}
        self.loaded_files: list[str] = []
        self.loaded_bytes = 0
        self.expanded = 0
        """Nodes inlined so far: phases, their leaves and SubTree references."""
        self.overflow = False
        """Whether the expansion passed a bound (it stops there, with one error)."""

    # diagnostics helpers
    def error(self, rule: str, message: str, file: str, line: int, node: str = "",
              hint: str = "") -> None:
        self.diags.append(Diagnostic("error", rule, message, file, line, node, hint))

    def warning(self, rule: str, message: str, file: str, line: int, node: str = "",
                hint: str = "") -> None:
        self.diags.append(Diagnostic("warning", rule, message, file, line, node, hint))

    # files and includes
    def load_file(self, path: Path, chain: list[str], line: int = 0,
                  via: str = "") -> XElem | None:
        shown = str(path)
        real = os.path.realpath(path)
        if real in chain:
            cycle = " -> ".join([*(os.path.basename(c) for c in chain), os.path.basename(real)])
            self.error("include-cycle", f"<include> cycle: {cycle}", via, line, "include",
                       "remove one of the includes")
            return None
        if real in self.loaded_files:
            return None
        if len(chain) > MAX_INCLUDE_DEPTH:
            self.error("include", f"<include>s nested deeper than {MAX_INCLUDE_DEPTH} files "
                       f"(at {shown!r})", via, line, "include",
                       "include the files from one place instead of in a chain")
            return None
        try:
            data = read_bytes(path, MAX_FILE_BYTES)
        except UserFileError as exc:
            if via and exc.errno == errno.ENOENT:
                self.error("include", f"included file {shown!r} does not exist", via, line,
                           "include", "paths are relative to the including file")
            elif via:
                self.error("include", f"included file {exc}", via, line, "include")
            elif exc.errno == errno.ENOENT:
                self.error("file", "no such file", shown, 0)
            else:
                self.error("file", f"cannot read: {exc.reason}", shown, 0)
            return None
        self.loaded_bytes += len(data)
        if self.loaded_bytes > MAX_TOTAL_BYTES:
            self.error("file", f"the tree and its includes hold over {MAX_TOTAL_BYTES} bytes "
                       f"(at {shown!r})", via or shown, line, "include" if via else "")
            return None
        self.loaded_files.append(real)
        root, diags = parse_xml(data, shown)
        self.diags.extend(diags)
        if root is None:
            return None
        if root.tag != "root":
            self.error("xml", f"the top element is <{root.tag}>, expected <root>", shown, root.line,
                       root.tag, 'wrap the trees in <root BTCPP_format="4"> ... </root>')
            return None
        fmt = root.attrib.get("BTCPP_format")
        if fmt is None:
            self.warning("format", "no BTCPP_format attribute; reading as version 4", shown,
                         root.line, "root", 'add BTCPP_format="4" to <root>')
        elif fmt.strip() != "4":
            self.error("format", f"BTCPP_format is {fmt!r}; PHAST reads BehaviorTree.CPP v4 files",
                       shown, root.line, "root", 'convert the file to v4 and set BTCPP_format="4"')
        for child in root.children:
            if child.tag == "BehaviorTree":
                self._add_tree(child, shown)
            elif child.tag == "include":
                self._include(child, path, [*chain, real], shown)
            elif child.tag == "TreeNodesModel":
                self._check_model(child, shown)
            else:
                self.warning("unknown-element", f"<{child.tag}> is not part of a BT.CPP v4 file; "
                             "ignored", shown, child.line, child.tag)
        return root

    def _include(self, elem: XElem, path: Path, chain: list[str], file: str) -> None:
        if "ros_pkg" in elem.attrib:
            self.error("include", "ros_pkg includes are not supported", file, elem.line, "include",
                       "give a path relative to this file")
            return
        target = elem.attrib.get("path", "").strip()
        if not target:
            self.error("include", "<include> needs a path attribute", file, elem.line, "include",
                       '<include path="other.xml"/>')
            return
        self.load_file(path.parent / target, chain, elem.line, file)

    def _add_tree(self, elem: XElem, file: str) -> None:
        tree_id = elem.attrib.get("ID", "").strip()
        if not tree_id:
            self.error("tree-id", "a <BehaviorTree> has no ID", file, elem.line, "BehaviorTree",
                       'add ID="..."')
            return
        if tree_id in self.trees:
            other = self.trees[tree_id]
            self.error("tree-id", f"BehaviorTree ID {tree_id!r} is defined twice "
                       f"(also at {other.file}:{other.elem.line})", file, elem.line, tree_id,
                       "rename one of them")
            return
        self.trees[tree_id] = _TreeDef(tree_id, elem, file)

    def _check_model(self, model: XElem, file: str) -> None:
        for decl in model.children:
            node_id = decl.attrib.get("ID", "")
            if decl.tag == "SubTree" or decl.tag in ("Control", "Decorator"):
                continue
            cls = self.registry.get(node_id)
            if cls is None:
                self.warning("model", f"TreeNodesModel declares {decl.tag} {node_id!r}, which the "
                             "palette does not have; the palette is authoritative", file, decl.line,
                             node_id)
                continue
            kind = EXPLICIT_LEAF_TAGS.get(decl.tag)
            if kind and kind != cls.KIND:
                self.warning("model", f"TreeNodesModel declares {node_id!r} as {decl.tag}, the "
                             f"palette has it as {cls.KIND}", file, decl.line, node_id)
            declared = {p.name for p in cls.PORTS}
            for port in decl.children:
                pname = port.attrib.get("name", "")
                if port.tag.endswith("_port") and pname and pname not in declared:
                    self.warning("model", f"TreeNodesModel gives {node_id!r} a port {pname!r} that "
                                 "the palette does not declare", file, port.line, node_id)

    # main tree and structure
    def main_tree(self, root: XElem, file: str, main: str | None = None) -> _TreeDef | None:
        if main is not None:
            if main in self.trees:
                return self.trees[main]
            hint = self._suggest(main, list(self.trees))
            self.error("main-tree", f"--main {main}: no <BehaviorTree> has that ID", file,
                       root.line, "root",
                       hint or f"defined trees: {', '.join(self.trees) or 'none'}")
            return None
        main_id = root.attrib.get("main_tree_to_execute", "").strip()
        if main_id:
            if main_id in self.trees:
                return self.trees[main_id]
            hint = self._suggest(main_id, list(self.trees))
            self.error("main-tree", f"main_tree_to_execute names {main_id!r}, which no "
                       "<BehaviorTree> defines", file, root.line, "root",
                       hint or f"defined trees: {', '.join(self.trees) or 'none'}")
            return None
        own = [t for t in self.trees.values() if t.file == file]
        candidates = own or list(self.trees.values())
        if len(candidates) == 1:
            return candidates[0]
        if not candidates:
            self.error("main-tree", "the file defines no <BehaviorTree>", file, root.line, "root",
                       '<BehaviorTree ID="Pour"> <Fallback> ... </Fallback> </BehaviorTree>')
            return None
        ids = ", ".join(t.id for t in candidates)
        self.error("main-tree", f"several trees ({ids}) and no main_tree_to_execute", file,
                   root.line, "root", f'add main_tree_to_execute="{candidates[0].id}" to <root>, '
                   f"or pick one with --main {candidates[0].id}")
        return None

    def build(self, main: _TreeDef) -> PhastTree | None:
        file = main.file
        if len(main.elem.children) != 1:
            n = len(main.elem.children)
            self.error("rule-1", f"BehaviorTree {main.id!r} has {n} top nodes; it needs exactly one "
                       "Fallback", file, main.elem.line, main.id,
                       "put the phases inside one <Fallback>")
            return None
        root = main.elem.children[0]
        root_id = self._control_id(root)
        children = root.children
        if root_id in FALLBACKS:
            self._composite_attrs(root, file, self._name(root), "the root Fallback")
        if root_id not in FALLBACKS:
            what = self._describe(root)
            self.error("rule-1", f"the root is {what}; a PHAST tree's root must be a Fallback whose "
                       "children are the phases", file, root.line, self._name(root),
                       "use <Fallback> as the root and put each phase in a <Sequence> under it")
            # Check the rest as well as we can: a Sequence root as the one phase it looks like.
            if root_id in SEQUENCES:
                children = [root]
            elif root_id not in OTHER_CONTROLS:
                children = [root] if self._leaf_class(root) is None else []
        phases: list[Phase] = []
        self._phases(children, file, [main.id], phases)
        names: dict[str, Phase] = {}
        for phase in [] if self.overflow else phases:
            if phase.name in names:
                first = names[phase.name]
                self.error("rule-7", f"phase name {phase.name!r} is used twice (first at "
                           f"{first.source}:{first.line})", phase.source, phase.line, phase.name,
                           "give every phase a unique name")
            else:
                names[phase.name] = phase
        if any(d.severity == "error" for d in self.diags):
            return None
        if not phases:
            self.error("rule-2", "the root has no phases", file, root.line, self._name(root),
                       "add a <Sequence> per phase")
            return None
        return PhastTree(main.id, phases, root_name=self._name(root) or main.id, source=file,
                         line=root.line)

    def _expand(self, count: int, elem: XElem, file: str, out: list[Phase]) -> bool:
        """Count ``count`` more inlined nodes; ``False`` (after one located error) once the
        tree grows past :data:`MAX_EXPANDED_NODES` or :data:`MAX_PHASES`."""
        if self.overflow:
            return False
        self.expanded += count
        if self.expanded > MAX_EXPANDED_NODES:
            self.overflow = True
            self.error("tree-size", f"the tree has more than {MAX_EXPANDED_NODES} nodes once its "
                       "SubTrees are inlined", file, elem.line, self._name(elem),
                       "a SubTree referenced from several places is inlined at each; "
                       "reference it once")
            return False
        if len(out) >= MAX_PHASES:
            self.overflow = True
            self.error("tree-size", f"the tree has more than {MAX_PHASES} phases once its "
                       "SubTrees are inlined", file,
                       elem.line, self._name(elem), "merge phases: a PHAST tree needs a few")
            return False
        return True

    def _phases(self, elems: list[XElem], file: str, stack: list[str], out: list[Phase]) -> None:
        for elem in elems:
            cid = self._control_id(elem)
            if cid in SEQUENCES:
                if not self._expand(1 + len(elem.children), elem, file, out):
                    return
                phase = self._phase(elem, file, len(out) + 1)
                if phase is not None:
                    out.append(phase)
            elif elem.tag == "SubTree":
                if not self._expand(1, elem, file, out):
                    return
                self._subtree(elem, file, stack, out)
            elif cid in FALLBACKS:
                self.error("rule-2", "a Fallback inside the root Fallback: PHAST trees have three "
                           "levels", file, elem.line, self._name(elem),
                           "move its phases up to the root, or make it a SubTree")
            else:
                cls = self._leaf_class(elem)
                if cls is not None:
                    self.error("rule-2", f"{self._describe(elem)} sits directly under the root; "
                               "the root's children are phases", file, elem.line, self._name(elem),
                               "put it inside a <Sequence> phase")
                else:
                    self._not_allowed(elem, file, "under the root", "rule-2")

    def _composite_attrs(self, elem: XElem, file: str, name: str, what: str) -> None:
        """Attributes of a composite: its name and BT.CPP's metadata, nothing else."""
        for attr in sorted(set(elem.attrib) - {"name", "ID"} - METADATA_ATTRS):
            if attr in SCRIPT_ATTRS:
                self.error("rule-6", f"BT.CPP scripting attribute {attr!r} on {what} changes what "
                           "is ticked and is not supported in PHAST trees", file, elem.line, name,
                           "express the condition as a Condition node of a phase")
            else:
                self.error("rule-6", f"{what} has no attribute {attr!r} (it takes name and "
                           f"BT.CPP's metadata: {', '.join(sorted(METADATA_ATTRS))})", file,
                           elem.line, name, "remove it")

    def _subtree(self, elem: XElem, file: str, stack: list[str], out: list[Phase]) -> None:
        ref = elem.attrib.get("ID", "").strip()
        scripts = sorted(set(elem.attrib) & SCRIPT_ATTRS)
        if scripts:
            self.error("rule-6", f"BT.CPP scripting attribute {scripts[0]!r} on a SubTree changes "
                       "what is ticked and is not supported in PHAST trees", file, elem.line,
                       ref or "SubTree", "express the condition as a Condition node of a phase")
        extra = sorted(set(elem.attrib) - SUBTREE_ATTRS - SCRIPT_ATTRS)
        if extra:
            self.error("rule-6", f"SubTree port remapping ({', '.join(extra)}) is not supported: "
                       "phases read the world, not a blackboard", file, elem.line, ref,
                       "remove the attributes")
        if ref not in self.trees:
            hint = self._suggest(ref, list(self.trees))
            self.error("subtree", f"SubTree {ref!r} names no <BehaviorTree> (in this file or its "
                       "includes)", file, elem.line, ref or "SubTree",
                       hint or "define it or <include> the file that does")
            return
        if ref in stack:
            cycle = " -> ".join([*stack[stack.index(ref):], ref])
            self.error("subtree-cycle", f"SubTree cycle: {cycle}", file, elem.line, ref,
                       "a tree must not include itself, directly or through others")
            return
        if len(stack) > MAX_SUBTREE_DEPTH:
            self.overflow = True
            self.error("subtree", f"SubTrees nested deeper than {MAX_SUBTREE_DEPTH} levels "
                       f"({' -> '.join(stack[:3])} -> ... -> {ref})", file, elem.line, ref,
                       "inline the phases of the deepest SubTrees")
            return
        target = self.trees[ref]
        if len(target.elem.children) != 1:
            self.error("subtree", f"BehaviorTree {ref!r} must have exactly one top node",
                       target.file, target.elem.line, ref)
            return
        top = target.elem.children[0]
        cid = self._control_id(top)
        if cid in FALLBACKS:
            self._composite_attrs(top, target.file, self._name(top),
                                  f"the Fallback of SubTree {ref!r}")
            self._phases(top.children, target.file, [*stack, ref], out)
        elif cid in SEQUENCES:
            self._phases([top], target.file, [*stack, ref], out)
        else:
            self.error("rule-2", f"SubTree {ref!r} is {self._describe(top)}; a SubTree under the "
                       "root must be a Fallback of phases or a single Sequence phase", target.file,
                       top.line, ref, "make its top node a <Fallback> or <Sequence>")

    def _phase(self, elem: XElem, file: str, index: int) -> Phase | None:
        name = elem.attrib.get("name", "").strip() or f"phase_{index}"
        self._composite_attrs(elem, file, name, f"phase {name!r}")
        phase = Phase(name, line=elem.line, source=file)
        ok = True
        seen_scan: Scan | None = None
        for child in elem.children:
            cls = self._leaf_class(child)
            if cls is None:
                self._not_allowed(child, file, f"in phase {name!r}", "rule-3")
                ok = False
                continue
            node = self._node(cls, child, file)
            if node is None:
                ok = False
                continue
            if not isinstance(node, Scan):
                if seen_scan is not None:
                    self.error("rule-4", f"Condition {node.name!r} comes after SCAN "
                               f"{seen_scan.name!r}; it would be checked only after the SCAN acted",
                               file, child.line, node.name,
                               "move all Conditions of the phase before its SCANs")
                    ok = False
                assert isinstance(node, Condition)
                phase.conditions.append(node)
            else:
                seen_scan = node
                phase.scans.append(node)
        if not phase.scans and ok:
            self.error("rule-4", f"phase {name!r} has no SCAN, so it can never move the robot",
                       file, elem.line, name, "add a SCAN (Direct, ProjectToLine, RotateAbout ...)")
            return None
        return phase if ok else None

    def _node(self, cls: type[Node], elem: XElem, file: str) -> Node | None:
        explicit = elem.tag in EXPLICIT_LEAF_TAGS
        name = elem.attrib.get("name", "").strip() or cls.ID
        declared = {p.name: p for p in cls.PORTS}
        values: dict[str, str] = {}
        ok = True
        for attr, raw in elem.attrib.items():
            if attr == "name" or (explicit and attr == "ID") or attr in METADATA_ATTRS:
                continue
            if attr.startswith("_"):
                self.error("rule-6", f"BT.CPP scripting attribute {attr!r} changes tick semantics "
                           "and is not supported in PHAST trees", file, elem.line, name,
                           "express the condition as a Condition node")
                ok = False
                continue
            if attr not in declared:
                close = difflib.get_close_matches(attr, list(declared), n=1)
                hint = f"did you mean {close[0]!r}?" if close else ""
                self.error("rule-6", f"{cls.ID} has no port {attr!r} (ports: "
                           f"{', '.join(declared)})", file, elem.line, name,
                           hint or "remove the attribute")
                ok = False
                continue
            if raw.strip().startswith("{") and raw.strip().endswith("}") \
                    and not declared[attr].accepts_reference:
                self.error("rule-6", f"port {attr!r} is a blackboard reference {raw!r}; only object "
                           "ports read blackboard entries", file, elem.line, name,
                           f'write the value itself, e.g. {attr}="{declared[attr].default_text() or "..."}"')
                ok = False
                continue
            try:
                declared[attr].parse(raw)
            except PortValueError as exc:
                self.error("rule-6", str(exc), file, elem.line, name,
                           self._port_hint(declared[attr]))
                ok = False
                continue
            values[attr] = raw
        for pname, port in declared.items():
            if port.required and pname not in elem.attrib:
                unit = f", {port.unit}" if port.unit else ""
                self.error("rule-6", f"missing required port {pname!r} ({port.description}{unit})",
                           file, elem.line, name, f'add {pname}="..." ({self._port_hint(port)})')
                ok = False
        if elem.children:
            self.error("rule-3", f"{cls.ID} is a leaf and cannot have children", file, elem.line,
                       name, "move the children out")
            ok = False
        if not ok:
            return None
        try:
            return cls(name, line=elem.line, **values)
        except NodeError as exc:  # a node class's own checks
            self.error("rule-6", str(exc), file, elem.line, name)
            return None

    @staticmethod
    def _port_hint(port: object) -> str:
        from phast.palette.ports import Port

        assert isinstance(port, Port)
        rng = port.range_text()
        return f"allowed: {rng}" if rng else f"a {port.kind}"

    def _leaf_class(self, elem: XElem) -> type[Node] | None:
        if elem.tag in EXPLICIT_LEAF_TAGS:
            cls = self.registry.get(elem.attrib.get("ID", ""))
            if cls is not None and EXPLICIT_LEAF_TAGS[elem.tag] != cls.KIND:
                return None
            return cls
        return self.registry.get(elem.tag)

    def _not_allowed(self, elem: XElem, file: str, where: str, rule: str) -> None:
        name = self._name(elem)
        cid = self._control_id(elem)
        if elem.tag in EXPLICIT_LEAF_TAGS:
            node_id = elem.attrib.get("ID", "")
            cls = self.registry.get(node_id)
            if cls is not None:
                self.error(rule, f"{node_id!r} is a {cls.KIND}, but is written as <{elem.tag}>",
                           file, elem.line, name, f'write <{cls.KIND} ID="{node_id}" .../> or '
                           f"<{node_id} .../>")
                return
            self._unknown(node_id, elem, file)
            return
        if cid in DECORATORS:
            self.error(rule, f"decorator {cid} {where}: PHAST phases hold only Conditions and "
                       "SCANs, no decorators", file, elem.line, name,
                       "express the logic with Conditions (e.g. op=\"gt\" instead of an Inverter)")
        elif cid in SEQUENCES | FALLBACKS | OTHER_CONTROLS or elem.tag == "SubTree":
            self.error(rule, f"{self._describe(elem)} {where}: PHAST trees have exactly three "
                       "levels (root Fallback, phase Sequences, leaves)", file, elem.line, name,
                       "flatten it: one Sequence per phase directly under the root")
        elif cid in BTCPP_LEAVES:
            self.error(rule, f"BT.CPP built-in {cid} {where} is not a PHAST palette node", file,
                       elem.line, name, f"palette nodes: {', '.join(self.registry.ids())}")
        else:
            self._unknown(elem.tag, elem, file)

    def _unknown(self, node_id: str, elem: XElem, file: str) -> None:
        guess = self.registry.suggest(node_id) if node_id else None
        hint = (f"did you mean {guess!r}?" if guess
                else f"palette nodes: {', '.join(self.registry.ids())}")
        self.error("rule-5", f"unknown node ID {node_id!r}", file, elem.line,
                   self._name(elem), hint)

    @staticmethod
    def _suggest(name: str, options: list[str]) -> str:
        close = difflib.get_close_matches(name, options, n=1)
        return f"did you mean {close[0]!r}?" if close else ""

    @staticmethod
    def _control_id(elem: XElem) -> str:
        if elem.tag in ("Control", "Decorator"):
            return elem.attrib.get("ID", elem.tag)
        return elem.tag

    @staticmethod
    def _name(elem: XElem) -> str:
        return elem.attrib.get("name") or elem.attrib.get("ID") or elem.tag

    def _describe(self, elem: XElem) -> str:
        cid = self._control_id(elem)
        cls = self._leaf_class(elem)
        if cls is not None:
            return f"the {cls.KIND} {cls.ID}"
        article = "an" if cid[:1] in "AEIOU" else "a"
        return f"{article} {cid}"


def load_tree(path: str | os.PathLike[str], registry: Registry = PALETTE, *,
              main: str | None = None) -> LoadResult:
    """Read and check a tree file; never raises for problems in the file (see module doc).
    ``main``: the ID of the tree to load (default: ``main_tree_to_execute``, else the only
    one)."""
    file = str(path)
    loader = _Loader(registry)
    root = loader.load_file(Path(path), [])
    tree = None
    main_id = ""
    if root is not None:
        chosen = loader.main_tree(root, file, main)
        if chosen is not None and not any(d.severity == "error" for d in loader.diags):
            main_id = chosen.id
            tree = loader.build(chosen)
        elif chosen is not None:
            main_id = chosen.id
            loader.build(chosen)  # collect structural errors too
            tree = None
    if tree is not None:
        tree.document = _document(Path(path), tree)
    diags = sorted(loader.diags, key=lambda d: (d.file != file, d.file, d.line))
    return LoadResult(file, tree, diags, main_id)


def _document(path: Path, tree: PhastTree) -> Document | None:
    """The file kept whole, to write the tree back as it was (see :func:`dump_tree`)."""
    try:
        doc = read_document(read_bytes(path, MAX_FILE_BYTES))
    except (OSError, DocumentError):
        return None
    doc.fingerprint = _fingerprint(tree)
    return doc


def _fingerprint(tree: PhastTree) -> tuple[object, ...]:
    """What a tree says, to tell whether it changed since it was read."""
    return (tree.name, tree.root_name, tuple(
        (phase.name, tuple((n.ID, n.name, tuple(sorted(n.params.items())))
                           for n in [*phase.conditions, *phase.scans]))
        for phase in tree.phases))


def read_tree(path: str | os.PathLike[str], registry: Registry = PALETTE, *,
              main: str | None = None) -> PhastTree:
    """Read a tree file; raises :class:`~phast.diagnostics.TreeFileError` if it is invalid."""
    result = load_tree(path, registry, main=main)
    if result.tree is None or result.errors:
        raise TreeFileError(result.diagnostics)
    return result.tree


def load_tree_string(text: str, file: str = "<string>", registry: Registry = PALETTE, *,
                     main: str | None = None) -> LoadResult:
    """:func:`load_tree` for XML given as a string (``<include>`` paths resolve from the cwd)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "tree.xml"
        p.write_text(text, encoding="utf-8")
        result = load_tree(p, registry, main=main)
    fixed = [
        Diagnostic(d.severity, d.rule, d.message, file if d.file == str(p) else d.file, d.line,
                   d.node, d.hint)
        for d in result.diagnostics
    ]
    if result.tree is not None:
        result.tree.source = file
        for phase in result.tree.phases:
            phase.source = file
    return LoadResult(file, result.tree, fixed, result.main_tree)


# --- writing ---------------------------------------------------------------------------------


def format_number(value: object) -> str:
    """A port value as written: the shortest text that reads back as the same float, in
    positional notation (``0.00001``, ``30``), as BT.CPP's schema (``xs:decimal``) wants."""
    if isinstance(value, float):
        text = format(Decimal(repr(value)), "f")
        if "." in text:
            text = text.rstrip("0").rstrip(".")
        return text
    if isinstance(value, tuple):  # a list of names (or numbers), comma-joined
        return ",".join(map(format_number, value))
    return str(value)


def _node_attrs(node: Node) -> dict[str, str]:
    attrs = {"name": node.name}
    for port in node.PORTS:
        value = node.params[port.name]
        if port.required or value != port.default:
            attrs[port.name] = format_number(value)
    return attrs


def tree_nodes_model(registry: Registry = PALETTE) -> ET.Element:
    """A ``<TreeNodesModel>`` describing every node type of ``registry`` and its ports."""
    model = ET.Element("TreeNodesModel")
    for cls in registry:
        decl = ET.SubElement(model, cls.KIND, {"ID": cls.ID})
        for port in cls.PORTS:
            attrs = {"name": port.name, "type": port.btcpp_type}
            if not port.required:
                attrs["default"] = format_number(port.default)
            el = ET.SubElement(decl, "output_port" if port.output else "input_port", attrs)
            extra = [port.unit] if port.unit else []
            rng = port.range_text()
            if rng and port.kind != "enum":
                extra.append(f"range {rng}")
            elif port.kind == "enum":
                extra.append(rng)
            el.text = port.description + (f" ({'; '.join(extra)})" if extra else "")
    return model


def dump_tree(tree: PhastTree, registry: Registry = PALETTE, *, fresh: bool = False) -> str:
    """The tree as BT.CPP v4 XML text.

    A tree read from a file and not changed since: the file as it was, in canonical form — its
    SubTrees, includes, descriptions, comments and node model kept — with what every file
    PHAST writes has added if it lacks it: ``main_tree_to_execute`` (the tree that was read)
    and a ``TreeNodesModel`` of ``registry``. Otherwise, or with ``fresh``: the tree alone, in
    the compact leaf form, with the model.
    """
    doc = tree.document
    if not fresh and isinstance(doc, Document) and doc.fingerprint == _fingerprint(tree):
        return write_document(_completed(doc, tree, registry))
    root = ET.Element("root", {"BTCPP_format": "4", "main_tree_to_execute": tree.name})
    bt = ET.SubElement(root, "BehaviorTree", {"ID": tree.name})
    fallback = ET.SubElement(bt, "Fallback", {"name": tree.root_name or tree.name})
    for phase in tree.phases:
        seq = ET.SubElement(fallback, "Sequence", {"name": phase.name})
        for node in [*phase.conditions, *phase.scans]:
            ET.SubElement(seq, node.ID, _node_attrs(node))
    root.append(tree_nodes_model(registry))
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


def _completed(doc: Document, tree: PhastTree, registry: Registry) -> Document:
    """``doc`` with ``main_tree_to_execute`` and a node model, if it has none (a copy)."""
    root = doc.root
    if "main_tree_to_execute" in root.attrib and root.find("TreeNodesModel") is not None:
        return doc
    attrs = dict(root.attrib)
    if "main_tree_to_execute" not in attrs:
        attrs = {"BTCPP_format": attrs.pop("BTCPP_format", "4"),
                 "main_tree_to_execute": tree.name, **attrs}
    copy = ET.Element(root.tag, attrs)
    copy.text = root.text
    copy.extend(list(root))
    if root.find("TreeNodesModel") is None:
        copy.append(tree_nodes_model(registry))
    return Document(copy, doc.before, doc.after, doc.fingerprint)


def write_tree(tree: PhastTree, path: str | os.PathLike[str], registry: Registry = PALETTE) -> None:
    Path(path).write_text(dump_tree(tree, registry), encoding="utf-8")


def format_tree_text(data: bytes, file: str = "<tree>") -> str:
    """A BT.CPP v4 file in PHAST's canonical form (:mod:`phast.formats.xml_document`): only
    whitespace changes. Raises :class:`~phast.diagnostics.TreeFileError` for a file that is not
    well-formed XML with a ``<root>`` element."""
    try:
        doc = read_document(data)
    except DocumentError as exc:
        raise TreeFileError([Diagnostic("error", "xml", str(exc), file, 0)]) from None
    if doc.root.tag != "root":
        raise TreeFileError([Diagnostic("error", "xml", f"the top element is <{doc.root.tag}>, "
                                        "expected <root>", file, 0, doc.root.tag)])
    return write_document(doc)
