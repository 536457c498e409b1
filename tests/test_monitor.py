"""The live tree view: statuses, condition values against thresholds, plain fallback."""

from __future__ import annotations

import io
import math

from rich.console import Console

from phast import geometry as g
from phast.formats.btcpp import read_tree
from phast.observers.live import TreeMonitor


def place(world, distance_m, tilt_deg):
    cup = world.pose_of("cup").position
    q = g.quat_from_axis_angle((0.0, -1.0, 0.0), math.radians(tilt_deg))
    world.get("bottle").pose = g.Pose((cup[0] + distance_m, cup[1], cup[2]), q)


def test_render_shows_statuses_and_thresholds(world, pour_paper_path):
    compiled = read_tree(pour_paper_path).compile(world)
    place(world, 0.15, 45.0)
    tick = compiled.tick((-1.0, 0.0, 0.0), 0.01)
    buf = io.StringIO()
    console = Console(file=buf, width=160, force_terminal=False, color_system=None)
    monitor = TreeMonitor(compiled, console=console,
                          extra=lambda: [("poured", "12 ml"), ("spilled", "0 ml")])
    monitor.update(0.5, tick, (-1.0, 0.0, 0.0))
    console.print(monitor.render())
    text = buf.getvalue()
    assert "active: rotate_base" in text
    assert "distance 0.15 m < 0.20 ✓" in text
    assert "distance 0.15 m ≥ 0.20 ✗" in text
    assert "tilt 45.00 deg > 30.00 ✓" in text
    assert "poured 12 ml" in text
    # Skipped nodes are marked as not ticked.
    neck_row = next(line for line in text.splitlines() if "rotate_about_neck" in line)
    assert "·" in neck_row


def test_plain_lines_when_not_a_terminal(world, pour_path):
    compiled = read_tree(pour_path).compile(world)
    buf = io.StringIO()
    console = Console(file=buf, width=200, force_terminal=False, color_system=None)
    asked = []

    def extra():
        asked.append(1)
        return [("poured", "0 ml")]

    with TreeMonitor(compiled, console=console, plain_period_s=1.0, extra=extra) as monitor:
        assert not monitor.live_mode
        for k in range(300):  # 3 s at 100 Hz
            tick = compiled.tick((0.0, 0.0, 0.0), 0.01)
            monitor.update(k * 0.01, tick, (0.0, 0.0, 0.0))
    lines = buf.getvalue().strip().splitlines()
    assert len(lines) == 4  # t = 0, 1, 2 s and the final line
    assert len(asked) == 4  # the extra values are asked for only when a line is drawn
    assert lines[-1].endswith("poured 0 ml")
    assert lines[0].startswith("t=  0.00s phase=free_motion [distance 0.69 m > 0.30 ✓]")


def test_no_active_phase_is_shown_as_hold(world, pour_paper_path):
    compiled = read_tree(pour_paper_path).compile(world)
    place(world, 0.8, 60.0)
    buf = io.StringIO()
    console = Console(file=buf, width=200, force_terminal=False, color_system=None)
    monitor = TreeMonitor(compiled, console=console)
    monitor.update(0.0, compiled.tick((1.0, 0.0, 0.0), 0.01), (1.0, 0.0, 0.0))
    assert "phase=none (hold)" in monitor.plain_line()
