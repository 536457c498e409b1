"""Coverage analysis: exact phase regions, gaps, unreachable phases, redundancy, reach."""

from __future__ import annotations

import itertools
import math
import random
import struct
from collections.abc import Sequence

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from phast.analysis import CoverageReport, analyze
from phast.analysis.intervals import (
    Interval,
    box_contains,
    box_subtract,
    far_point,
    merge_region,
    nice_point,
    region_contains,
)
from phast.analysis.phasemap import draw_phase_map
from phast.formats.btcpp import load_tree, load_tree_string
from phast.palette.base import Condition, ThresholdCondition
from phast.palette.ports import Port
from phast.palette.registry import PALETTE
from phast.scene import load_scene
from phast.tree import PhastTree
from phast.world import World

DIST = "distance(bottle,cup)"
TILT = "tilt(bottle)"


# --- building trees ------------------------------------------------------------------------


def d(op: str, value: float, name: str = "") -> str:
    n = f' name="{name}"' if name else ""
    return f'<Distance{n} a="bottle" b="cup" op="{op}" value="{value:g}"/>'


def t(op: str, value: float, name: str = "") -> str:
    n = f' name="{name}"' if name else ""
    return f'<Tilt{n} object="bottle" op="{op}" value="{value:g}"/>'


def xml(*phases: Sequence[str], scan: str = '<Direct object="bottle"/>') -> str:
    body = "".join(
        f'<Sequence name="p{k}">{"".join(conds)}{scan}</Sequence>' for k, conds in enumerate(phases)
    )
    return ('<?xml version="1.0"?>\n<root BTCPP_format="4">\n<BehaviorTree ID="T">\n'
            f'<Fallback name="root">\n{body}\n</Fallback>\n</BehaviorTree>\n</root>\n')


def load(text: str, registry=PALETTE) -> PhastTree:
    result = load_tree_string(text, registry=registry)
    assert result.tree is not None, [x.format() for x in result.diagnostics]
    return result.tree


def report_of(*phases: Sequence[str], **kw: str) -> CoverageReport:
    return analyze(load(xml(*phases, **kw)))


def point(report: CoverageReport, **values: float) -> list[float]:
    keys = {"distance": DIST, "tilt": TILT}
    by_key = {keys[k]: v for k, v in values.items()}
    return [by_key[f.key] for f in report.space]


def brute(tree: PhastTree, report: CoverageReport, p: Sequence[float]) -> int:
    """The active phase at feature point ``p``, straight from the conditions' own tests."""
    values = {f.id: x for f, x in zip(report.space, p, strict=True)}
    for k, phase in enumerate(tree.phases):
        ok = True
        for cond in phase.conditions:
            assert isinstance(cond, ThresholdCondition)
            fid = f"{cond.FEATURE}({','.join(sorted(cond.objects()))})"
            if not cond.holds(values[fid]):
                ok = False
                break
        if ok:
            return k
    return -1


def witness_point(report: CoverageReport, witness: dict[str, float]) -> list[float]:
    return [witness[f.key] for f in report.space]


# --- intervals -----------------------------------------------------------------------------


def test_interval_bounds_are_exact():
    lt = Interval.from_op("lt", 0.2)
    le = Interval.from_op("le", 0.2)
    gt = Interval.from_op("gt", 0.2)
    assert not lt.contains(0.2) and le.contains(0.2) and not gt.contains(0.2)
    assert lt.issubset(le) and not le.issubset(lt)
    assert lt.union(gt) is None
    assert le.union(gt) == Interval()
    gap = Interval().subtract(lt)[0].subtract(gt)
    assert gap == [Interval.point(0.2)]
    assert Interval(0.2, 0.2, True, False).empty
    assert Interval.closed(0.0, 1.0).subtract(Interval(0.0, 1.0, False, False)) == [
        Interval.point(0.0), Interval.point(1.0)]


def test_box_subtract_is_a_disjoint_cover():
    a = (Interval.closed(0.0, 1.0), Interval.closed(0.0, 180.0))
    b = (Interval(0.2, 0.5, True, False), Interval(30.0, 180.0, False, True))
    pieces = box_subtract(a, b)
    rng = random.Random(1)
    for _ in range(2000):
        p = (rng.choice([0.0, 0.2, 0.5, 1.0, rng.random()]),
             rng.choice([0.0, 30.0, 180.0, 180 * rng.random()]))
        inside = [box_contains(x, p) for x in pieces]
        assert sum(inside) <= 1
        assert any(inside) == (box_contains(a, p) and not box_contains(b, p))
    merged = merge_region(pieces)
    assert len(merged) <= len(pieces)


