"""Coverage of a PHAST tree: exactly where each phase is active, where none is.

Every :class:`~phast.palette.base.ThresholdCondition` is an interval of its feature, so every
phase is a **box** in feature space (the product of its conditions' intervals over the
features' declared domains; a phase without conditions is the whole space). In fallback
priority order the analysis computes, exactly:

- the **active region** of each phase: its box minus the boxes of all earlier phases;
- **gaps**: states in no box, where no phase is active and the robot holds;
- phases that are **never active**: their conditions contradict each other, or earlier phases
  cover their box entirely (**shadowed**);
- **partially shadowed** phases: part of their box belongs to an earlier phase (the usual way a
  fallback expresses priority; reported as information, not as a warning);
- **redundant** conditions: implied by the other conditions of the same phase;
- **out of reach**: a SCAN that acts toward a ``target`` while its phase is active at
  arbitrarily large distance between the SCAN's ``object`` and ``target``;
- **a start in a gap** (:func:`start_in_gap`, with a scene): the scene's start state is where
  no phase is active, so the robot holds from the first tick;
- **unwritten reads** and **filters first** (:mod:`phast.analysis.dataflow`): a node reading a
  blackboard entry on a path where no ``InferGoal`` has written it, and a filter SCAN
  (``KeepOut``) placed first in its phase, where it filters nothing.

Features are what the conditions compare — distance, tilt, progress along a path, clearance
to an obstacle, the confidence of a goal inference — and a distance to a blackboard goal
(``distance(bottle,{goal})``) is a feature like any other: the analysis assumes the entry
written (the unwritten reads are reported apart).

Every finding carries a witness state (round values inside the region, as a person would
picture it) and the names of the nodes involved. Conditions that are not threshold conditions
(users register their own) are handled by sampling the world (:mod:`phast.analysis.sampling`);
every conclusion that rests on samples is labelled approximate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from phast.analysis.dataflow import filters_first, unwritten_reads
from phast.analysis.features import (
    Feature,
    FeatureSpace,
    condition_feature_id,
    condition_text,
    feature_id,
    is_self_distance,
    is_threshold,
)
from phast.analysis.intervals import (
    Box,
    Interval,
    Region,
    box_contains,
    box_empty,
    box_intersect,
    far_point,
    merge_region,
    nice_point,
    region_contains,
    region_intersect_box,
    region_subtract,
)
from phast.analysis.sampling import SampledState, SamplingError, opaque_conditions, sample_world
from phast.diagnostics import Diagnostic, Severity
from phast.palette.base import Condition, Scan, ThresholdCondition
from phast.palette.conditions import Distance
from phast.tree import Phase, PhastTree
from phast.world import World

KINDS = ("start", "gap", "never-active", "redundant", "reach", "unwritten", "filter-first",
         "shadowed", "sampling")
WARNING_KINDS = ("start", "gap", "never-active", "redundant", "reach", "unwritten",
                 "filter-first", "sampling")
"""Finding kinds that ``phast check`` reports as warnings (``shadowed`` is information)."""

RULES = {"start": "start-in-gap", "gap": "coverage-gap", "never-active": "never-active",
         "redundant": "redundant",
         "reach": "out-of-reach", "shadowed": "shadowed", "sampling": "coverage",
         "unwritten": "unwritten-read", "filter-first": "filter-first"}


@dataclass
class Finding:
    """One result of the analysis, located at a node, with a witness state."""

    kind: str
    message: str
    nodes: list[str]
    witness: dict[str, float]
    witness_text: str
    region: Region = field(default_factory=list)
    approximate: bool = False
    phase: str = ""
    node: str = ""
    line: int = 0
    file: str = ""
    hint: str = ""
    reason: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def diagnostic(self, strict: bool = False) -> Diagnostic:
        severity: Severity = "error" if strict else "warning"
        return Diagnostic(severity, RULES[self.kind], self.message, self.file, self.line,
                          self.node, self.hint)


@dataclass
class PhaseCoverage:
    """Where one phase is active."""

    index: int
    name: str
    box: Box | None  # None: its threshold conditions contradict each other
    active: Region  # exact when ``exact``, else the part its threshold conditions allow
    exact: bool
    opaque: list[str]  # names of conditions handled by sampling
    never_active: bool | None  # None: unknown (sampling was not possible)
    reason: str = ""  # contradictory, shadowed
    sampled_active: int = 0


@dataclass
class CoverageReport:
    """The coverage of one tree; see the module documentation."""

    tree: PhastTree
    space: FeatureSpace
    phases: list[PhaseCoverage]
    gap_region: Region  # exact: no phase can be active there
    findings: list[Finding]
    exact: bool
    samples: int = 0
    sampled: list[tuple[tuple[float, ...], int]] = field(default_factory=list)
    """Sampled feature points with the phase active there (``-1``: none)."""

    def of(self, kind: str) -> list[Finding]:
        return [f for f in self.findings if f.kind == kind]

    @property
    def gaps(self) -> list[Finding]:
        return self.of("gap")

    @property
    def unreachable(self) -> list[Finding]:
        return self.of("never-active")

    @property
    def redundant(self) -> list[Finding]:
        return self.of("redundant")

    @property
    def shadowed(self) -> list[Finding]:
        return self.of("shadowed")

    @property
    def reach(self) -> list[Finding]:
        return self.of("reach")

    @property
    def warnings(self) -> list[Finding]:
        return [f for f in self.findings if f.kind in WARNING_KINDS]

    def phase_at(self, point: Sequence[float]) -> int:
        """Index of the phase active at a feature point (``-1``: none), from the regions.

        Exact for trees without sampled conditions."""
        for pc in self.phases:
            if region_contains(pc.active, point):
                return pc.index
        return -1

    def diagnostics(self, strict: bool = False) -> list[Diagnostic]:
        """The warning findings as located diagnostics (errors with ``strict``)."""
        return [f.diagnostic(strict) for f in sorted(self.warnings, key=lambda f: f.line)]

    def summary(self) -> str:
        """One line: what the analysis covered and found."""
        feats = ", ".join(f.key for f in self.space) or "no features"
        how = "exact" if self.exact else f"approximate, {self.samples} sampled states"
        counts = []
        for kind, word in (("gap", "gap"), ("never-active", "never-active phase"),
                           ("redundant", "redundant condition"), ("reach", "out-of-reach SCAN")):
            n = len(self.of(kind))
            if n:
                counts.append(f"{n} {word}{'s' if n != 1 else ''}")
        if not counts:
            return f"coverage ({how} over {feats}): no gaps, every phase can be active"
        return f"coverage ({how} over {feats}): " + ", ".join(counts)

    def to_json(self) -> dict[str, Any]:
        def finding(f: Finding) -> dict[str, Any]:
            out: dict[str, Any] = {
                "message": f.message, "nodes": f.nodes, "witness": f.witness,
                "witness_text": f.witness_text, "approximate": f.approximate,
                "line": f.line, "node": f.node, "file": f.file, "hint": f.hint,
            }
            if f.phase:
                out["phase"] = f.phase
            if f.reason:
                out["reason"] = f.reason
            if f.region:
                out["region"] = [self.space.box_json(b) for b in f.region]
            out.update(f.extra)
            return out

        return {
            "exact": self.exact,
            "samples": self.samples,
            "features": [f.to_json() for f in self.space],
            "phases": [
                {
                    "name": pc.name,
                    "active": [self.space.box_json(b) for b in pc.active],
                    "text": " or ".join(self.space.box_text(b) for b in pc.active) or "nowhere",
                    "never_active": pc.never_active,
                    "exact": pc.exact,
                    **({"sampled_conditions": pc.opaque} if pc.opaque else {}),
                }
                for pc in self.phases
            ],
            "gaps": [finding(f) for f in self.gaps],
            "start": [finding(f) for f in self.of("start")],
            "unreachable": [finding(f) for f in self.unreachable],
            "redundant": [finding(f) for f in self.redundant],
            "shadowed": [finding(f) for f in self.shadowed],
            "reach": [finding(f) for f in self.reach],
            "unwritten": [finding(f) for f in self.of("unwritten")],
            "filter_first": [finding(f) for f in self.of("filter-first")],
            "notes": [finding(f) for f in self.of("sampling")],
        }


# --- the analysis ------------------------------------------------------------------------


MAX_BOX_OPERATIONS = 100_000
"""The most box subtractions the exact analysis makes before it gives up (a few seconds)."""
MAX_REGION_BOXES = 4_000
"""The most boxes one region may split into before the exact analysis gives up."""


class CoverageTooComplex(RuntimeError):
    """The phases' regions fragment into more boxes than the analysis bounds allow: the
    coverage of this tree is not analysed (its structure is checked as usual)."""

    def __init__(self, work: int) -> None:
        self.work = work
        super().__init__(f"the coverage analysis stopped after {work} box operations: the "
                         "phases' conditions cut the feature space into too many pieces")


def reach_ports(scan: Scan) -> tuple[str, str] | None:
    """``(object, target)`` for a SCAN that acts toward a target object, else ``None``."""
    kinds = {p.name: p.kind for p in scan.PORTS}
    if kinds.get("object") == "object" and kinds.get("target") == "object":
        return str(scan.params["object"]), str(scan.params["target"])
    return None


def build_space(tree: PhastTree) -> FeatureSpace:
    """The features of ``tree``: those its conditions compare, then those its SCANs reach."""
    space = FeatureSpace()
    for phase in tree.phases:
        for cond in phase.conditions:
            if is_threshold(cond):
                assert isinstance(cond, ThresholdCondition)
                space.add_condition(cond)
    for phase in tree.phases:
        for scan in phase.scans:
            ports = reach_ports(scan)
            if ports is None:
                continue
            fid = feature_id(Distance.FEATURE, ports)
            if space.get(fid) is None:
                lo, hi = Distance.DOMAIN
                domain = Interval.point(0.0) if is_self_distance(Distance.FEATURE, ports) \
                    else Interval(lo, hi, True, False)
                space.add(Feature(fid, f"{Distance.FEATURE}({ports[0]},{ports[1]})",
                                  Distance.FEATURE, Distance.UNIT, domain, ports, source="scan"))
    return space


class _Analysis:
    def __init__(self, tree: PhastTree, world: World | None, samples: int, seed: int) -> None:
        self.tree = tree
        self.space = build_space(tree)
        self.domain = self.space.domain()
        self.findings: list[Finding] = []
        self.world = world
        self.n_samples = samples
        self.seed = seed
        self.samples: list[SampledState] = []
        self.file = tree.source
        self.work = 0
        """Boxes subtracted from so far (the exact analysis's cost)."""

    # --- helpers -----------------------------------------------------------------------
    def subtract(self, region: Region, box: Box) -> Region:
        """``region`` minus ``box``, counted against :data:`MAX_BOX_OPERATIONS`."""
        self.work += len(region)
        if self.work > MAX_BOX_OPERATIONS:
            raise CoverageTooComplex(self.work)
        return region_subtract(region, box)

    def merge(self, region: Region) -> Region:
        if len(region) > MAX_REGION_BOXES:
            raise CoverageTooComplex(self.work)
        return merge_region(region)

    def nice(self, box: Box) -> list[float]:
        return [nice_point(iv, f.scale, f.unit) for f, iv in zip(self.space, box, strict=True)]

    def free(self, box: Box) -> list[int]:
        return [i for i, (f, iv) in enumerate(zip(self.space, box, strict=True))
                if iv == f.domain]

    def state(self, point: Sequence[float], box: Box | None = None) -> str:
        free = self.free(box) if box is not None else []
        return self.space.state_text(list(point), free)

    def sampled_state(self, sample: SampledState) -> str:
        """A sampled state in words, its values rounded for reading."""
        return self.space.state_text([f.rounded(x) for f, x in zip(self.space, sample.point,
                                                                   strict=True)])

    def witness(self, point: Sequence[float]) -> dict[str, float]:
        return self.space.point_json(point)

    def holds(self, cond: Condition, point: Sequence[float], sample: SampledState | None = None) -> bool:
        if is_threshold(cond):
            assert isinstance(cond, ThresholdCondition)
            i, iv = self.space.interval_of(cond)
            return iv.contains(point[i])
        if sample is None:
            raise ValueError("an opaque condition needs a sampled state")
        return sample.holds[id(cond)]

    def first_failing(self, phase: Phase, point: Sequence[float],
                      sample: SampledState | None = None) -> Condition | None:
        for cond in phase.conditions:
            known = is_threshold(cond) or sample is not None
            if known and not self.holds(cond, point, sample):
                return cond
        return None

    def truth(self, sample: SampledState) -> int:
        for k, phase in enumerate(self.tree.phases):
            if all(self.holds(c, sample.point, sample) for c in phase.conditions):
                return k
        return -1

    def phase_box(self, phase: Phase) -> tuple[Box | None, list[ThresholdCondition]]:
        """The phase's box, or ``None`` with the conditions that contradict each other."""
        box = list(self.domain)
        by_feature: dict[int, list[tuple[ThresholdCondition, Interval]]] = {}
        for cond in phase.conditions:
            if not is_threshold(cond):
                continue
            assert isinstance(cond, ThresholdCondition)
            i, iv = self.space.interval_of(cond)
            by_feature.setdefault(i, []).append((cond, iv))
            box[i] = box[i].intersect(iv)
        for i, iv in enumerate(box):
            if not iv.empty:
                continue
            conds = by_feature[i]
            for cond, civ in conds:
                if civ.empty:
                    return None, [cond]
            for a in range(len(conds)):
                for b in range(a + 1, len(conds)):
                    if conds[a][1].intersect(conds[b][1]).empty:
                        return None, [conds[a][0], conds[b][0]]
            return None, [c for c, _ in conds]
        return tuple(box), []

    # --- the steps ---------------------------------------------------------------------
    def run(self) -> CoverageReport:
        tree = self.tree
        opaque = opaque_conditions(tree)
        boxes: list[Box | None] = []
        conflicts: list[list[ThresholdCondition]] = []
        for phase in tree.phases:
            box, conflict = self.phase_box(phase)
            boxes.append(box)
            conflicts.append(conflict)
        exact_phase = [not any(not is_threshold(c) for c in p.conditions) for p in tree.phases]
        # A phase's region is exact when its own conditions are threshold conditions and no
        # earlier phase with sampled conditions can take part of its box.
        region_exact = [
            exact_phase[k] and all(
                exact_phase[j] or boxes[j] is None or boxes[k] is None
                or box_empty(box_intersect(boxes[j], boxes[k]))  # type: ignore[arg-type]
                for j in range(k))
            for k in range(len(tree.phases))
        ]

        # Active regions: subtract earlier exact boxes (an upper bound when earlier phases
        # have sampled conditions; exact otherwise).
        phases: list[PhaseCoverage] = []
        for k, phase in enumerate(tree.phases):
            box = boxes[k]
            region: Region = [] if box is None else [box]
            for j in range(k):
                bj = boxes[j]
                if bj is not None and exact_phase[j]:
                    region = self.subtract(region, bj)
            region = self.merge(region)
            opaque_names = [c.name for c in phase.conditions if not is_threshold(c)]
            pc = PhaseCoverage(k, phase.name, box, region, region_exact[k], opaque_names, None)
            if box is None:
                pc.never_active, pc.reason = True, "contradictory"
            elif not region:
                pc.never_active, pc.reason = True, "shadowed"
            elif region_exact[k]:
                pc.never_active = False
            phases.append(pc)

        # Gaps: states in no box at all.
        gaps: Region = [self.domain]
        for box in boxes:
            if box is not None:
                gaps = self.subtract(gaps, box)
        gaps = self.merge(gaps)

        if opaque:
            self.sample(phases, boxes, exact_phase, gaps)

        for pc in phases:
            phase = tree.phases[pc.index]
            if pc.reason == "contradictory":
                self.contradiction(phase, conflicts[pc.index])
            elif pc.reason == "shadowed":
                self.fully_shadowed(pc, phases, boxes)
            elif pc.exact:
                self.partially_shadowed(pc, phases)
        for box in gaps:
            self.gap(box)
        for phase, box in zip(tree.phases, boxes, strict=True):
            if box is not None:
                self.redundancy(phase)
        for pc in phases:
            if pc.never_active is not True:
                self.out_of_reach(pc)
        self.dataflow(phases)
        self.findings.sort(key=lambda f: (KINDS.index(f.kind), f.line))
        report = CoverageReport(tree, self.space, phases, gaps, self.findings, not opaque,
                                len(self.samples))
        report.sampled = [(s.point, self.truth(s)) for s in self.samples]
        return report

    def gap(self, box: Box) -> None:
        point = self.nice(box)
        failing = []
        for phase in self.tree.phases:
            cond = self.first_failing(phase, point)
            if cond is not None:
                failing.append((phase, cond))
        state = self.state(point, box)
        why = ", ".join(f"{c.name} in {p.name}" for p, c in failing)
        region = self.space.box_text(box)
        self.findings.append(Finding(
            "gap",
            f"{state}: no phase is active, the robot holds (gap: {region}; failing: {why})",
            [c.name for _, c in failing], self.witness(point), state, [box],
            node=self.tree.root_name, line=self.tree.line, file=self.file,
            hint=f"add a phase whose conditions hold where {region}, or end the tree with a "
                 "phase without conditions (e.g. Direct) so the user always has control",
        ))

    def contradiction(self, phase: Phase, conds: list[ThresholdCondition]) -> None:
        texts = " and ".join(f"{c.name} ({condition_text(c)})" for c in conds)
        first = conds[0]
        i, iv = self.space.interval_of(first)
        feature = self.space[i]
        point = self.nice(self.domain)
        hint = ("fix the thresholds so that the conditions can hold together, or remove the "
                "phase")
        if len(conds) == 1:
            witness_text = f"e.g. {self.space.state_text({i: point[i]})}: {first.name} fails"
            message = (f"phase {phase.name} is never active: {texts} can never hold, "
                       f"{feature.key} ranges over {feature.domain_text()} ({witness_text}, as "
                       "everywhere)")
            hint = f"change the op or value of {first.name} so that it can hold"
        else:
            point[i] = nice_point(iv, feature.scale, feature.unit)
            others = ", ".join(c.name for c in conds[1:])
            witness_text = (f"e.g. {self.space.state_text({i: point[i]})}: {first.name} holds "
                            f"but {others} fails")
            message = (f"phase {phase.name} is never active: its conditions {texts} contradict "
                       f"each other ({witness_text})")
        self.findings.append(Finding(
            "never-active", message, [phase.name, *(c.name for c in conds)],
            self.witness(point), witness_text, [], phase=phase.name, node=phase.name,
            line=phase.line, file=phase.source or self.file, reason="contradictory",
            hint=hint,
        ))

    def fully_shadowed(self, pc: PhaseCoverage, phases: list[PhaseCoverage],
                       boxes: list[Box | None]) -> None:
        phase = self.tree.phases[pc.index]
        assert pc.box is not None
        point = self.nice(pc.box)
        at = next(j for j in range(pc.index)
                  if boxes[j] is not None and box_contains(boxes[j], point))  # type: ignore[arg-type]
        covering = [self.tree.phases[j].name for j in range(pc.index)
                    if phases[j].active and region_intersect_box(phases[j].active, pc.box)]
        if not covering:
            covering = [self.tree.phases[at].name]
        state = self.state(point)
        names = ", ".join(covering)
        self.findings.append(Finding(
            "never-active",
            f"phase {phase.name} is never active: wherever its conditions hold, an earlier phase "
            f"({names}) is active (e.g. {state}: {self.tree.phases[at].name} is active)",
            [phase.name, *covering], self.witness(point), state, [pc.box], phase=phase.name,
            node=phase.name, line=phase.line, file=phase.source or self.file, reason="shadowed",
            hint=f"move {phase.name} before {covering[0]}, or narrow the conditions of "
                 f"{names}",
        ))

    def partially_shadowed(self, pc: PhaseCoverage, phases: list[PhaseCoverage]) -> None:
        assert pc.box is not None
        phase = self.tree.phases[pc.index]
        for j in range(pc.index):
            cut = merge_region(region_intersect_box(phases[j].active, pc.box))
            if not cut:
                continue
            other = self.tree.phases[j].name
            point = self.nice(cut[0])
            state = self.state(point, cut[0])
            region = " or ".join(self.space.box_text(b) for b in cut)
            self.findings.append(Finding(
                "shadowed",
                f"phase {phase.name} is shadowed by {other} where {region} (e.g. {state}: the "
                f"conditions of {phase.name} hold, but {other} comes first)",
                [phase.name, other], self.witness(point), state, cut, phase=phase.name,
                node=phase.name, line=phase.line, file=phase.source or self.file,
                reason="partial", extra={"by": other},
            ))

    def redundancy(self, phase: Phase) -> None:
        remaining = [c for c in phase.conditions if is_threshold(c)]
        for cond in list(remaining):
            assert isinstance(cond, ThresholdCondition)
            i, iv = self.space.interval_of(cond)
            same = [c for c in remaining if c is not cond
                    and self.space.interval_of(c)[0] == i]  # type: ignore[arg-type]
            others = self.space[i].domain
            for c in same:
                others = others.intersect(self.space.interval_of(c)[1])  # type: ignore[arg-type]
            if not others.issubset(iv):
                continue
            single = [c for c in same if self.space.interval_of(c)[1].issubset(iv)]  # type: ignore[arg-type]
            feature = self.space[i]
            outside = feature.domain.subtract(iv)
            implied_by = (single[:1] or same) if outside else []
            remaining.remove(cond)
            point = self.nice(self.domain)
            if outside:
                point[i] = nice_point(outside[-1] if iv.bounded_below and not iv.bounded_above
                                      else outside[0], feature.scale, feature.unit)
                state = self.space.state_text({i: point[i]})
                by = ", ".join(c.name for c in implied_by)
                message = (f"{cond.name} ({condition_text(cond)}) is redundant in phase "
                           f"{phase.name}: it is implied by {by} ("
                           + ", ".join(condition_text(c) for c in implied_by)  # type: ignore[arg-type]
                           + f"); where it fails, e.g. {state}, {by} fail"
                           + ("s" if len(implied_by) == 1 else "") + " too")
            else:
                point[i] = nice_point(feature.domain, feature.scale, feature.unit)
                state = self.space.state_text({i: point[i]})
                message = (f"{cond.name} ({condition_text(cond)}) is redundant in phase "
                           f"{phase.name}: it always holds, {feature.key} ranges over "
                           f"{feature.domain_text()} (e.g. {state})")
            self.findings.append(Finding(
                "redundant", message, [cond.name, *(c.name for c in implied_by)],
                {feature.key: point[i]}, state, [], phase=phase.name, node=cond.name,
                line=cond.line, file=phase.source or self.file,
                hint=f"remove {cond.name}, or change its threshold if a different bound was "
                     "meant",
                extra={"implied_by": [c.name for c in implied_by]},
            ))

    def out_of_reach(self, pc: PhaseCoverage) -> None:
        phase = self.tree.phases[pc.index]
        for scan in phase.scans:
            ports = reach_ports(scan)
            if ports is None:
                continue
            obj, target = ports
            i = self.space.index(feature_id(Distance.FEATURE, ports))
            feature = self.space[i]
            far = [b for b in pc.active if not b[i].bounded_above]
            if not far:
                continue
            box = far[0]
            point = self.nice(box)
            point[i] = far_point(box[i], feature.scale)
            approximate = not pc.exact
            if approximate:
                beyond = [s for s in self.samples if self.truth(s) == pc.index
                          and s.point[i] > max(1.5 * feature.scale, box[i].lo)]
                if not beyond:
                    continue
                point = list(beyond[0].point)
            free = [j for j in self.free(box) if j != i]
            state = self.space.state_text([f.rounded(x) for f, x in zip(self.space, point,
                                                                        strict=True)], free)
            where = self.space.box_text(box)
            bound = max(feature.thresholds) if feature.thresholds else 0.5
            self.findings.append(Finding(
                "reach",
                f"acts outside its reach: this {scan.ID} acts toward the {target}, but its phase "
                f"{phase.name} is active however far the {obj} is from the {target} ({where}; "
                f"e.g. {state})" + (" [approximate, from sampled states]" if approximate else ""),
                [phase.name, scan.name], self.witness(point), state, [box],
                approximate=approximate, phase=phase.name, node=scan.name, line=scan.line,
                file=phase.source or self.file,
                hint=f'bound the phase, e.g. <{Distance.ID} a="{obj}" b="{target}" op="le" '
                     f'value="{bound:g}"/>, and give the far states their own phase (e.g. '
                     "Direct)",
                extra={"scan": scan.name, "object": obj, "target": target},
            ))

    def dataflow(self, phases: list[PhaseCoverage]) -> None:
        """Unwritten blackboard reads and filters placed first (:mod:`phast.analysis.dataflow`)."""
        for read in unwritten_reads(self.tree):
            phase, node = read.phase, read.node
            k = self.tree.phases.index(phase)
            point, state = self.unwritten_witness(k)
            route = "; ".join(f"{p} fails at {c}" for p, c in read.path)
            route = f"{route}; " if route else ""
            what = ("leaves the pose as it is" if isinstance(node, Scan)
                    else "fails")
            reached = "active" if isinstance(node, Scan) else "reached"
            elsewhere = (f" ({', '.join(read.writers)} writes it, but not on every path here)"
                         if read.writers else " (no InferGoal writes it)")
            where = f" (e.g. {state})" if state else ""
            self.findings.append(Finding(
                "unwritten",
                f"{node.name} reads {{{read.key}}}, which no InferGoal has written on every "
                f"path to it{elsewhere}: {route}phase {phase.name} is {reached}{where} and "
                f"{node.name} {what} while the entry is empty",
                [phase.name, node.name, *read.writers], self.witness(point) if point else {},
                state, [], phase=phase.name, node=node.name, line=node.line,
                file=phase.source or self.file,
                hint=f"put an InferGoal writing {{{read.key}}} first in the first phase, or "
                     f"before {node.name} in {phase.name}",
                extra={"key": read.key, "path": [{"phase": p, "fails_at": c}
                                                 for p, c in read.path]},
            ))
        for ff in filters_first(self.tree):
            phase, scan = ff.phase, ff.scan
            self.findings.append(Finding(
                "filter-first",
                f"{scan.name} ({scan.ID}) is the first SCAN of phase {phase.name}: it receives "
                f"the {scan.params.get('object', 'object')}'s current pose, where it is now, and "
                "has no motion to filter",
                [phase.name, scan.name], {}, f"phase {phase.name}, SCAN 1 of {len(phase.scans)}",
                [], phase=phase.name, node=scan.name, line=scan.line,
                file=phase.source or self.file,
                hint=f"put {scan.name} after the SCAN whose motion it should filter"
                     + ("" if len(phase.scans) > 1 else ", e.g. after a Direct or FollowPath"),
            ))

    def unwritten_witness(self, k: int) -> tuple[list[float] | None, str]:
        """A state where phase ``k`` is active and every earlier phase fails at its first
        condition (exact threshold conditions only), in words."""
        earlier = self.tree.phases[:k]
        if not all(is_threshold(p.conditions[0]) for p in earlier):
            return None, ""
        for box in self.phase_coverage_boxes(k):
            cut: list[Box] = [box]
            for p in earlier:
                first = p.conditions[0]
                assert isinstance(first, ThresholdCondition)
                i, iv = self.space.interval_of(first)
                keep = []
                for b in cut:
                    for rest in self.domain[i].subtract(iv):
                        part = list(b)
                        part[i] = part[i].intersect(rest)
                        if not part[i].empty:
                            keep.append(tuple(part))
                cut = keep
            if cut:
                point = self.nice(cut[0])
                return point, self.state(point, cut[0])
        return None, ""

    def phase_coverage_boxes(self, k: int) -> Region:
        box, _ = self.phase_box(self.tree.phases[k])
        return [] if box is None else [box]

    # --- sampling ----------------------------------------------------------------------
    def sample(self, phases: list[PhaseCoverage], boxes: list[Box | None],
               exact_phase: list[bool], gaps: Region) -> None:
        world = self.world
        if world is None:
            from phast.scene import load_scene

            world = load_scene().build_world()
        try:
            self.samples = sample_world(self.tree, self.space, world, self.n_samples, self.seed)
        except SamplingError as exc:
            self.findings.append(Finding(
                "sampling",
                f"conditions {', '.join(c.name for c in opaque_conditions(self.tree))} are not "
                f"threshold conditions and the world cannot be sampled for them ({exc}); their "
                "phases are not analysed",
                [c.name for c in opaque_conditions(self.tree)], {}, "", node=self.tree.root_name,
                line=self.tree.line, file=self.file, approximate=True,
                hint="check with --scene naming a scene that has the objects the tree uses",
            ))
            return
        truths = [self.truth(s) for s in self.samples]
        for pc in phases:
            pc.sampled_active = sum(1 for t in truths if t == pc.index)
        n = len(self.samples)
        # Where no exact phase box reaches but a phase with sampled conditions might be active.
        uncovered: Region = [self.domain]
        for box, exact in zip(boxes, exact_phase, strict=True):
            if box is not None and exact:
                uncovered = region_subtract(uncovered, box)
        possible = uncovered
        for g in gaps:
            possible = region_subtract(possible, g)
        possible = merge_region(possible)
        for box in possible:
            hits = [s for s, t in zip(self.samples, truths, strict=True)
                    if t < 0 and box_contains(box, s.point)]
            if not hits:
                continue
            s = hits[0]
            failing = []
            for phase in self.tree.phases:
                cond = self.first_failing(phase, s.point, s)
                if cond is not None:
                    failing.append((phase, cond))
            state = self.sampled_state(s)
            why = ", ".join(f"{c.name} in {p.name}" for p, c in failing)
            self.findings.append(Finding(
                "gap",
                f"{state}: no phase is active, the robot holds (approximate: no phase was active "
                f"in {len(hits)} of {n} sampled states, where {self.space.box_text(box)}; "
                f"failing: {why})",
                [c.name for _, c in failing], self.witness(s.point), state, [box],
                approximate=True, node=self.tree.root_name, line=self.tree.line, file=self.file,
                hint="add a phase that is active there, or end the tree with a phase without "
                     "conditions (e.g. Direct)",
                extra={"sampled_position_m": list(s.position), "sampled_tilt_deg": s.tilt_deg},
            ))
        for pc in phases:
            if pc.never_active is not None:
                continue
            inside = [s for s in self.samples if region_contains(pc.active, s.point)]
            if pc.sampled_active:
                pc.never_active = False
                continue
            if not inside:
                continue
            pc.never_active = True
            pc.reason = "sampled"
            phase = self.tree.phases[pc.index]
            s = inside[0]
            t = self.truth(s)
            cond = self.first_failing(phase, s.point, s)
            state = self.sampled_state(s)
            what = (f"{cond.name} fails" if cond is not None
                    else f"{self.tree.phases[t].name} is active")
            self.findings.append(Finding(
                "never-active",
                f"phase {phase.name} was never active in {n} sampled states, {len(inside)} of "
                f"them where its threshold conditions allow it (approximate; e.g. {state}: "
                f"{what})",
                [phase.name, *pc.opaque], self.witness(s.point), state, pc.active,
                approximate=True, phase=phase.name, node=phase.name, line=phase.line,
                file=phase.source or self.file, reason="sampled",
                hint="check the conditions of the phase and of the phases before it",
            ))
        for phase in self.tree.phases:
            for cond in phase.conditions:
                if is_threshold(cond):
                    continue
                rest = [c for c in phase.conditions if c is not cond]
                where = [s for s in self.samples if all(self.holds(c, s.point, s) for c in rest)]
                if len(where) < 30 or not all(s.holds[id(cond)] for s in where):
                    continue
                s = where[0]
                state = self.sampled_state(s)
                self.findings.append(Finding(
                    "redundant",
                    f"{cond.name} ({cond.ID}) held in all {len(where)} sampled states where the "
                    f"other conditions of phase {phase.name} hold (approximate; e.g. {state})",
                    [cond.name, *(c.name for c in rest)], self.witness(s.point), state, [],
                    approximate=True, phase=phase.name, node=cond.name, line=cond.line,
                    file=phase.source or self.file,
                    hint=f"remove {cond.name} if it is meant to be implied",
                    extra={"implied_by": [c.name for c in rest]},
                ))


def start_in_gap(report: CoverageReport, world: World, file: str = "") -> Finding | None:
    """A finding when no phase of ``report``'s tree is active in ``world``'s state (a scene's
    start: the robot would hold from the first tick), with that state as its witness; ``None``
    when a phase is active there, or when a condition cannot be judged before the trial has
    run (it reads a blackboard entry nothing has written yet)."""
    from phast.palette.base import compile_node
    from phast.palette.blackboard import Blackboard

    tree = report.tree
    board = Blackboard()
    values: dict[int, float] = {}
    failing: list[tuple[Phase, Condition]] = []
    try:
        for phase in tree.phases:
            first_failing = None
            for cond in phase.conditions:
                if isinstance(cond, ThresholdCondition) and cond.FEATURE:
                    i = report.space.index(condition_feature_id(cond))
                    values.setdefault(i, float(cond.measure_with(world, board)()))
                if first_failing is None and not compile_node(cond, world, board)():
                    first_failing = cond
            if first_failing is None:
                return None  # this phase is active at the start
            failing.append((phase, first_failing))
    except Exception:  # a condition that cannot be judged on a world alone (a user's, a read)
        return None
    state = report.space.state_text({i: round(v, 2) for i, v in values.items()}) \
        or "the scene's start state"
    why = ", ".join(f"{c.name} in {p.name}" for p, c in failing)
    return Finding(
        "start",
        f"the scene starts where no phase is active ({state}): the robot holds from the first "
        f"tick and the user cannot move it (failing: {why})",
        [c.name for _, c in failing],
        {report.space[i].key: v for i, v in sorted(values.items())}, state,
        node=tree.root_name, line=tree.line, file=file or tree.source,
        hint="add a phase that is active at the start (or widen a phase's conditions to "
             "include it), or end the tree with a phase without conditions")


def analyze(tree: PhastTree, world: World | None = None, *, samples: int = 4000,
            seed: int = 0) -> CoverageReport:
    """The coverage of ``tree`` (see the module documentation).

    ``world`` is needed only for conditions that are not threshold conditions: it is sampled
    (``samples`` states, deterministic for a ``seed``); without one the default scene is used.
    """
    return _Analysis(tree, world, samples, seed).run()


__all__ = ["CoverageReport", "CoverageTooComplex", "Finding", "PhaseCoverage", "analyze",
           "start_in_gap"]
