"""The checker's dataflow findings (phast.analysis.dataflow), each with its witness."""

from __future__ import annotations

from pathlib import Path

from phast.analysis import analyze
from phast.formats.btcpp import load_tree

ROOT = Path(__file__).resolve().parents[1]


def tree(tmp_path: Path, body: str):
    path = tmp_path / "t.xml"
    path.write_text(f'<root BTCPP_format="4"><BehaviorTree ID="T"><Fallback name="root">{body}'
                    "</Fallback></BehaviorTree></root>")
    result = load_tree(path)
    assert result.tree is not None, [d.format() for d in result.diagnostics]
    return result.tree


INFER = '<InferGoal name="infer" object="bottle" candidates="cup,cup_b" output="{goal}"/>'


def test_a_scan_reading_an_entry_no_path_writes_is_found_with_the_path(tmp_path):
    t = tree(tmp_path,
             '<Sequence name="far"><Distance name="far_away" a="bottle" b="cup" op="gt" '
             'value="0.3"/><Direct name="move" object="bottle"/></Sequence>'
             '<Sequence name="near"><Distance name="close" a="bottle" b="cup" op="lt" '
             f'value="0.3"/>{INFER.replace("infer", "late")}'
             '<ProjectToLine name="go" object="bottle" target="{goal}"/></Sequence>'
             '<Sequence name="rest"><ProjectToLine name="guess" object="bottle" '
             'target="{goal}"/></Sequence>')
    report = analyze(t)
    found = report.of("unwritten")
    assert [f.node for f in found] == ["guess"]
    f = found[0]
    assert f.extra["key"] == "goal"
    assert f.extra["path"] == [{"phase": "far", "fails_at": "far_away"},
                               {"phase": "near", "fails_at": "close"}]
    assert "late writes it, but not on every path here" in f.message
    assert "leaves the pose as it is" in f.message
    assert f.diagnostic().rule == "unwritten-read"


def test_a_writer_first_in_an_earlier_phase_covers_every_path(tmp_path):
    t = tree(tmp_path,
             f'<Sequence name="sure">{INFER}<ProjectToLine name="go" object="bottle" '
             'target="{goal}"/></Sequence>'
             '<Sequence name="rest"><Distance name="near" a="bottle" b="{goal}" op="lt" '
             'value="0.2"/><RotateAbout name="tip" object="bottle" point="centre" '
             'target="{goal}"/></Sequence>'
             '<Sequence name="free"><Direct name="move" object="bottle"/></Sequence>')
    assert analyze(t).of("unwritten") == []


def test_a_condition_reading_before_any_write_is_found_with_a_state(tmp_path):
    t = tree(tmp_path,
             '<Sequence name="far"><Distance name="far_from_goal" a="bottle" b="{goal}" op="gt" '
             'value="0.3"/><Direct name="move" object="bottle"/></Sequence>'
             f'<Sequence name="near">{INFER}<ProjectToLine name="go" object="bottle" '
             'target="{goal}"/></Sequence>')
    found = analyze(t).of("unwritten")
    assert [f.node for f in found] == ["far_from_goal"]
    assert "fails while the entry is empty" in found[0].message
    assert "no InferGoal has written" in found[0].message
    assert found[0].witness_text  # a state where the phase is reached
    assert "distance(bottle,{goal})" in found[0].witness


def test_a_keep_out_first_in_a_phase_filters_nothing(tmp_path):
    t = tree(tmp_path,
             '<Sequence name="guarded"><KeepOut name="guard" object="bottle" obstacle="cup"/>'
             '<Direct name="move" object="bottle"/></Sequence>'
             '<Sequence name="ok"><Direct name="move2" object="bottle"/><KeepOut name="guard2" '
             'object="bottle" obstacle="cup"/></Sequence>')
    found = analyze(t).of("filter-first")
    assert [(f.phase, f.node) for f in found] == [("guarded", "guard")]
    assert "has no motion to filter" in found[0].message
    assert found[0].witness_text == "phase guarded, SCAN 1 of 2"
    assert found[0].diagnostic().rule == "filter-first"


def test_the_shipped_trees_have_no_such_findings():
    for name in ("pour", "pour_paper", "serve", "pour_choice"):
        result = load_tree(ROOT / "activities" / f"{name}.xml")
        assert result.tree is not None
        report = analyze(result.tree)
        assert report.of("unwritten") == [] and report.of("filter-first") == [], name


def test_the_new_features_are_read_as_a_person_pictures_them(tmp_path):
    t = tree(tmp_path,
             '<Sequence name="late"><PathProgress name="far_along" object="cup" path="route" '
             'op="ge" value="0.5"/><FollowPath name="follow" object="cup" path="route"/>'
             '</Sequence>'
             '<Sequence name="clear"><Clearance name="roomy" object="cup" obstacle="vase" '
             'op="gt" value="0.05"/><Direct name="move" object="cup"/></Sequence>')
    gap = analyze(t).gaps[0]
    assert "cup" in gap.witness_text and "% along the route" in gap.witness_text
    assert "clear of the vase" in gap.witness_text
    assert set(gap.witness) == {"progress(cup,route)", "clearance(cup,vase)"}
