"""ROS 2 names and how rmw_zenoh turns them into Zenoh key expressions.

Names follow ROS 2's rules (the checks of ``rmw_validate_full_topic_name``,
``rmw_validate_node_name`` and ``rmw_validate_namespace``): tokens of letters, digits and
underscores, not starting with a digit, separated by single ``/``. A relative topic name is
resolved against the node's namespace; ``~`` and ``{}`` substitutions are not supported.

rmw_zenoh (the Zenoh RMW of ROS 2 Jazzy) maps a topic to the key expression
``<domain_id>/<fully qualified name without its leading slash>/<DDS type name>/<type hash>``,
for example ``0/chatter/std_msgs::msg::dds_::String_/RIHS01_df66…1a18``. The DDS type name of
``pkg/msg/Name`` is ``pkg::msg::dds_::Name_``; the type hash is the RIHS01 hash of the message
definition (:mod:`phast.interop.ros2.typehash`). In liveliness tokens a name is *mangled*:
each ``/`` becomes ``%`` so that it stays one key chunk.
"""

from __future__ import annotations

import re

from phast.interop.ros2.errors import Ros2NameError

MAX_DOMAIN_ID = 232
"""The largest ROS domain id ROS 2 accepts (``ROS_DOMAIN_ID``)."""
MAX_NAME_LENGTH = 255

_TOKEN = r"[A-Za-z_][A-Za-z0-9_]*"
_NODE_NAME = re.compile(rf"^{_TOKEN}$")
_ABSOLUTE = re.compile(rf"^(/{_TOKEN})+$")
_RELATIVE = re.compile(rf"^{_TOKEN}(/{_TOKEN})*$")
_ROS_TYPE = re.compile(rf"^({_TOKEN})/(msg|srv|action)/({_TOKEN})$")
_DDS_TYPE = re.compile(rf"^({_TOKEN})::(msg|srv|action)::dds_::({_TOKEN})_$")


def _name_problem(name: str, what: str) -> str | None:
    if not isinstance(name, str) or not name:
        return f"{what} must be a non-empty string"
    if len(name) > MAX_NAME_LENGTH:
        return f"{what} {name!r} is longer than {MAX_NAME_LENGTH} characters"
    if "//" in name:
        return f"{what} {name!r} contains '//'"
    if name != "/" and name.endswith("/"):
        return f"{what} {name!r} ends with '/'"
    bad = sorted({c for c in name if not (c.isascii() and (c.isalnum() or c in "_/"))})
    if bad:
        return f"{what} {name!r} contains {''.join(bad)!r} (only letters, digits, '_' and '/')"
    if any(tok[:1].isdigit() for tok in name.split("/")):
        return f"{what} {name!r} has a part that starts with a digit"
    return None


def validate_node_name(name: str) -> str:
    """Return ``name`` if ROS 2 accepts it as a node name, else raise :class:`Ros2NameError`."""
    if not isinstance(name, str) or not _NODE_NAME.match(name) or len(name) > MAX_NAME_LENGTH:
        raise Ros2NameError(
            f"node name {name!r} is not valid: letters, digits and '_', not starting with a digit")
    return name


def validate_namespace(namespace: str) -> str:
    """Return the namespace if valid (``/`` or ``/a/b``), else raise :class:`Ros2NameError`."""
    problem = _name_problem(namespace, "namespace")
    if problem is None and namespace != "/" and not _ABSOLUTE.match(namespace):
        problem = f"namespace {namespace!r} must be absolute (start with '/')"
    if problem:
        raise Ros2NameError(problem)
    return namespace


def fully_qualified_topic(name: str, namespace: str = "/") -> str:
    """The fully qualified topic name: absolute names stay, relative ones join ``namespace``.

    Raises :class:`Ros2NameError` for a name ROS 2 would refuse.
    """
    if isinstance(name, str) and name.startswith("~"):
        raise Ros2NameError(f"topic name {name!r}: '~' (private names) is not supported")
    problem = _name_problem(name, "topic name")
    if problem is None and name == "/":
        problem = "topic name '/' has no name"
    if problem:
        raise Ros2NameError(problem)
    validate_namespace(namespace)
    if name.startswith("/"):
        full = name
    else:
        if not _RELATIVE.match(name):
            raise Ros2NameError(f"topic name {name!r} is not valid")
        full = ("" if namespace == "/" else namespace) + "/" + name
    if not _ABSOLUTE.match(full):
        raise Ros2NameError(f"topic name {full!r} is not valid")
    if len(full) > MAX_NAME_LENGTH:
        raise Ros2NameError(f"topic name {full!r} is longer than {MAX_NAME_LENGTH} characters")
    return full


def validate_domain_id(domain_id: int) -> int:
    """Return the ROS domain id if it is an integer in ``[0, 232]``."""
    if isinstance(domain_id, bool) or not isinstance(domain_id, int) or not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise Ros2NameError(f"ROS domain id {domain_id!r} must be an integer in [0, {MAX_DOMAIN_ID}]")
    return domain_id


def dds_type_name(ros_type: str) -> str:
    """``geometry_msgs/msg/PoseStamped`` → ``geometry_msgs::msg::dds_::PoseStamped_``."""
    match = _ROS_TYPE.match(ros_type)
    if not match:
        raise Ros2NameError(f"message type {ros_type!r} is not of the form package/msg/Name")
    package, kind, name = match.groups()
    return f"{package}::{kind}::dds_::{name}_"


def ros_type_name(dds_type: str) -> str | None:
    """The inverse of :func:`dds_type_name`; ``None`` when ``dds_type`` is not of that form."""
    match = _DDS_TYPE.match(dds_type)
    if not match:
        return None
    package, kind, name = match.groups()
    return f"{package}/{kind}/{name}"


def mangle(name: str) -> str:
    """A name as one key-expression chunk: every ``/`` becomes ``%`` (rmw_zenoh's mangling)."""
    return name.replace("/", "%")


def demangle(chunk: str) -> str:
    return chunk.replace("%", "/")


def topic_key_expr(domain_id: int, topic: str, ros_type: str, type_hash: str) -> str:
    """The key expression rmw_zenoh publishes ``topic`` (fully qualified) of ``ros_type`` on."""
    return f"{domain_id}/{topic.strip('/')}/{dds_type_name(ros_type)}/{type_hash}"


def topic_wildcard_key_expr(domain_id: int, topic: str) -> str:
    """Every type on ``topic``: ``<domain>/<topic>/*/*`` (a topic name cannot contain ``:``,
    so the type chunk never collides with a deeper topic)."""
    return f"{domain_id}/{topic.strip('/')}/*/*"
