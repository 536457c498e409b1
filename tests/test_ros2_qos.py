"""QoS as rmw_zenoh writes it into liveliness tokens."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from phast.interop.ros2 import DEFAULT, LATCHED, SENSOR_DATA, QosProfile, Ros2Error
from phast.interop.ros2.qos import INFINITE, ZENOH_DEFAULT, Durability, History, Liveliness, Reliability


@pytest.mark.parametrize(("qos", "text"), [
    # rmw_zenoh's design document: listener (depth 10) and talker (depth 7).
    (QosProfile(depth=10), "::,10:,:,:,,"),
    (QosProfile(depth=7), "::,7:,:,:,,"),
    # ros2cli's best-effort subscription of depth 1; a latched /tf_static publisher.
    (QosProfile(reliability=Reliability.BEST_EFFORT, depth=1), "2::,1:,:,:,,"),
    (QosProfile(durability=Durability.TRANSIENT_LOCAL, depth=1), ":1:,1:,:,:,,"),
    (QosProfile(depth=0), "::,:,:,:,,"),
    (QosProfile(reliability=Reliability.SYSTEM_DEFAULT, durability=Durability.SYSTEM_DEFAULT,
                history=History.SYSTEM_DEFAULT, depth=42), "::,:,:,:,,"),
    (QosProfile(history=History.KEEP_ALL, deadline=(1, 500)), "::2,10:1,500:,:,,"),
])
def test_compact_form(qos: QosProfile, text: str) -> None:
    assert qos.to_keyexpr() == text
    assert QosProfile.from_keyexpr(text) == qos.adapted()


def test_adaptation_fills_rmw_zenohs_defaults() -> None:
    adapted = QosProfile(depth=0, liveliness=Liveliness.SYSTEM_DEFAULT).adapted()
    assert adapted.depth == 42
    assert adapted.deadline == INFINITE and adapted.liveliness == Liveliness.AUTOMATIC
    assert ZENOH_DEFAULT.to_keyexpr() == "::,:,:,:,,"
    assert DEFAULT.to_keyexpr() == "::,10:,:,:,,"
    assert SENSOR_DATA.to_keyexpr() == "2::,5:,:,:,,"
    assert LATCHED.to_keyexpr() == ":1:,1:,:,:,,"


@pytest.mark.parametrize("bad", ["", "::,10", "::,10:,:,:,", "x::,10:,:,:,,", "::,-1:,:,:,,", "9::,:,:,:,,"])
def test_malformed_compact_forms_are_refused(bad: str) -> None:
    with pytest.raises(Ros2Error):
        QosProfile.from_keyexpr(bad)


def test_unknown_policies_are_refused() -> None:
    with pytest.raises(Ros2Error, match="UNKNOWN"):
        QosProfile(reliability=Reliability.UNKNOWN).to_keyexpr()


durations = st.tuples(st.integers(0, 2**33), st.integers(0, 999_999_999))


@given(st.builds(QosProfile,
                 reliability=st.sampled_from([Reliability.RELIABLE, Reliability.BEST_EFFORT]),
                 durability=st.sampled_from([Durability.VOLATILE, Durability.TRANSIENT_LOCAL]),
                 history=st.sampled_from([History.KEEP_LAST, History.KEEP_ALL]),
                 depth=st.integers(1, 10_000), deadline=durations, lifespan=durations,
                 liveliness=st.sampled_from([Liveliness.AUTOMATIC, Liveliness.MANUAL_BY_TOPIC]),
                 liveliness_lease=durations))
def test_round_trip(qos: QosProfile) -> None:
    text = qos.to_keyexpr()
    assert "/" not in text
    assert QosProfile.from_keyexpr(text) == qos.adapted()
