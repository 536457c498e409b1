"""Tree file formats: BehaviorTree.CPP v4 XML (read/write), py_trees export, text for people;
and recordings read back (:mod:`phast.formats.recording`)."""

from phast.formats.btcpp import (
    LoadResult,
    dump_tree,
    load_tree,
    load_tree_string,
    read_tree,
    tree_nodes_model,
    write_tree,
)

__all__ = [
    "LoadResult",
    "dump_tree",
    "load_tree",
    "load_tree_string",
    "read_tree",
    "tree_nodes_model",
    "write_tree",
]
