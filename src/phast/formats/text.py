"""A tree as text for people: its phases in priority order with their Conditions and SCANs
(``phast show``, trial reports)."""

from __future__ import annotations

import io

from rich.console import Console
from rich.markup import escape as _markup_escape
from rich.tree import Tree as RichTree

from phast.printable import printable
from phast.tree import PhastTree


def escape(text: str) -> str:
    """User text for a rich label: no markup, controls shown escaped."""
    return _markup_escape(printable(text))


def tree_renderable(tree: PhastTree, source: str = "") -> RichTree:
    """The tree as a rich renderable (colours on a terminal)."""
    where = f" ({escape(source)})" if source else ""
    rt = RichTree(f"[bold]{escape(tree.name)}[/bold]{where} — Fallback "
                  f"[bold]{escape(tree.root_name)}[/bold], first phase whose conditions hold "
                  "is active")
    for k, phase in enumerate(tree.phases, 1):
        branch = rt.add(f"[bold cyan]{k}. {escape(phase.name)}[/bold cyan]"
                        + ("  (always active)" if not phase.conditions else ""))
        for c in phase.conditions:
            branch.add(f"[green]if[/green]  {escape(c.name)}: {escape(c.describe())}")
        for s in phase.scans:
            branch.add(f"[yellow]do[/yellow]  {escape(s.name)}: {escape(s.describe())}")
    return rt


def tree_text(tree: PhastTree, source: str = "", width: int = 200) -> str:
    """The tree as plain text (no colours), ``width`` characters wide at most."""
    buf = io.StringIO()
    console = Console(file=buf, width=width, soft_wrap=True, highlight=False, emoji=False,
                      color_system=None, force_terminal=False)
    console.print(tree_renderable(tree, source))
    return buf.getvalue()
