"""The blackboard of a compiled tree: entries that nodes write and object ports read.

An object port may name a **blackboard entry** in BT.CPP's syntax, ``target="{goal}"``
(docs/design.md §4): the object is read from the tree's blackboard on every tick, not fixed
when the tree is compiled. ``InferGoal`` writes the entry (its ``output`` port); SCANs and
Conditions read it. An entry holds a world object, or nothing until it is first written: a
Condition reading an empty entry fails, a SCAN reading one leaves the pose as it is.

The blackboard belongs to the compiled tree (:attr:`phast.tree.CompiledTree.board`), one per
tree, made when it is compiled. On the hot path it costs one attribute read per use: a node
resolves its entry once, at compile time, into an :class:`Entry`, whose ``value`` it reads
when it runs. A port naming a fixed object gets a constant :class:`Entry` too, so that a node
reads both the same way.

Nodes that integrate the tree's input over time (``InferGoal``'s belief) register a
**watcher** (:meth:`Blackboard.watch`): the compiled tree calls every watcher with each
tick's input before it evaluates the tree, so that the input history is the tree's, whatever
phase is active.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from phast.world import World, WorldObject

InputWatcher = Callable[[Sequence[float], float], None]
"""``(u, dt) -> None``: sees every tick's input and period."""


class Entry:
    """One blackboard entry: its ``key`` and the object it holds (``None``: not written)."""

    __slots__ = ("key", "value")

    def __init__(self, key: str, value: WorldObject | None = None) -> None:
        self.key = key
        self.value = value

    def __repr__(self) -> str:
        return f"Entry({self.key!r}, {None if self.value is None else self.value.name!r})"


class Blackboard:
    """Named entries, the watchers of the input, and what goal inference believes."""

    __slots__ = ("_entries", "beliefs", "watchers")

    def __init__(self) -> None:
        self._entries: dict[str, Entry] = {}
        self.watchers: list[InputWatcher] = []
        self.beliefs: dict[str, tuple[tuple[str, ...], list[float]]] = {}
        """Key → (candidate names, their probabilities — the first as many as there are
        names — updated in place each tick)."""

    def entry(self, key: str) -> Entry:
        """The entry ``key`` (made empty on first use)."""
        e = self._entries.get(key)
        if e is None:
            e = self._entries[key] = Entry(key)
        return e

    def watch(self, watcher: InputWatcher) -> None:
        """Call ``watcher(u, dt)`` at the start of every tick of the tree."""
        self.watchers.append(watcher)

    def keys(self) -> list[str]:
        return list(self._entries)

    def get(self, key: str) -> str | None:
        """The name of the object entry ``key`` holds (``None``: empty or unknown)."""
        e = self._entries.get(key)
        return None if e is None or e.value is None else e.value.name

    def snapshot(self) -> dict[str, str | None]:
        """Every entry's object name: a copy for monitors, recordings and tests."""
        return {k: (None if e.value is None else e.value.name) for k, e in self._entries.items()}

    def belief(self, key: str) -> dict[str, float]:
        """What the goal inference writing ``key`` believes now: candidate → probability."""
        names, probs = self.beliefs[key]
        return dict(zip(names, probs[:len(names)], strict=True))


def object_entry(world: World, board: Blackboard, value: str) -> Entry:
    """The entry an object port's ``value`` reads: the blackboard's for ``{key}``, else a
    constant one holding the world's object (a :class:`~phast.world.WorldError` if none)."""
    if len(value) > 2 and value[0] == "{" and value[-1] == "}":
        return board.entry(value[1:-1])
    return Entry(value, world.get(value))
