"""What the run view says when the robot does not follow the input (phast.studio.hints and
the stream's ``ignored`` and ``phase_hints``, phast.studio.stream)."""

from __future__ import annotations

import json

import numpy as np

from phast.controller import TreeController
from phast.formats.btcpp import load_tree_string
from phast.runtime.trial import TrialConfig, run_trial
from phast.scene import load_scene
from phast.studio.hints import phase_hints, scan_hint
from phast.studio.stream import IGNORED_TICKS, FrameStream

TIP_ONLY = """<root BTCPP_format="4">
  <BehaviorTree ID="TipOnly">
    <Fallback name="pour">
      <Sequence name="tip">
        <RotateAbout name="tip_it" object="bottle" point="centre" target="cup"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
"""

NEAR_ONLY = TIP_ONLY.replace('<Sequence name="tip">', '<Sequence name="approach">\n'
                             '        <Distance name="near" a="bottle" b="cup" op="le" '
                             'value="0.5"/>').replace(
    '<RotateAbout name="tip_it" object="bottle" point="centre" target="cup"/>',
    '<ProjectToLine name="to_cup" object="bottle" target="cup"/>')


def tree(xml: str):
    result = load_tree_string(xml, "t.xml")
    assert result.tree is not None, result.diagnostics
    return result.tree


def test_each_phase_says_what_input_its_scans_answer_to_with_the_nodes_ports():
    (tip,) = phase_hints(tree(TIP_ONLY))
    assert tip.startswith("RotateAbout tip_it: only tips the bottle about its centre")
    assert "pull back to right it; it stops at upright" in tip and "{" not in tip
    (near,) = phase_hints(tree(NEAR_ONLY))
    assert "only along the line to the cup" in near
    assert phase_hints(None) == []


def test_a_scan_of_the_users_own_is_described_by_its_docstring():
    from phast import Port, Scan

    class Lift(Scan):
        """Move straight up with the input's z.

        More maths here."""
        ID = "LiftForHints"
        PORTS = (Port("object", "object", "the controlled object"),)

    assert scan_hint(Lift("lift", object="bottle")) == \
        "LiftForHints lift: Move straight up with the input's z."


def run_with_input(xml: str, u: tuple[float, float, float], tmp_path, seconds: float = 1.0):
    csv = tmp_path / "u.csv"
    csv.write_text("t,ux,uy,uz\n" + "".join(
        f"{k * 0.01:.2f},{u[0]},{u[1]},{u[2]}\n" for k in range(int(seconds * 100) + 5)))
    messages: list[tuple[str, dict]] = []
    stream = FrameStream(lambda kind, text: messages.append((kind, json.loads(text))))
    run_trial(TrialConfig(TreeController(tree(xml)), load_scene(), f"replay:{csv}",
                          duration_s=seconds), observers=[stream])
    start = next(m for k, m in messages if k == "start")
    frames = [m for k, m in messages if k == "frame"]
    return start, frames


def test_the_stream_says_when_the_active_phase_ignores_the_input(tmp_path):
    world = load_scene().build_world()
    towards = np.subtract(world.get("cup").pose.position, world.get("bottle").pose.position)
    towards[2] = 0.0
    back = tuple(float(c) for c in -towards / np.linalg.norm(towards))
    start, frames = run_with_input(TIP_ONLY, back, tmp_path)  # upright: pulling back is nothing
    assert start["phase_hints"] == phase_hints(tree(TIP_ONLY))
    late = [f for f in frames if f["k"] > IGNORED_TICKS + 2]
    assert late and all(f["ignored"] and f["active"] == 0 for f in late)
    early = [f for f in frames if 0 <= f["k"] < IGNORED_TICKS - 1]
    assert early and not any(f["ignored"] for f in early)
    forward = tuple(-c for c in back)  # pushing towards the cup tips it: not ignored
    _, frames = run_with_input(TIP_ONLY, forward, tmp_path)
    assert not any(f["ignored"] for f in frames)


def test_the_stream_reports_no_phase_active_from_the_start(tmp_path):
    _, frames = run_with_input(NEAR_ONLY, (1.0, 0.0, 0.0), tmp_path, seconds=0.5)
    assert all(f["active"] == -1 and f["phase"] is None for f in frames if f["k"] > 0)
