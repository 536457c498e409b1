"""Groot2 live monitoring of a trial: an observer that feeds a :class:`Groot2Server`.

Made with the port (``phast run --groot [PORT]``, default 1667): the server binds at once, so
a taken port is an error before the trial starts. At the trial's start it serves the bound
controller's nodes as BT.CPP XML (:func:`~phast.interop.groot2.tree_xml.monitored_tree`; the
PHAST tree's node types and port values when the controller is a tree) and, as the
blackboard, the tree's measured features (:func:`~phast.interop.groot2.blackboard.feature_blackboard`);
after every tick it hands the server the tick's status list — a reference, nothing more.
"""

from __future__ import annotations

from typing import Any

from phast.controller import TreeController
from phast.interop.groot2.blackboard import feature_blackboard
from phast.interop.groot2.protocol import DEFAULT_PORT
from phast.interop.groot2.server import Groot2Server
from phast.interop.groot2.tree_xml import MonitoredTreeError, monitored_tree
from phast.runtime.observer import Observer, RunningTrial


class Groot2Observer(Observer):
    """Serves the running trial to Groot2 clients on ``host:port`` (and ``port + 1``)."""

    def __init__(self, port: int = DEFAULT_PORT, host: str = "127.0.0.1") -> None:
        self.server = Groot2Server(None, port, host).start()

    @property
    def port(self) -> int:
        return self.server.port

    def on_start(self, trial: RunningTrial) -> None:
        controller: Any = trial.config.controller
        tree = controller.tree if isinstance(controller, TreeController) else None
        nodes = trial.policy.nodes
        tree_id = tree.name if tree is not None else controller.name
        try:
            served = monitored_tree(nodes, tree_id=tree_id, tree=tree)
        except MonitoredTreeError:  # a controller whose nodes are not its tree's: no ports
            tree = None
            served = monitored_tree(nodes, tree_id=tree_id)
        board = feature_blackboard(tree, trial.world) if tree is not None else None
        self.server.set_tree(served, board)

    def on_tick(self, trial: RunningTrial) -> None:
        tick = trial.tick
        if tick is not None:
            self.server.update(tick.statuses)

    def close(self) -> None:
        self.server.close()
