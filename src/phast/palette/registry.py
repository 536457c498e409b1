"""The node registry: every node type a tree file may name, with its declared ports."""

from __future__ import annotations

import difflib
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from phast.palette.base import Node

N = TypeVar("N", bound="type[Node]")


class RegistryError(ValueError):
    """A node type registered twice or without the declarations a node type needs."""


class Registry:
    """Maps node IDs (``Distance``, ``RotateAbout`` …) to node classes.

    Users add their own Conditions and SCANs with :meth:`register` (or the module-level
    :func:`phast.register`); registered types are valid in tree files, appear in the
    ``TreeNodesModel`` of files PHAST writes, and in ``phast check``.
    """

    def __init__(self) -> None:
        self._types: dict[str, type[Node]] = {}

    def register(self, cls: N, *, replace: bool = False) -> N:
        from phast.palette.base import Condition, Scan

        node_id = getattr(cls, "ID", "")
        if not node_id or not node_id.isidentifier():
            raise RegistryError(f"{cls.__name__} needs an ID that is an identifier, got {node_id!r}")
        if not (issubclass(cls, Condition) or issubclass(cls, Scan)):
            raise RegistryError(f"{cls.__name__} must subclass phast.Condition or phast.Scan")
        if node_id in self._types and not replace and self._types[node_id] is not cls:
            raise RegistryError(f"a node type with ID {node_id!r} is already registered")
        names = [p.name for p in cls.PORTS]
        if len(set(names)) != len(names) or "name" in names or "ID" in names:
            raise RegistryError(f"{node_id}: port names must be unique and not 'name' or 'ID'")
        for p in cls.PORTS:
            if p.kind == "keypoint" and p.keypoint_of not in names:
                raise RegistryError(f"{node_id}.{p.name}: keypoint_of names no port")
        self._types[node_id] = cls
        return cls

    def get(self, node_id: str) -> type[Node] | None:
        return self._types.get(node_id)

    def __contains__(self, node_id: object) -> bool:
        return node_id in self._types

    def __iter__(self) -> Iterator[type[Node]]:
        return iter(self._types.values())

    def ids(self) -> list[str]:
        return list(self._types)

    def suggest(self, node_id: str) -> str | None:
        """The registered ID closest to ``node_id`` (case-insensitive), if any is close."""
        by_lower = {k.lower(): k for k in self._types}
        if node_id.lower() in by_lower:
            return by_lower[node_id.lower()]
        match = difflib.get_close_matches(node_id.lower(), list(by_lower), n=1, cutoff=0.6)
        return by_lower[match[0]] if match else None

    def copy(self) -> Registry:
        other = Registry()
        other._types = dict(self._types)
        return other

    def describe(self) -> list[dict[str, Any]]:
        """The palette as plain data (for docs, the studio and ``--json`` outputs).

        Each port has ``name``, ``kind``, ``unit``, ``default`` (``None``: required),
        ``range`` (in words) and ``description``, and what a form needs to refuse a bad
        value: ``required``, ``choices`` (an enum's), ``low`` and ``high`` (``None``:
        unbounded), ``low_open`` and ``high_open`` (exclusive bounds) and ``keypoint_of``
        (the port naming the object whose keypoint this is).
        """
        out = []
        for cls in self._types.values():
            out.append(
                {
                    "id": cls.ID,
                    "kind": cls.KIND,
                    "description": (cls.__doc__ or "").strip().split("\n\n")[0],
                    "ports": [
                        {
                            "name": p.name,
                            "kind": p.kind,
                            "unit": p.unit,
                            "default": None if p.required else p.default,
                            "range": p.range_text(),
                            "description": p.description,
                            "required": p.required,
                            "choices": list(p.choices),
                            "low": p.low,
                            "high": p.high,
                            "low_open": p.low_open,
                            "high_open": p.high_open,
                            "keypoint_of": p.keypoint_of,
                        }
                        for p in cls.PORTS
                    ],
                }
            )
        return out


PALETTE = Registry()
"""The default registry, holding the built-in palette and whatever users register."""


def register(cls: N) -> N:
    """Class decorator: add a Condition or SCAN type to the default palette."""
    return PALETTE.register(cls)
