"""RIHS01 type hashes: rosbags' implementation against a second one written from the rosidl
generator's algorithm (REP-2011), and both against the hashes ROS 2 Jazzy reports."""

from __future__ import annotations

import hashlib
import json
import re

import pytest

from phast.interop.ros2 import UnknownMessageType, type_hash
from phast.interop.ros2.codecs import registered_types
from phast.interop.ros2.typehash import jazzy_typestore

# What `ros2 topic info --verbose` prints as "Topic type hash" on ROS 2 Jazzy (the String one is
# also the example of rmw_zenoh's design document).
PUBLISHED = {
    "std_msgs/msg/String": "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    "geometry_msgs/msg/PoseStamped":
        "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
    "geometry_msgs/msg/TwistStamped":
        "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    "tf2_msgs/msg/TFMessage": "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
    "sensor_msgs/msg/JointState": "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    "sensor_msgs/msg/Joy": "RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5",
}

# --- a second implementation, from the .msg text ------------------------------------------------
# rosidl_generator_type_description: FieldType ids, +48 for arrays, +96 bounded sequences,
# +144 unbounded sequences; .msg types map to IDL first (char → uint8, byte → octet).
_BASE_IDS = {
    "int8": 2, "uint8": 3, "int16": 4, "uint16": 5, "int32": 6, "uint32": 7, "int64": 8,
    "uint64": 9, "float32": 10, "float64": 11, "char": 3, "bool": 15, "byte": 16,
    "string": 17, "wstring": 18,
}
_FIELD = re.compile(r"^(?P<type>[A-Za-z0-9_/]+)(?P<bound><=\d+)?(?P<array>\[(?:<=)?\d*\])?\s+(?P<name>\w+)")


def _parse_msgdefs(text: str, top: str) -> dict[str, list[tuple[str, str]]]:
    """``{type: [(field type, field name)]}`` from a concatenated .msg definition."""
    blocks = text.split("=" * 80 + "\n")
    defs: dict[str, list[tuple[str, str]]] = {}
    for i, block in enumerate(blocks):
        lines = block.strip().splitlines()
        if i == 0:
            name = top
        else:
            header = lines.pop(0)
            assert header.startswith("MSG: ")
            pkg, short = header[5:].split("/")
            name = f"{pkg}/msg/{short}"
        fields = []
        for line in lines:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            type_part, rest = line.split(None, 1)
            if "=" in rest.split()[0] or re.match(r"^[A-Z][A-Z0-9_]*\s*=", rest):
                continue  # a constant, not a member
            fields.append((type_part, rest.split()[0]))
        defs[name] = fields
    return defs


def _field_type(ftype: str, package: str) -> dict[str, object]:
    m = _FIELD.match(f"{ftype} x")
    assert m, ftype
    base, bound, array = m.group("type"), m.group("bound"), m.group("array")
    capacity, string_capacity, nested, offset = 0, 0, "", 0
    if array:
        inner = array[1:-1]
        if inner.startswith("<="):
            offset, capacity = 96, int(inner[2:])
        elif inner:
            offset, capacity = 48, int(inner)
        else:
            offset = 144
    if base in _BASE_IDS:
        tid = _BASE_IDS[base]
        if bound:
            tid, string_capacity = 21 if base == "string" else 22, int(bound[2:])
    else:
        pkg, short = base.split("/") if "/" in base else (package, base)
        tid, nested = 1, f"{pkg}/msg/{short}"
    return {"type_id": tid + offset, "capacity": capacity, "string_capacity": string_capacity,
            "nested_type_name": nested}


def rihs01_from_msg_text(ros_type: str) -> str:
    text, _ = jazzy_typestore().generate_msgdef(ros_type, ros_version=2)
    defs = _parse_msgdefs(text, ros_type)

    def individual(name: str) -> dict[str, object]:
        package = name.split("/")[0]
        return {"type_name": name,
                "fields": [{"name": n, "type": _field_type(t, package)} for t, n in defs[name]]}

    described = {name: individual(name) for name in defs}
    refs: set[str] = set()
    queue = [f["type"]["nested_type_name"] for f in described[ros_type]["fields"]]  # type: ignore[index]
    while queue:
        name = queue.pop()
        if name and name not in refs:
            refs.add(name)
            queue.extend(f["type"]["nested_type_name"] for f in described[name]["fields"])  # type: ignore[index]
    full = {"type_description": described[ros_type],
            "referenced_type_descriptions": [described[n] for n in sorted(refs)]}
    text = json.dumps(full, separators=(", ", ": "), sort_keys=False, ensure_ascii=True, allow_nan=False)
    return "RIHS01_" + hashlib.sha256(text.encode("utf-8")).hexdigest()


@pytest.mark.parametrize("ros_type", sorted(PUBLISHED))
def test_hash_matches_what_ros2_jazzy_reports(ros_type: str) -> None:
    assert type_hash(ros_type) == PUBLISHED[ros_type]


@pytest.mark.parametrize("ros_type", sorted(set(PUBLISHED) | set(registered_types()) | {
    "std_msgs/msg/Float64MultiArray", "geometry_msgs/msg/TransformStamped", "std_msgs/msg/Empty"}))
def test_hash_matches_a_second_implementation(ros_type: str) -> None:
    if ros_type == "std_msgs/msg/Empty":
        # An empty message gets one uint8 member, 'structure_needs_at_least_one_member'.
        expected = {"type_description": {"type_name": ros_type, "fields": [{
            "name": "structure_needs_at_least_one_member",
            "type": {"type_id": 3, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}]},
            "referenced_type_descriptions": []}
        digest = hashlib.sha256(json.dumps(expected).encode()).hexdigest()
        assert type_hash(ros_type) == f"RIHS01_{digest}"
        return
    assert type_hash(ros_type) == rihs01_from_msg_text(ros_type)


def test_the_second_implementation_reproduces_the_published_hashes() -> None:
    for ros_type, expected in PUBLISHED.items():
        assert rihs01_from_msg_text(ros_type) == expected


def test_unknown_type_is_a_clear_error() -> None:
    with pytest.raises(UnknownMessageType, match="no ROS 2 Jazzy definition"):
        type_hash("nonexistent_msgs/msg/Nothing")
