"""Trees to start from in the studio's editor ("new from a template").

Templates are made for a scene: the object they move is the scene's grasped object (else the
end effector ``ee``), the one they approach the first other object. Each is a PHAST tree as
BT.CPP v4 XML, written the way PHAST writes every tree (:func:`phast.formats.btcpp.dump_tree`,
with the ``TreeNodesModel``), except ``empty``, which has no phase yet (a tree needs one to be
valid: the editor shows the checker's error until a phase is added).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

from phast.formats.btcpp import dump_tree, tree_nodes_model
from phast.palette.base import Condition, Node, Scan
from phast.palette.registry import PALETTE
from phast.scene.model import Scene
from phast.tree import Phase, PhastTree
from phast.world import EE


@dataclass(frozen=True)
class Template:
    """One starting tree: its key, a title and a description for people, and the XML."""

    key: str
    title: str
    description: str
    xml: str


def _node(node_id: str, name: str, **params: object) -> Node:
    cls = PALETTE.get(node_id)
    if cls is None:
        raise KeyError(f"the palette has no {node_id}")
    ports: dict[str, Any] = {k: str(v) for k, v in params.items()}
    return cls(name, **ports)


def _condition(node_id: str, name: str, **params: object) -> Condition:
    node = _node(node_id, name, **params)
    assert isinstance(node, Condition)
    return node


def _scan(node_id: str, name: str, **params: object) -> Scan:
    node = _node(node_id, name, **params)
    assert isinstance(node, Scan)
    return node


def _empty(name: str) -> str:
    root = ET.Element("root", {"BTCPP_format": "4", "main_tree_to_execute": name})
    bt = ET.SubElement(root, "BehaviorTree", {"ID": name})
    ET.SubElement(bt, "Fallback", {"name": "phases"})
    root.append(tree_nodes_model())
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def templates(scene: Scene) -> list[Template]:
    """The templates for ``scene`` (see the module docstring)."""
    moved = scene.grasped or EE
    others = [o.name for o in scene.objects if o.name != moved]
    out = [Template("empty", "Empty tree", "A root Fallback without phases: drag a "
                    "Condition or SCAN in to make the first phase.", _empty("Activity"))]
    free = Phase("free_motion", [], [_scan("Direct", "move_freely", object=moved)])
    out.append(Template(
        "free", "Free motion", f"One phase without conditions: the {moved} follows the input "
        "(direct teleoperation).", dump_tree(PhastTree("FreeMotion", [free], "activity"))))
    if others:
        target = others[0]
        far = Phase("free_motion",
                    [_condition("Distance", "far", a=moved, b=target, op="gt", value=0.3)],
                    [_scan("Direct", "move_freely", object=moved)])
        near = Phase("approach", [],
                     [_scan("ProjectToLine", f"project_to_{target}", object=moved,
                            target=target)])
        out.append(Template(
            "approach", f"Approach the {target}", f"Free motion far from the {target}; within "
            f"0.3 m the {moved} moves only along the line to it.",
            dump_tree(PhastTree("Approach", [far, near], "activity"))))
    return out
