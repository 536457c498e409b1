"""Registries of named things: robots, input sources, operator presets, baselines, tasks.

Every seam of PHAST (docs/design.md §2) keeps its implementations in a :class:`Catalog`: a
name maps to a thing (a factory, a class, a value). Built-in entries are named lazily as
``"module:attr"`` (``"phast.sim.mujoco_robot:MujocoRobot"``), so importing a catalog imports
nothing heavy and ``--help`` can list every name; the module is imported the first time the
entry is used. Users add their own with :meth:`Catalog.add` — an object, or a lazy
``"module:attr"`` reference of their own.

A package above the registry's layer registers its things as **entry points** of the
catalog's group (``[project.entry-points."phast.robots"]`` in its ``pyproject.toml``,
:mod:`importlib.metadata`): the registry names no module above it, and the entry is resolved
lazily like a built-in one. PHAST's own ROS 2 bridge and simulations are registered so.

Looking up an unknown name raises :class:`UnknownName`, whose message lists the names there
are (and the closest one, if a name is close).
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Iterator, Mapping
from typing import Generic, TypeVar, cast

T = TypeVar("T")


class UnknownName(ValueError):
    """A name that a catalog does not hold; the message lists the names it does."""

    def __init__(self, kind: str, name: str, names: list[str], hint: str | None) -> None:
        self.kind = kind
        self.name = name
        self.names = names
        close = f"; did you mean {hint!r}?" if hint else ""
        super().__init__(f"unknown {kind} {name!r} (choose from {', '.join(names) or 'none'})"
                         f"{close}")


class EntryUnavailable(RuntimeError):
    """A lazily named entry whose module cannot be imported here (a missing dependency)."""


class Catalog(Generic[T]):
    """Names → things, in the order they were added; built-ins may be ``"module:attr"``.

    ``kind`` names what the catalog holds, for messages (``"baseline"``, ``"robot"``).
    """

    def __init__(self, kind: str, builtins: Mapping[str, T | str] | None = None, *,
                 entry_points: str | None = None) -> None:
        self.kind = kind
        self.group = entry_points
        """The entry-point group whose entries join the built-in ones (``None``: none)."""
        self._entries: dict[str, T | str] = {}
        self._resolved: dict[str, T] = {}
        self._loaded = True  # the built-ins first, then the group's entry points
        for name, entry in (builtins or {}).items():
            self.add(name, entry)
        self._loaded = entry_points is None

    @property
    def _all(self) -> dict[str, T | str]:
        """The entries, with the group's entry points once they are looked up."""
        if not self._loaded:
            self._loaded = True
            from importlib.metadata import entry_points

            for ep in entry_points(group=self.group or ""):
                self._entries.setdefault(ep.name, ep.value)
        return self._entries

    def add(self, name: str, entry: T | str, *, replace: bool = False) -> None:
        """Register ``entry`` under ``name`` (a ``"module:attr"`` string is resolved on use)."""
        if not name or any(c.isspace() for c in name) or ":" in name:
            raise ValueError(f"a {self.kind} name must be non-empty, without spaces or ':', "
                             f"got {name!r}")
        if name in self._all and not replace:
            raise ValueError(f"a {self.kind} named {name!r} is already registered")
        if isinstance(entry, str) and entry.count(":") != 1:
            raise ValueError(f"a lazy {self.kind} entry is 'module:attr', got {entry!r}")
        self._entries[name] = entry
        self._resolved.pop(name, None)

    def remove(self, name: str) -> None:
        self._entries.pop(name, None)
        self._resolved.pop(name, None)

    def get(self, name: str) -> T:
        """The thing named ``name``; raises :class:`UnknownName` or :class:`EntryUnavailable`."""
        try:
            return self._resolved[name]
        except KeyError:
            pass
        try:
            entry = self._all[name]
        except KeyError:
            raise UnknownName(self.kind, name, self.names(), self.suggest(name)) from None
        value = cast(T, _resolve(entry, self.kind, name)) if isinstance(entry, str) else entry
        self._resolved[name] = value
        return value

    def names(self) -> list[str]:
        return list(self._all)

    def listing(self) -> str:
        """The names as a comma-separated list, for help texts and messages."""
        return ", ".join(self._all)

    def suggest(self, name: str) -> str | None:
        """The registered name closest to ``name``, if one is close."""
        match = difflib.get_close_matches(name, list(self._all), n=1, cutoff=0.6)
        return match[0] if match else None

    def __contains__(self, name: object) -> bool:
        return name in self._all

    def __iter__(self) -> Iterator[str]:
        return iter(self._all)

    def __len__(self) -> int:
        return len(self._all)

    def __repr__(self) -> str:
        return f"Catalog({self.kind!r}: {self.listing()})"


def _resolve(ref: str, kind: str, name: str) -> object:
    module_name, _, attr_path = ref.partition(":")
    try:
        obj: object = importlib.import_module(module_name)
    except ImportError as exc:
        raise EntryUnavailable(f"the {kind} {name!r} is not available here: {exc}") from None
    for attr in attr_path.split("."):
        obj = getattr(obj, attr)
    return obj
