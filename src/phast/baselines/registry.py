"""The baselines by name (``phast run NAME``, ``phast eval --baselines``), and
:func:`load_controller`, which turns a command line's controller argument into a controller.

Each entry is a zero-argument factory of a :class:`~phast.controller.Controller` (its class).
Built in, named lazily: ``direct`` (:mod:`phast.baselines.direct`) and ``sct``
(:mod:`phast.baselines.sct`). Add your own with ``BASELINES.add("mine", MyController)`` or
``BASELINES.add("mine", "mypackage.module:MyController")``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from phast.catalog import Catalog, EntryUnavailable
from phast.controller import Controller, ControllerError, TreeController
from phast.diagnostics import TreeFileError
from phast.formats.btcpp import load_tree

BASELINES: Catalog[Callable[[], Controller]] = Catalog("baseline", {
    "direct": "phast.baselines.direct:DirectController",
    "sct": "phast.baselines.sct:SCTController",
})
"""Baseline name → factory of the controller."""


def make_baseline(name: str) -> Controller:
    """A fresh controller of the baseline ``name``; raises :class:`ControllerError`."""
    if name not in BASELINES:
        raise ControllerError(f"unknown baseline {name!r} (baselines: {BASELINES.listing()})")
    try:
        return BASELINES.get(name)()
    except EntryUnavailable as exc:
        raise ControllerError(str(exc)) from None


def load_controller(spec: str | Path, *, main: str | None = None) -> Controller:
    """A tree file (named by its path; the controller is named by the file's stem; ``main``
    picks one of several trees in it) or a registered baseline's name. Raises
    :class:`ControllerError` with every problem."""
    path = Path(spec)
    if path.is_file():
        result = load_tree(path, main=main)
        if result.tree is None or result.errors:
            raise ControllerError(str(TreeFileError(result.diagnostics)))
        return TreeController(result.tree, name=path.stem)
    if str(spec) in BASELINES:
        return make_baseline(str(spec))
    if path.exists():
        raise ControllerError(f"{spec}: not a regular file")
    raise ControllerError(f"{spec}: no such tree file, nor a baseline controller "
                          f"({BASELINES.listing()})")