def test_nice_points_are_round_and_inside():
    assert nice_point(Interval(0.5, math.inf), 0.5, "m") == pytest.approx(0.7)
    assert nice_point(Interval(30.0, 180.0, False, True), 30, "deg") == 90.0
    assert nice_point(Interval(0.0, 30.0, True, True), 30, "deg") == 15.0
    assert nice_point(Interval.point(0.2)) == 0.2
    assert nice_point(Interval(0.2, 0.5, True, True), 0.5, "m") in (pytest.approx(0.3),
                                                                     pytest.approx(0.4))
    tiny = Interval(0.1, 0.1 + 1e-9)
    assert tiny.contains(nice_point(tiny))
    assert far_point(Interval(0.5, math.inf), 0.5) == 1.0


# --- findings with known answers -------------------------------------------------------------


def test_known_gap_with_witness_and_nodes():
    rep = report_of([d("le", 0.5, "near")], [d("gt", 0.8, "far")])
    [gap] = rep.gaps
    assert gap.region and rep.space.box_text(gap.region[0]) == "0.5 < distance(bottle,cup) ≤ 0.8 m"
    w = gap.witness[DIST]
    assert 0.5 < w <= 0.8 and round(w, 1) == w
    assert gap.nodes == ["near", "far"]
    assert "no phase is active" in gap.message and f"bottle {w:.2f} m from the cup" in gap.message
    assert not gap.approximate
    assert rep.phase_at(witness_point(rep, gap.witness)) == -1


@pytest.mark.parametrize(("first", "second", "gap"), [
    (("lt", 0.2), ("gt", 0.2), True),
    (("lt", 0.2), ("ge", 0.2), False),
    (("le", 0.2), ("gt", 0.2), False),
    (("le", 0.2), ("ge", 0.2), False),
])
def test_a_gap_of_one_boundary_value(first, second, gap):
    rep = report_of([d(*first, "a")], [d(*second, "b")])
    if not gap:
        assert rep.gaps == [] and rep.warnings == []
        return
    [g] = rep.gaps
    assert g.witness == {DIST: 0.2}
    assert "bottle 0.20 m from the cup" in g.witness_text
    assert "distance(bottle,cup) = 0.2 m" in g.message
    assert rep.phase_at([0.2]) == -1 and rep.phase_at([0.19999]) == 0 and rep.phase_at([0.2001]) == 1


def test_gap_in_two_features_has_a_picturable_witness():
    rep = report_of([d("le", 0.5)], [t("le", 30)])
    [gap] = rep.gaps
    assert gap.witness == {DIST: pytest.approx(0.7), TILT: 90.0}
    assert gap.witness_text == "bottle 0.70 m from the cup, tilted 90°"


def test_gap_that_does_not_depend_on_a_feature_says_so():
    rep = report_of([d("le", 0.5), t("le", 30)], [d("le", 0.5), t("gt", 30)])
    [gap] = rep.gaps
    assert gap.witness_text == "bottle 0.70 m from the cup, at any tilt"


def test_full_shadowing_names_the_covering_phase():
    rep = report_of([d("le", 0.5)], [d("lt", 0.3)])
    [u] = rep.unreachable
    assert u.phase == "p1" and u.reason == "shadowed" and "p0" in u.nodes
    assert rep.phases[1].never_active is True and rep.phases[1].active == []
    p = witness_point(rep, u.witness)
    assert p[0] < 0.3 and rep.phase_at(p) == 0
    assert "never active" in u.message


def test_full_shadowing_by_the_union_of_earlier_phases():
    rep = report_of([d("le", 0.3)], [d("gt", 0.3)], [t("gt", 30)])
    [u] = rep.unreachable
    assert u.phase == "p2" and u.reason == "shadowed"
    assert set(u.nodes) >= {"p2", "p0", "p1"}
    assert rep.gaps == []


def test_partial_shadowing_is_information_with_a_witness():
    rep = report_of([d("le", 0.5)], [d("lt", 0.8)])
    assert rep.unreachable == [] and rep.warnings == [rep.gaps[0]]
    [s] = rep.shadowed
    assert s.phase == "p1" and s.extra["by"] == "p0"
    p = witness_point(rep, s.witness)
    assert p[0] <= 0.5 and rep.phase_at(p) == 0
    assert [rep.space.box_text(b) for b in rep.phases[1].active] == [
        "0.5 < distance(bottle,cup) < 0.8 m"]


