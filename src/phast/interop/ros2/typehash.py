"""Message definitions (ROS 2 Jazzy) and their RIHS01 type hashes.

The definitions come from rosbags' type store for ROS 2 Jazzy, so no ROS install is needed.
The type hash is REP-2011's RIHS01, as ``rosidl_generator_type_description`` computes it and
as rmw_zenoh puts it in every key expression: the SHA-256 of the JSON of the type's
description (its fields with type id, capacity, string capacity and nested type name, and the
descriptions of every type it references, sorted by name; default values left out), written
with ``", "`` and ``": "`` separators, prefixed with ``RIHS01_``. rosbags implements that
(``Typestore.hash_rihs01``); ``tests/test_ros2_typehash.py`` checks it against a second
implementation written from the rosidl generator and against hashes ROS 2 Jazzy reports.
"""

from __future__ import annotations

from functools import cache
from typing import Any

from rosbags.typesys import Stores, get_typestore

from phast.interop.ros2.errors import UnknownMessageType


@cache
def jazzy_typestore() -> Any:
    """rosbags' type store with ROS 2 Jazzy's message definitions (built once)."""
    return get_typestore(Stores.ROS2_JAZZY)


@cache
def type_hash(ros_type: str) -> str:
    """The RIHS01 hash of ``ros_type`` (``pkg/msg/Name``), e.g. ``RIHS01_df66…1a18``."""
    store = jazzy_typestore()
    if ros_type not in store.fielddefs:
        raise UnknownMessageType(f"no ROS 2 Jazzy definition for message type {ros_type!r}")
    result: str = store.hash_rihs01(ros_type)
    return result
