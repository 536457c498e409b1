"""Groot2 live monitoring: BT.CPP 4.8's Groot2 protocol served from PHAST's engine."""

from phast.interop.groot2.blackboard import feature_blackboard
from phast.interop.groot2.protocol import (
    DEFAULT_PORT,
    NodeStatus,
    ProtocolError,
    ReplyHeader,
    RequestHeader,
    RequestType,
    parse_status_buffer,
    parse_transitions,
)
from phast.interop.groot2.server import BlackboardSource, Groot2Error, Groot2Server
from phast.interop.groot2.tree_xml import MonitoredTree, MonitoredTreeError, monitored_tree

__all__ = [
    "DEFAULT_PORT",
    "BlackboardSource",
    "Groot2Error",
    "Groot2Server",
    "MonitoredTree",
    "MonitoredTreeError",
    "NodeStatus",
    "ProtocolError",
    "ReplyHeader",
    "RequestHeader",
    "RequestType",
    "feature_blackboard",
    "monitored_tree",
    "parse_status_buffer",
    "parse_transitions",
]