def test_contradictory_conditions():
    rep = report_of([t("gt", 30, "tilted"), d("lt", 0.5), t("le", 20, "upright")],
                    [])
    [u] = rep.unreachable
    assert u.reason == "contradictory" and u.nodes == ["p0", "tilted", "upright"]
    assert u.witness[TILT] > 30
    assert "contradict" in u.message
    assert rep.phases[0].box is None and rep.phases[1].active != []


@pytest.mark.parametrize("cond", [d("lt", 0.0, "never"), t("gt", 180, "never")])
def test_a_condition_outside_its_feature_domain_is_never_true(cond):
    rep = report_of([cond], [])
    [u] = rep.unreachable
    assert u.reason == "contradictory" and u.nodes == ["p0", "never"]
    assert "can never hold" in u.message


def test_redundant_condition_is_implied_by_another():
    rep = report_of([d("lt", 0.3, "close"), d("le", 0.5, "near"), t("le", 30)], [])
    [r] = rep.redundant
    assert r.node == "near" and r.extra["implied_by"] == ["close"]
    assert r.witness[DIST] > 0.5  # near fails there, and so does close
    assert "redundant" in r.message and "close" in r.message


def test_duplicate_conditions_report_one_of_them():
    rep = report_of([t("gt", 30, "a"), t("gt", 30, "b")], [])
    [r] = rep.redundant
    assert r.node == "a" and r.extra["implied_by"] == ["b"]


@pytest.mark.parametrize(("ops", "redundant"), [
    (("lt", "le"), "c1"),  # x < 0.5 implies x ≤ 0.5
    (("le", "lt"), "c0"),
    (("ge", "gt"), "c0"),
])
def test_redundancy_respects_open_and_closed_bounds(ops, redundant):
    rep = report_of([d(ops[0], 0.5, "c0"), d(ops[1], 0.5, "c1")], [])
    assert [r.node for r in rep.redundant] == [redundant]


def test_a_condition_true_on_the_whole_domain_is_redundant():
    rep = report_of([d("ge", 0.0, "always"), t("le", 30)], [])
    [r] = rep.redundant
    assert r.node == "always" and "always holds" in r.message and r.extra["implied_by"] == []


def test_gap_free_tree_has_no_findings():
    rep = report_of([d("lt", 0.2)], [d("ge", 0.2), t("le", 30)], [d("ge", 0.2), t("gt", 30)])
    assert rep.findings == []
    assert rep.exact
    assert rep.summary().endswith("no gaps, every phase can be active")


# --- reach -----------------------------------------------------------------------------------

ROTATE = '<RotateAbout name="turn" object="bottle" point="neck" target="cup"/>'


def test_scan_toward_a_target_active_at_any_distance():
    rep = report_of([d("lt", 0.2)], [t("le", 30)], scan=ROTATE)
    [r] = rep.reach
    assert r.phase == "p1" and r.node == "turn" and r.nodes == ["p1", "turn"]
    assert r.witness[DIST] >= 1.0 and r.witness[TILT] <= 30
    assert "outside its reach" in r.message


def test_scan_toward_a_target_with_bounded_distance_is_fine():
    rep = report_of([d("lt", 0.2)], [d("le", 0.5)], [], scan=ROTATE)
    assert [r.phase for r in rep.reach] == ["p2"]


def test_reach_without_any_distance_condition():
    rep = report_of([t("le", 30)], scan=ROTATE)
    assert [f.key for f in rep.space] == [TILT, DIST]
    [r] = rep.reach
    assert r.witness[DIST] >= 1.0


# --- the shipped trees -------------------------------------------------------------------------


def test_pour_paper_has_the_hole_far_and_tilted_and_acts_far_when_upright(pour_paper_path):
    rep = analyze(load_tree(pour_paper_path).tree)
    assert rep.exact
    [gap] = rep.gaps
    assert rep.space.box_text(gap.region[0]) == f"{DIST} > 0.5 m and {TILT} > 30°"
    assert gap.witness == {DIST: pytest.approx(0.7), TILT: 90.0}
    assert gap.witness_text == "bottle 0.70 m from the cup, tilted 90°"
    assert gap.nodes == ["near_cup", "close", "upright"]
    [reach] = rep.reach
    assert reach.phase == "rotate_neck" and reach.node == "rotate_about_neck"
    assert reach.witness[DIST] > 0.5 and reach.witness[TILT] <= 30
    assert rep.unreachable == [] and rep.redundant == []
    assert [x.rule for x in rep.diagnostics()] == ["coverage-gap", "out-of-reach"]


def test_pour_is_a_partition_of_the_plane(pour_path):
    rep = analyze(load_tree(pour_path).tree)
    assert rep.gaps == [] and rep.unreachable == [] and rep.redundant == [] and rep.reach == []
    assert rep.gap_region == []
    assert all(pc.active for pc in rep.phases)


