"""What the run view says when the robot does not follow the input (docs/design.md §13).

Two states leave a person pressing keys with nothing moving: no phase is active (the tree has
no phase for this state, the robot holds), or the active phase's SCANs turn this input into
no motion (inside a tipping phase, pulling back rights the bottle and then stops at upright).
:func:`phase_hints` says, for each phase of a tree, what input its SCANs answer to, in words
filled in with the nodes' own ports; the page shows it when the stream reports the input
ignored. A SCAN of the user's own is described by the first paragraph of its docstring.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from phast.palette.base import Node
from phast.tree import PhastTree

INPUT_HINTS: Mapping[str, str] = {
    "Direct": "moves the {object} with every input: translation, and rotation on the "
              "rotation axes",
    "ProjectToLine": "moves the {object} only along the line to the {target}: push towards "
                     "the {target} or pull away; sideways and up or down do nothing",
    "RotateAbout": "only tips the {object} about its {point}: push towards the {target} to "
                   "tip it, pull back to right it; it stops at upright and at {max_tilt}°, "
                   "and sideways or up and down do nothing",
    "FollowPath": "moves the {object} only along the path {path}: push along the path to go "
                  "forward or back",
    "BlendTo": "moves the {object} with your translation, blended with a motion to its "
               "{pose} by the {target}",
    "KeepOut": "keeps the {object} clear of the {obstacle}: it moves round it, never into it",
    "HoldUpright": "keeps the {object} upright (tilted at most {max_tilt}°)",
}
"""What input built-in SCANs answer to, with ``{port}`` filled in from the node (the others, a
user's among them, say it with their docstring's first paragraph)."""


def scan_hint(node: Node) -> str:
    """``RotateAbout tip_about_centre: only tips the bottle ...`` for one SCAN."""
    template = INPUT_HINTS.get(node.ID)
    if template is None:
        text = (type(node).__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
        return f"{node.ID} {node.name}: {text}" if text else f"{node.ID} {node.name}"
    params: dict[str, Any] = {k: _shown(v) for k, v in node.params.items()}
    try:
        return f"{node.ID} {node.name}: {template.format(**params)}"
    except (KeyError, IndexError, ValueError):
        return f"{node.ID} {node.name}: {template}"


def _shown(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def phase_hints(tree: PhastTree | None) -> list[str]:
    """For each phase of ``tree``, in order, what input its SCANs answer to (one sentence);
    nothing for a controller without a tree."""
    if tree is None:
        return []
    return ["; ".join(scan_hint(scan) for scan in phase.scans) for phase in tree.phases]
