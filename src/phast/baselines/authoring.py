"""Authoring size: what a person writes to describe an activity as a PHAST tree or as a state
machine, and what adding a phase costs in each — counted from the structures, not by hand.

Sizes
    PHAST tree: **phases + Conditions + SCANs** (:func:`tree_size`; the root Fallback is the
    same in every tree and not counted). State machine: **states + transitions + guards**
    (:func:`fsm_size`; guards are the atomic Conditions on transitions). The SCANs a machine's
    states run are the tree's SCANs and are reported separately.

Edits
    Adding a phase to a tree adds a Sequence with its Conditions and SCANs and leaves every
    other node as it was (priority does the rest). In a machine the new state needs
    transitions to and from its neighbours, and transitions that used to connect those
    neighbours must be removed or re-guarded. :func:`edit_cost` counts elements added and
    elements of the old model removed or changed, identifying elements by what they do
    (node types, ports, states they connect), not by their labels.

Machines compared
    ``sct``: written by hand (:mod:`phast.baselines.sct`). ``fsm_adjacent`` and
    ``fsm_complete``: translated from the tree by :func:`phast.baselines.fsm.tree_to_fsm`;
    ``complete`` is the machine that matches the tree on every tick whatever the world does,
    ``adjacent`` the one that matches it while the world moves continuously.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from typing import Any

from phast.baselines.fsm import StateMachine, Wiring, tree_to_fsm
from phast.baselines.sct import CLOSE_M, HOVER_M, HOVER_SPEED, pour_hover_sct, pour_sct
from phast.palette.base import Node
from phast.palette.conditions import Distance
from phast.palette.scans import ProjectToLine
from phast.tree import Phase, PhastTree


@dataclass(frozen=True)
class TreeSize:
    phases: int
    conditions: int
    scans: int

    @property
    def total(self) -> int:
        return self.phases + self.conditions + self.scans

    def to_json(self) -> dict[str, int]:
        return {"phases": self.phases, "conditions": self.conditions, "scans": self.scans,
                "total": self.total}


@dataclass(frozen=True)
class FsmSize:
    states: int
    transitions: int
    guards: int
    scans: int

    @property
    def total(self) -> int:
        return self.states + self.transitions + self.guards

    def to_json(self) -> dict[str, int]:
        return {"states": self.states, "transitions": self.transitions, "guards": self.guards,
                "scans": self.scans, "total": self.total}


def tree_size(tree: PhastTree) -> TreeSize:
    return TreeSize(
        len(tree.phases),
        sum(len(p.conditions) for p in tree.phases),
        sum(len(p.scans) for p in tree.phases),
    )


def fsm_size(machine: StateMachine) -> FsmSize:
    return FsmSize(
        len(machine.states),
        len(machine.transitions),
        sum(len(t.guards) for t in machine.transitions),
        sum(len(s.scans) for s in machine.states),
    )


# --- elements and edits ----------------------------------------------------------------------

def _node_key(node: Node) -> tuple[Hashable, ...]:
    return (node.ID, *sorted((k, str(v)) for k, v in node.params.items()))


def tree_elements(tree: PhastTree) -> Counter[Hashable]:
    """Everything an author writes in a tree, as a multiset of descriptions."""
    out: Counter[Hashable] = Counter()
    for p in tree.phases:
        out[("phase", p.name)] += 1
        for c in p.conditions:
            out[("condition", p.name, _node_key(c))] += 1
        for s in p.scans:
            out[("scan", p.name, _node_key(s))] += 1
    return out


def fsm_elements(machine: StateMachine) -> Counter[Hashable]:
    """Everything an author writes in a machine, as a multiset of descriptions."""
    out: Counter[Hashable] = Counter()
    for s in machine.states:
        out[("state", s.name)] += 1
        for scan in s.scans:
            out[("scan", s.name, _node_key(scan))] += 1
    for t in machine.transitions:
        out[("transition", t.source, t.target)] += 1
        for g in t.guards:
            out[("guard", t.source, t.target, _node_key(g))] += 1
    return out


@dataclass(frozen=True)
class Edit:
    added: int  # elements the new version has and the old one does not
    removed: int  # elements of the old version deleted or changed

    @property
    def total(self) -> int:
        return self.added + self.removed

    def to_json(self) -> dict[str, int]:
        return {"added": self.added, "removed_or_changed": self.removed, "total": self.total}


def edit_cost(before: Counter[Hashable], after: Counter[Hashable]) -> Edit:
    return Edit(sum((after - before).values()), sum((before - after).values()))


# --- the phase added -------------------------------------------------------------------------

def hover_phase(bottle: str = "bottle", cup: str = "cup") -> Phase:
    """``hover``: at least ``HOVER_M`` from the cup, creep along the line. Inserted before
    ``tip`` it is active between ``HOVER_M`` and ``CLOSE_M`` while upright (earlier phases
    take the rest) — the phase :func:`phast.baselines.sct.pour_hover_sct` adds as a state."""
    return Phase("hover", [
        Distance("off_rim", a=bottle, b=cup, op="ge", value=HOVER_M),
    ], [ProjectToLine("creep_to_cup", object=bottle, target=cup, speed=HOVER_SPEED)])


def with_phase(tree: PhastTree, phase: Phase, before: str, name: str | None = None) -> PhastTree:
    """A copy of ``tree`` with ``phase`` inserted before the phase named ``before``."""
    phases = list(tree.phases)
    k = [p.name for p in phases].index(before)
    return PhastTree(name or f"{tree.name}_{phase.name}", [*phases[:k], phase, *phases[k:]])


def banded_tree(tree: PhastTree, bands: int, before: str = "tip") -> PhastTree:
    """``tree`` with ``bands`` creep phases inserted before ``before``, the j-th active from
    ``CLOSE_M − j·Δ`` (Δ chosen so the last band ends above 0.04 m): a family of trees with a
    growing number of phases, for growth curves."""
    step = (CLOSE_M - 0.04) / (bands + 1) if bands else 0.0
    out = tree
    for j in range(1, bands + 1):
        phase = hover_phase()
        phase.name = f"band{j}"
        phase.conditions[0] = Distance(f"band{j}_off", a="bottle", b="cup", op="ge",
                                       value=round(CLOSE_M - j * step, 6))
        out = with_phase(out, phase, before=before, name=tree.name)
    return out


def compare(tree: PhastTree, sct: StateMachine | None = None) -> dict[str, Any]:
    """Sizes of ``tree``, the hand-written machine ``sct`` (if any) and the translated ones."""
    out: dict[str, Any] = {"tree": tree_size(tree).to_json()}
    if sct is not None:
        out["sct"] = fsm_size(sct).to_json()
    wiring: Wiring
    for wiring in ("adjacent", "complete"):
        out[f"fsm_{wiring}"] = fsm_size(tree_to_fsm(tree, wiring)).to_json()
    return out


def authoring_report(pour: PhastTree, others: dict[str, PhastTree] | None = None,
                     max_bands: int = 6) -> dict[str, Any]:
    """The comparison for the pouring activity ``pour`` (``activities/pour.xml``).

    ``pour`` and ``pour_hover``: sizes of the tree and of each machine. ``add_hover``: the
    edit from one to the other for the tree, the hand-written machine and the translated
    ones (``edit`` says which phase was added to which tree). ``growth``: sizes as creep
    bands are added (phases 4, 5, ...). ``others``: sizes of further trees (e.g.
    ``pour_paper``) and their translated machines.
    """
    hover = with_phase(pour, hover_phase(), before="tip")
    report: dict[str, Any] = {
        "pour": compare(pour, pour_sct()),
        "pour_hover": compare(hover, pour_hover_sct()),
    }
    add = {
        "tree": edit_cost(tree_elements(pour), tree_elements(hover)).to_json(),
        "sct": edit_cost(fsm_elements(pour_sct()), fsm_elements(pour_hover_sct())).to_json(),
    }
    wiring: Wiring
    for wiring in ("adjacent", "complete"):
        a = fsm_elements(tree_to_fsm(pour, wiring))
        b = fsm_elements(tree_to_fsm(hover, wiring))
        add[f"fsm_{wiring}"] = edit_cost(a, b).to_json()
    report["add_hover"] = add
    report["edit"] = {"tree": "pour", "phase": "hover", "what": "a slow final approach"}
    growth = []
    for bands in range(max_bands + 1):
        t = banded_tree(pour, bands)
        row = {"phases": len(t.phases), "tree": tree_size(t).total}
        for wiring in ("adjacent", "complete"):
            row[f"fsm_{wiring}"] = fsm_size(tree_to_fsm(t, wiring)).total
            row[f"fsm_{wiring}_transitions"] = len(tree_to_fsm(t, wiring).transitions)
        growth.append(row)
    report["growth"] = growth
    for name, t in (others or {}).items():
        try:
            report[name] = compare(t)
        except (ValueError, KeyError):
            # Its Conditions are not all thresholds on a feature (goal inference): the tree
            # has no state-machine translation to compare with.
            report[name] = {"tree": tree_size(t).to_json(),
                            "note": "no state machine: not every Condition is a threshold"}
    return report


def authoring_for(trees: Mapping[str, PhastTree], pour: PhastTree | None) -> dict[str, Any]:
    """Authoring sizes for a sweep's ``trees`` (by name): the pouring comparison, with the tree
    named ``pour`` if there is one, else ``pour`` (the shipped activity), and the translated
    machines of every other tree."""
    activity = trees.get("pour", pour)
    if activity is None:
        return {}
    try:
        return authoring_report(activity, {n: t for n, t in trees.items() if n != "pour"})
    except (ValueError, KeyError) as exc:
        return {"error": f"authoring sizes not computed: {exc}"}
