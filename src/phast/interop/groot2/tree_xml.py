"""The tree a Groot2 client sees: BT.CPP XML with a ``_uid`` on every node, and the uid order.

BT.CPP numbers a tree's nodes from 1 in the order it creates them, depth first, and its
``Groot2Publisher`` sends ``WriteTreeToXML(tree, add_metadata=true, add_builtin_models=true)``:
every node written with ``name``, ``_uid`` and all its input ports (defaults filled in), each
``<BehaviorTree>`` with ``_fullpath``, and a ``TreeNodesModel``. :func:`monitored_tree` writes
the same for a PHAST policy. A policy's nodes (:class:`~phast.tree.NodeInfo`, root, then each
phase followed by its Conditions and SCANs) are already in depth-first order, so the node in
status slot ``i`` has uid ``i + 1``; SubTrees are inlined in the compiled tree and appear
inlined here.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

from phast.formats.btcpp import format_number, tree_nodes_model
from phast.palette.base import Node
from phast.palette.registry import PALETTE, Registry
from phast.tree import NodeInfo, PhastTree

GENERIC_CONDITION = "PhastCondition"
"""Tag of a Condition of a policy that is not a palette tree (a baseline's guard)."""
GENERIC_SCAN = "PhastScan"


class MonitoredTreeError(ValueError):
    """Nodes that do not describe a tree of phases (or a tree that does not match them)."""


@dataclass(frozen=True, slots=True)
class MonitoredTree:
    """What a Groot2 server serves about a tree: its ID, its XML and the uid of each status slot.

    ``uids[i]`` is the BT.CPP uid of the node whose status is ``statuses[i]`` in a
    :class:`~phast.tree.Tick`; ``names[i]`` its name.
    """

    tree_id: str
    xml: str
    uids: tuple[int, ...]
    names: tuple[str, ...]


def _leaf(parent: ET.Element, info: NodeInfo, node: Node | None) -> None:
    if node is None:
        tag = GENERIC_CONDITION if info.kind == "condition" else GENERIC_SCAN
        ET.SubElement(parent, tag, {"name": info.name, "_uid": str(info.slot + 1)})
        return
    attrs = {"name": node.name, "_uid": str(info.slot + 1)}
    for port in node.PORTS:
        attrs[port.name] = format_number(node.params[port.name])
    ET.SubElement(parent, node.ID, attrs)


def _phase_nodes(tree: PhastTree | None, nodes: Sequence[NodeInfo]) -> dict[int, Node]:
    """Palette node of each leaf slot, when the policy was compiled from ``tree``."""
    if tree is None:
        return {}
    leaves = [n for p in tree.phases for n in (*p.conditions, *p.scans)]
    slots = [n.slot for n in nodes if n.kind in ("condition", "scan")]
    names = [n.name for n in nodes if n.kind in ("condition", "scan")]
    if names != [n.name for n in leaves]:
        raise MonitoredTreeError("the nodes were not compiled from this tree")
    return dict(zip(slots, leaves, strict=True))


def monitored_tree(nodes: Sequence[NodeInfo], *, tree_id: str, tree: PhastTree | None = None,
                   registry: Registry = PALETTE) -> MonitoredTree:
    """The Groot2 view of a policy with these ``nodes`` (``tree``: the PHAST tree it was
    compiled from, for the leaves' node types and port values)."""
    if not nodes or nodes[0].kind != "root":
        raise MonitoredTreeError("a policy's nodes start with its root")
    if [n.slot for n in nodes] != list(range(len(nodes))):
        raise MonitoredTreeError("node slots must be 0, 1, 2, ... in order")
    if len(nodes) > 0xFFFE:
        raise MonitoredTreeError(f"{len(nodes)} nodes do not fit BT.CPP's 16-bit uids")
    leaves = _phase_nodes(tree, nodes)
    root = ET.Element("root", {"BTCPP_format": "4"})
    bt = ET.SubElement(root, "BehaviorTree", {"ID": tree_id, "_fullpath": ""})
    fallback = ET.SubElement(bt, "Fallback", {"name": nodes[0].name, "_uid": "1"})
    phase_el: ET.Element | None = None
    generic: set[str] = set()
    for info in nodes[1:]:
        if info.kind == "phase":
            phase_el = ET.SubElement(fallback, "Sequence",
                                     {"name": info.name, "_uid": str(info.slot + 1)})
        elif info.kind in ("condition", "scan"):
            if phase_el is None:
                raise MonitoredTreeError(f"node {info.name!r} comes before any phase")
            node = leaves.get(info.slot)
            if node is None:
                generic.add(info.kind)
            _leaf(phase_el, info, node)
        else:
            raise MonitoredTreeError(f"node {info.name!r} has an unknown kind {info.kind!r}")
    model = tree_nodes_model(registry)
    if "condition" in generic:
        ET.SubElement(model, "Condition", {"ID": GENERIC_CONDITION})
    if "scan" in generic:
        ET.SubElement(model, "Action", {"ID": GENERIC_SCAN})
    root.append(model)
    ET.indent(root, space="  ")
    xml = '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    return MonitoredTree(tree_id, xml, tuple(n.slot + 1 for n in nodes),
                         tuple(n.name for n in nodes))
