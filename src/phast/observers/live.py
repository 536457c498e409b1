"""Live view of a running tree in the terminal: every phase and node with its status, condition
values against their thresholds, the active SCAN, input, command and the task's live values.

On a terminal the view redraws in place (rich ``Live``) at ``refresh_hz``; when stdout is not a
terminal (CI, a pipe) it prints one plain line every ``plain_period_s`` instead. Rendering
happens at the refresh rate only: :meth:`TreeMonitor.update` on the tick path just keeps
references to the latest values, and the extra values (``extra``, a function) are asked for
only when a line is drawn.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

from rich.console import Console, Group
from rich.live import Live
from rich.table import Table
from rich.text import Text

from phast.bt.status import Status
from phast.geometry import Pose, quat_to_rotvec
from phast.palette.base import ThresholdCondition
from phast.printable import printable
from phast.runtime.observer import Observer, RunningTrial
from phast.tree import CompiledTree, Tick

Extra = Callable[[], Sequence[tuple[str, str]]]
"""What a live view shows besides the tree: (label, text) pairs, asked for when drawing."""

_STYLE = {
    int(Status.SUCCESS): ("✓", "green"),
    int(Status.FAILURE): ("✗", "red"),
    int(Status.NOT_TICKED): ("·", "dim"),
    int(Status.RUNNING): ("…", "yellow"),
}


def _vec(values: Sequence[float], fmt: str = "+.2f") -> str:
    return "(" + ", ".join(format(v, fmt) for v in values) + ")"


class TreeMonitor:
    """Shows a :class:`CompiledTree` as it ticks. Use as a context manager around a run."""

    def __init__(
        self,
        compiled: CompiledTree,
        *,
        console: Console | None = None,
        refresh_hz: float = 10.0,
        plain_period_s: float = 1.0,
        title: str = "",
        extra: Extra | None = None,
    ) -> None:
        self.compiled = compiled
        self.console = console or Console(emoji=False)
        self.live_mode = self.console.is_terminal
        self.refresh_s = 1.0 / refresh_hz
        self.plain_period_s = plain_period_s
        self.title = title or (compiled.tree.name if compiled.tree else "tree")
        self._live: Live | None = None
        self._last_draw = -math.inf
        self._last_plain_t = -math.inf
        self._tick: Tick | None = None
        self._u: Sequence[float] = (0.0, 0.0, 0.0)
        self._time_s = 0.0
        self._extra = extra
        self._nodes = self._node_table()
        self.lines_printed = 0

    def _node_table(self) -> list[tuple[int, str, str, Any]]:
        """(slot, kind, name, palette node or None) in trace order."""
        tree = self.compiled.tree
        leaves: list[Any] = [None]
        if tree is not None:
            for phase in tree.phases:
                leaves += [None, *phase.conditions, *phase.scans]
        else:
            leaves = [None] * len(self.compiled.nodes)
        return [(i.slot, i.kind, i.name, leaf)
                for i, leaf in zip(self.compiled.nodes, leaves, strict=True)]

    # --- lifecycle ---------------------------------------------------------------------------
    def __enter__(self) -> TreeMonitor:
        if self.live_mode:
            self._live = Live(self.render(), console=self.console, auto_refresh=False,
                              transient=False)
            self._live.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.update(self.render(), refresh=True)
            self._live.__exit__(None, None, None)
            self._live = None
        elif self._tick is not None:
            self._print_plain()

    def update(self, time_s: float, tick: Tick, u: Sequence[float]) -> None:
        """Record the latest tick; redraw or print when it is time (wall clock for the live
        view, simulated time for plain lines)."""
        self._tick = tick
        self._u = u
        self._time_s = time_s
        if self._live is not None:
            now = time.monotonic()
            if now - self._last_draw >= self.refresh_s:
                self._last_draw = now
                self._live.update(self.render(), refresh=True)
        elif time_s - self._last_plain_t >= self.plain_period_s:
            self._last_plain_t = time_s
            self._print_plain()

    # --- rendering ---------------------------------------------------------------------------
    def phase_label(self) -> str:
        if self._tick is None:
            return "—"
        return self.compiled.phase_name(self._tick.active) or "none (hold)"

    def condition_texts(self) -> dict[int, str]:
        world = self.compiled.world
        board = getattr(self.compiled, "board", None)
        out = {}
        for slot, kind, _, node in self._nodes:
            if kind == "condition" and isinstance(node, ThresholdCondition):
                out[slot] = node.explain(world, board)
        return out

    def render(self) -> Group:
        statuses = self._tick.statuses if self._tick is not None else [0] * len(self._nodes)
        explain = self.condition_texts()
        table = Table(title=Text(printable(f"{self.title} — t = {self._time_s:6.2f} s — active: "
                                           f"{self.phase_label()}")),
                      expand=False, show_edge=False, pad_edge=False)
        table.add_column("", width=2)
        table.add_column("node")
        table.add_column("what")
        table.add_column("now")
        for slot, kind, name, node in self._nodes:
            sym, style = _STYLE.get(statuses[slot], ("?", ""))
            shown = printable(name)
            if kind == "root":
                label, what = Text(shown, style="bold"), "Fallback"
            elif kind == "phase":
                label, what = Text(f" {shown}", style="bold cyan"), "phase"
            elif kind == "condition":
                label, what = Text(f"    if {shown}"), node.describe() if node else ""
            else:
                active = self._tick is not None and statuses[slot] == int(Status.SUCCESS)
                label = Text(f"    do {shown}", style="bold yellow" if active else "")
                what = node.describe() if node else ""
            table.add_row(Text(sym, style=style), label, Text(printable(what)),
                          Text(printable(explain.get(slot, ""))))
        return Group(table, Text(self.status_line()))

    def status_line(self) -> str:
        parts = [f"input {_vec(self._u)}"]
        if self._tick is not None:
            cmd: Pose = self._tick.command
            parts.append(f"command xyz {_vec(cmd.position, '.3f')} m, rot "
                         f"{_vec(quat_to_rotvec(cmd.quat), '+.2f')} rad")
        if self._extra is not None:
            parts.extend(f"{label} {text}" for label, text in self._extra())
        return " | ".join(parts)

    def plain_line(self) -> str:
        explain = self.condition_texts()
        active = self._tick.active if self._tick is not None else -1
        conds = [
            explain[info.slot] for info in self.compiled.nodes
            if info.slot in explain and (info.phase == active or active < 0)
        ]
        cond_text = f" [{'; '.join(dict.fromkeys(conds))}]" if conds else ""
        return f"t={self._time_s:6.2f}s phase={self.phase_label()}{cond_text} | {self.status_line()}"

    def _print_plain(self) -> None:
        self.console.print(printable(self.plain_line()), markup=False, emoji=False,
                           highlight=False, soft_wrap=True)
        self.lines_printed += 1


class LiveObserver(Observer):
    """Shows the tree of a trial in a :class:`TreeMonitor` while it runs, with the task's live
    series (:attr:`~phast.tasks.base.Series.live`)."""

    def __init__(self, console: Console | None = None, *, refresh_hz: float = 10.0,
                 plain_period_s: float = 1.0) -> None:
        self.console = console
        self.refresh_hz = refresh_hz
        self.plain_period_s = plain_period_s
        self.monitor: TreeMonitor | None = None

    def on_start(self, trial: RunningTrial) -> None:
        policy = trial.policy
        if not isinstance(policy, CompiledTree):
            return
        task = trial.task
        live = [(i, s) for i, s in enumerate(task.SERIES) if s.live]

        def extra() -> list[tuple[str, str]]:
            values = task.sample()
            return [(s.label, f"{values[i]:{s.fmt}} {s.unit}") for i, s in live]

        self.monitor = TreeMonitor(policy, console=self.console, refresh_hz=self.refresh_hz,
                                   plain_period_s=self.plain_period_s,
                                   title=trial.config.controller.name, extra=extra)
        self.monitor.__enter__()

    def on_tick(self, trial: RunningTrial) -> None:
        if self.monitor is not None and trial.tick is not None:
            self.monitor.update(trial.t, trial.tick, trial.u)

    def on_end(self, trial: RunningTrial, result: Any) -> None:
        self.close()

    def close(self) -> None:
        if self.monitor is not None:
            self.monitor.__exit__(None, None, None)
            self.monitor = None