# --- sampled conditions --------------------------------------------------------------------------


class Above(Condition):
    """SUCCESS when ``object``'s origin is higher than ``value`` metres (not a threshold
    condition: the analysis samples it)."""

    ID = "Above"
    PORTS = (Port("object", "object", "the object"),
             Port("value", "float", "height", unit="m", low=-10.0, high=10.0))

    def compile(self, world: World):
        obj = world.get(self.params["object"])
        z = float(self.params["value"])
        return lambda: obj.pose.position[2] > z


@pytest.fixture
def registry():
    reg = PALETTE.copy()
    reg.register(Above)
    return reg


def test_sampled_conditions_give_approximate_findings(registry):
    world = load_scene().build_world()
    tree = load(xml([d("le", 0.5), '<Above name="high" object="bottle" value="0.3"/>'],
                    [d("gt", 0.5)]), registry)
    rep = analyze(tree, world, samples=1500, seed=3)
    assert not rep.exact and rep.samples == 1500
    assert rep.gap_region == []  # no exact gap: only the sampled condition can fail
    [gap] = rep.gaps
    assert gap.approximate and "approximate" in gap.message and "high" in gap.nodes
    x, y, z = gap.extra["sampled_position_m"]
    cup = world.get("cup").pose.position
    assert math.dist((x, y, z), cup) <= 0.5 and z <= 0.3  # really no phase is active there
    assert gap.witness[DIST] == pytest.approx(math.dist((x, y, z), cup))
    assert rep.phases[0].opaque == ["high"] and rep.phases[1].opaque == []
    # the second phase's box does not meet the first one's: its region stays exact
    assert not rep.phases[0].exact and rep.phases[1].exact
    assert rep.phases[1].never_active is False
    assert any(active < 0 for _, active in rep.sampled)


def test_a_region_behind_a_sampled_phase_is_not_exact(registry):
    tree = load(xml([d("le", 0.5), '<Above name="high" object="bottle" value="0.3"/>'],
                    [t("le", 30)], []), registry)
    rep = analyze(tree, samples=800)
    assert [pc.exact for pc in rep.phases] == [False, False, False]
    assert rep.gaps == []  # the last phase takes every state the others leave
    assert [pc.never_active for pc in rep.phases] == [False, False, False]


def test_a_sampled_condition_that_never_holds(registry):
    tree = load(xml(['<Above name="sky" object="bottle" value="9"/>'], []), registry)
    rep = analyze(tree, samples=500)
    [u] = rep.unreachable
    assert u.approximate and u.phase == "p0" and "sky" in u.nodes
    assert rep.phases[1].never_active is False


def test_sampling_without_the_objects_is_reported(registry):
    tree = load(xml(['<Above name="high" object="kettle" value="0"/>'], []), registry)
    rep = analyze(tree, samples=100)
    [note] = rep.of("sampling")
    assert "kettle" in note.message and note.approximate


# --- agreement with brute force on random trees ------------------------------------------------

DISTANCES = [0.0, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0]
TILTS = [0.0, 15.0, 30.0, 45.0, 90.0, 135.0, 180.0]
OPS = ["lt", "le", "gt", "ge"]

condition = st.one_of(
    st.tuples(st.just("d"), st.sampled_from(OPS), st.sampled_from(DISTANCES)),
    st.tuples(st.just("t"), st.sampled_from(OPS), st.sampled_from(TILTS)),
)
trees = st.lists(st.lists(condition, min_size=0, max_size=3), min_size=1, max_size=4)


def classes(report: CoverageReport, i: int) -> list[float]:
    """One value from every class of feature ``i`` that the thresholds distinguish."""
    f = report.space[i]
    marks = sorted({*f.thresholds, *(b for b in (f.domain.lo, f.domain.hi) if math.isfinite(b))})
    out = list(marks)
    out += [(a + b) / 2 for a, b in itertools.pairwise(marks)]
    if not f.domain.bounded_above:
        out.append(marks[-1] + 1.0)
    return [x for x in out if f.domain.contains(x)]


def grid(report: CoverageReport) -> list[list[float]]:
    points: list[list[float]] = [[]]
    for i in range(len(report.space)):
        points = [[*p, x] for p in points for x in classes(report, i)]
    return points


