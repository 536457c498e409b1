"""One colour map for phases in every figure."""

from __future__ import annotations

from phast.colours import NO_PHASE, PHASE_CYCLE, phase_colours


def test_phases_keep_their_colour_across_trees_and_no_phase_is_grey():
    colours = phase_colours(["free_motion", "approach"], ["free_motion", "tip"])
    assert colours[None] == NO_PHASE
    assert colours["free_motion"] == PHASE_CYCLE[0]
    assert colours["approach"] == PHASE_CYCLE[1] and colours["tip"] == PHASE_CYCLE[2]
    assert NO_PHASE not in PHASE_CYCLE and len(set(PHASE_CYCLE)) == len(PHASE_CYCLE)


def test_more_phases_than_colours_cycle():
    names = [f"p{k}" for k in range(len(PHASE_CYCLE) + 2)]
    colours = phase_colours(names)
    assert colours[names[-1]] == PHASE_CYCLE[1]
