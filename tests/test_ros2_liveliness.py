"""Liveliness tokens and GIDs in rmw_zenoh's format."""

from __future__ import annotations

import pytest
import xxhash

from phast.interop.ros2 import Entity, EntityKind, QosProfile, Ros2Error, TopicInfo, type_hash
from phast.interop.ros2.liveliness import graph_key_expr

STRING = "std_msgs/msg/String"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"


def test_tokens_of_rmw_zenohs_design_document() -> None:
    # The listener and talker examples of rmw_zenoh's docs/design.md, field for field.
    listener = Entity(2, "aac3178e146ba6f1fc6e6a4085e77f21", 0, 0, EntityKind.NODE, "/", "listener")
    assert listener.token_key_expr() == "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"
    chatter = TopicInfo("/chatter", STRING, type_hash(STRING), QosProfile(depth=10))
    sub = Entity(2, "aac3178e146ba6f1fc6e6a4085e77f21", 0, 10, EntityKind.SUBSCRIPTION, "/", "listener",
                 topic=chatter)
    assert sub.token_key_expr() == (
        "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/"
        f"std_msgs::msg::dds_::String_/{STRING_HASH}/::,10:,:,:,,")
    pub = Entity(2, "8b20917502ee955ac4476e0266340d5c", 0, 10, EntityKind.PUBLISHER, "/", "talker",
                 topic=TopicInfo("/chatter", STRING, STRING_HASH, QosProfile(depth=7)))
    assert pub.token_key_expr() == (
        "@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/"
        f"std_msgs::msg::dds_::String_/{STRING_HASH}/::,7:,:,:,,")


def test_namespaces_and_enclaves_are_mangled() -> None:
    e = Entity(0, "ab", 1, 3, EntityKind.PUBLISHER, "/arm/left", "phast", "/secure",
               TopicInfo("/arm/left/ee_target", STRING, STRING_HASH, QosProfile()))
    assert e.token_key_expr().split("/")[6:10] == ["%secure", "%arm%left", "phast", "%arm%left%ee_target"]
    assert Entity.from_token(e.token_key_expr()) == e


def test_parse_round_trip_and_rejections() -> None:
    node = Entity(7, "ff00", 4, 4, EntityKind.NODE, "/", "sim")
    assert Entity.from_token(node.token_key_expr()) == node
    for bad in ["@ros2_lv/0/ab/0/0/NN/%/%", "@other/0/ab/0/0/NN/%/%/x", "@ros2_lv/0/ab/0/0/XX/%/%/x",
                "@ros2_lv/x/ab/0/0/NN/%/%/x", "@ros2_lv/0/ab/0/1/MP/%/%/x/%t/notatype/H/::,:,:,:,,",
                "@ros2_lv/0/ab/0/1/MP/%/%/x/%t/std_msgs::msg::dds_::String_/H/bad-qos"]:
        with pytest.raises(Ros2Error):
            Entity.from_token(bad)


def test_gid_is_xxh3_128_of_the_token() -> None:
    e = Entity(0, "aac3178e146ba6f1fc6e6a4085e77f21", 0, 10, EntityKind.PUBLISHER, "/", "talker",
               topic=TopicInfo("/chatter", STRING, STRING_HASH, QosProfile(depth=7)))
    # rmw_zenoh copies XXH128's low64 then high64 (little endian): the canonical (big-endian)
    # digest reversed.
    assert e.gid() == xxhash.xxh3_128(e.token_key_expr().encode()).digest()[::-1]
    assert len(e.gid()) == 16
    other = Entity(0, "aac3178e146ba6f1fc6e6a4085e77f21", 0, 11, EntityKind.PUBLISHER, "/", "talker",
                   topic=e.topic)
    assert other.gid() != e.gid()


def test_graph_key() -> None:
    assert graph_key_expr(0) == "@ros2_lv/0/**"