def conj(tree: PhastTree, report: CoverageReport, k: int, p: Sequence[float],
         skip: set[str]) -> bool:
    values = {f.id: x for f, x in zip(report.space, p, strict=True)}
    for cond in tree.phases[k].conditions:
        if cond.name in skip:
            continue
        assert isinstance(cond, ThresholdCondition)
        if not cond.holds(values[f"{cond.FEATURE}({','.join(sorted(cond.objects()))})"]):
            return False
    return True


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec=trees, seed=st.integers(0, 2**16))
@pytest.mark.slow
def test_findings_agree_with_brute_force(spec, seed):
    phases = []
    for k, conds in enumerate(spec):
        phases.append([(d if kind == "d" else t)(op, v, f"c{k}_{j}")
                       for j, (kind, op, v) in enumerate(conds)])
    tree = load(xml(*phases))
    rep = analyze(tree)
    assert rep.exact
    rng = random.Random(seed)
    points = grid(rep)
    for _ in range(60):
        points.append([rng.uniform(f.domain.lo, f.domain.hi if f.domain.bounded_above else 2.0)
                       for f in rep.space])
    gap_regions = [b for g in rep.gaps for b in g.region]
    seen = set()
    for p in points:
        truth = brute(tree, rep, p)
        seen.add(truth)
        assert rep.phase_at(p) == truth, (p, truth)
        assert region_contains(rep.gap_region, p) == (truth == -1)
        assert region_contains(gap_regions, p) == (truth == -1)
    for g in rep.gaps:
        w = witness_point(rep, g.witness)
        assert brute(tree, rep, w) == -1 and region_contains(g.region, w)
    never = {u.phase for u in rep.unreachable}
    for pc in rep.phases:
        assert (pc.name in never) == (pc.index not in seen), pc.name
        assert (pc.active == []) == (pc.index not in seen)
        assert pc.never_active == (pc.index not in seen)
    for s in rep.shadowed:
        k = next(pc.index for pc in rep.phases if pc.name == s.phase)
        w = witness_point(rep, s.witness)
        assert conj(tree, rep, k, w, set())
        assert tree.phases[brute(tree, rep, w)].name == s.extra["by"]
    redundant: dict[str, set[str]] = {}
    for r in rep.redundant:
        redundant.setdefault(r.phase, set()).add(r.node)
        i = next(i for i, f in enumerate(rep.space) if f.key in r.witness)
        cond = next(c for c in tree.phase(r.phase).conditions if c.name == r.node)
        assert isinstance(cond, ThresholdCondition)
        assert not cond.holds(r.witness[rep.space[i].key]) or "always holds" in r.message
    for k, phase in enumerate(tree.phases):
        if rep.phases[k].box is None:
            continue
        skip = redundant.get(phase.name, set())
        full = [conj(tree, rep, k, p, set()) for p in points]
        assert full == [conj(tree, rep, k, p, skip) for p in points]
        for cond in phase.conditions:
            if cond.name not in skip:
                assert full != [conj(tree, rep, k, p, skip | {cond.name}) for p in points], \
                    cond.name


# --- phase maps -------------------------------------------------------------------------------


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_phase_map_of_pour_paper(tmp_path, pour_paper_path):
    rep = analyze(load_tree(pour_paper_path).tree)
    out = tmp_path / "map.png"
    lines = draw_phase_map(rep, out)
    assert lines == [f"{DIST} × {TILT}"]
    w, h = png_size(out)
    assert w > 600 and h > 400


@pytest.mark.slow
def test_phase_map_with_three_features_has_a_panel_per_pair(tmp_path):
    rep = report_of([d("le", 0.5), '<Tilt object="cup" op="lt" value="10"/>'], [t("le", 30)])
    assert len(rep.space) == 3
    out = tmp_path / "map.png"
    lines = draw_phase_map(rep, out, ["distance", "tilt"])
    assert len(lines) == 3
    assert all(" at " in line for line in lines)  # the third feature is fixed at a stated value
    wide, _ = png_size(out)
    single = tmp_path / "one.png"
    draw_phase_map(rep, single, ["distance", "tilt(bottle)"])
    assert png_size(single)[0] < wide


def test_phase_map_rejects_unknown_features(tmp_path, pour_paper_path):
    rep = analyze(load_tree(pour_paper_path).tree)
    with pytest.raises(ValueError, match="no feature 'height'"):
        draw_phase_map(rep, tmp_path / "m.png", ["height"])
    with pytest.raises(ValueError, match="png"):
        draw_phase_map(rep, tmp_path / "m.txt")


def test_distance_is_the_same_feature_whichever_object_comes_first():
    rep = report_of([d("le", 0.5)], ['<Distance a="cup" b="bottle" op="gt" value="0.5"/>'])
    assert [f.key for f in rep.space] == [DIST]
    assert rep.findings == []
