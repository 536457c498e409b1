"""What flows through a tree besides the pose: blackboard entries, and filters with nothing to
filter.

**Blackboard reads** (docs/design.md §4). A node reading ``{key}`` needs an ``InferGoal``
writing ``key`` to have been ticked before it on the same tick, on every path the fallback
can take to it — on the first tick of a trial nothing has been written yet. A path to a node
of phase ``q`` ticks every earlier phase up to the condition it fails at, then the
conditions of phase ``q`` and its SCANs in order up to the node. Since an earlier phase can
fail at its first condition, the only writers that every path passes are those before the
node in its own phase and those that are the *first* condition of an earlier phase. A read
with none of them is reported, with the path that reaches it unwritten as the witness: every
earlier phase failing at its first condition (a state where that happens, when the analysis
finds one). A SCAN reading an empty entry leaves the pose as it is, a Condition fails: the
tree silently does nothing there.

**Filters first** (docs/design.md §5). A filter SCAN (``KeepOut``, ``HoldUpright``: a
:class:`~phast.palette.base.Scan` with ``FILTER = True``) changes the pose composed before it
in the phase; placed first it receives the object's current pose, which it leaves as it is —
it filters nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

from phast.palette.base import Condition, Node, Scan
from phast.tree import Phase, PhastTree


@dataclass(frozen=True)
class UnwrittenRead:
    """A node reading ``key`` on a path where no writer of it has been ticked."""

    phase: Phase
    node: Node
    key: str
    path: tuple[tuple[str, str], ...]  # (earlier phase, the condition it fails at)
    writers: tuple[str, ...]  # writers of the key elsewhere in the tree (not on every path)


@dataclass(frozen=True)
class FilterFirst:
    """A filter SCAN placed first in its phase."""

    phase: Phase
    scan: Scan


def _writes(node: Node, key: str) -> bool:
    return key in node.writes()


def unwritten_reads(tree: PhastTree) -> list[UnwrittenRead]:
    """Every read of a blackboard entry that some path reaches unwritten (module docstring)."""
    out: list[UnwrittenRead] = []
    firsts: list[Condition | None] = []
    for q, phase in enumerate(tree.phases):
        nodes: list[Node] = [*phase.conditions, *phase.scans]
        earlier = tree.phases[:q]
        unreachable = any(not p.conditions for p in earlier)
        for j, node in enumerate(nodes):
            for key in node.reads():
                if unreachable:
                    continue
                before = nodes[:j]
                if any(_writes(n, key) for n in before):
                    continue
                if any(f is not None and _writes(f, key) for f in firsts):
                    continue
                writers = tuple(n.name for p in tree.phases for n in [*p.conditions, *p.scans]
                                if _writes(n, key))
                path = tuple((p.name, p.conditions[0].name) for p in earlier)
                out.append(UnwrittenRead(phase, node, key, path, writers))
        firsts.append(phase.conditions[0] if phase.conditions else None)
    return out


def filters_first(tree: PhastTree) -> list[FilterFirst]:
    """Every phase whose first SCAN is a filter."""
    return [FilterFirst(p, p.scans[0]) for p in tree.phases
            if p.scans and getattr(p.scans[0], "FILTER", False)]
