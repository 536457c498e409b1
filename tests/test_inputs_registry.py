"""Input sources by name: presets, ``KIND:ARG`` specs, and what users add."""

from __future__ import annotations

import pytest

from phast.inputs import PRESETS, SOURCES, SimulatedOperator, SourceError
from phast.inputs.presets import OperatorPreset
from phast.inputs.replay import ReplaySource
from phast.runtime.sources import make_source


def test_a_preset_name_or_a_preset_makes_a_simulated_operator():
    op = make_source("bci")
    assert isinstance(op, SimulatedOperator) and op.preset is PRESETS.get("bci")
    mine = OperatorPreset("mine", "a preset of one's own")
    assert make_source(mine).name == "mine"  # type: ignore[attr-defined]


def test_a_replay_spec_makes_a_replay(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("t,ux,uy,uz\n0,0.1,0,0\n")
    source = make_source(f"replay:{path}")
    assert isinstance(source, ReplaySource) and source.rows == [(0.0, (0.1, 0.0, 0.0))]
    with pytest.raises(SourceError, match="no such file"):
        make_source(f"replay:{tmp_path / 'missing.csv'}")


def test_unknown_names_and_kinds_are_source_errors():
    with pytest.raises(SourceError, match="unknown operator preset 'telepathy'"):
        make_source("telepathy")
    with pytest.raises(SourceError, match=r"unknown input source 'joystik' .*replay"):
        make_source("joystik:0")


def test_users_add_a_kind_of_source():
    made = []

    def open_pedal(argument: str) -> ReplaySource:
        made.append(argument)
        return ReplaySource([(0.0, (0.0, 0.0, 0.0))], source=f"pedal {argument}")

    SOURCES.add("pedal", open_pedal)
    try:
        assert make_source("pedal:left").name == "replay:pedal left"  # type: ignore[attr-defined]
        assert made == ["left"]
    finally:
        SOURCES.remove("pedal")
    assert "pedal" not in SOURCES
