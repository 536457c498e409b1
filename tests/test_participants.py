"""Virtual participants drawn from the shipped, cited parameter file."""

from __future__ import annotations

import pytest

from phast.inputs.participants import (
    ParticipantError,
    draw_participant,
    draw_participants,
    load_distributions,
)
from phast.inputs.presets import PRESETS


def test_the_shipped_file_cites_a_source_for_every_distribution():
    dists = load_distributions()
    assert {"all", "joystick", "tremor", "bci", "space"} <= set(dists)
    for group in dists.values():
        for d in group.values():
            assert len(d.source) > 20


def test_participants_are_reproducible_and_a_prefix_of_more():
    bci = PRESETS.get("bci")
    a = draw_participants(bci, 3, seed=5)
    b = draw_participants(bci, 5, seed=5)
    assert a == b[:3]
    assert draw_participants(bci, 3, seed=6) != a
    assert len({p.decoder_sigma for p in b}) == 5  # they differ from each other


def test_drawn_values_lie_in_their_distributions():
    for p in draw_participants(PRESETS.get("bci"), 20, seed=1):
        assert 0.05 <= p.wrong_mode_p <= 0.20
        assert 0.2 <= p.decoder_tau_s <= 0.5
        lat, depth = p.perception_sigma_m
        assert lat < depth  # depth is judged worse
        assert p.switch_time_s[1] == 0.4
    for p in draw_participants(PRESETS.get("tremor"), 20, seed=1):
        lo, hi = p.tremor_band_hz
        assert 4.0 <= lo <= 8.0 <= hi <= 12.0
    joy = draw_participant(PRESETS.get("joystick"), 0, seed=1)
    assert joy.spurious_switch_hz == 0.0 and joy.name == "joystick"


def test_a_file_without_a_source_or_with_an_unknown_parameter_is_refused(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[all.reaction_s]\ndist = "fixed"\nvalue = 0.2\n', encoding="utf-8")
    with pytest.raises(ParticipantError, match="no source"):
        load_distributions(f)
    f.write_text('[all.charisma]\ndist = "fixed"\nvalue = 1\nsource = "x"\n', encoding="utf-8")
    with pytest.raises(ParticipantError, match="no parameter"):
        load_distributions(f)
    f.write_text('[all.reaction_s]\ndist = "beta"\nsource = "a book"\n', encoding="utf-8")
    with pytest.raises(ParticipantError, match="unknown distribution"):
        load_distributions(f)
    with pytest.raises(ParticipantError, match="cannot read"):
        load_distributions(tmp_path / "missing.toml")
