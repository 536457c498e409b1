"""Studio runs: one closed-loop trial each, in a worker thread, watched over a websocket.

A run (docs/design.md §13) is made from a :class:`RunRequest` — a tree of the workspace (or
the XML of the editor, or a baseline's name), a scene, a simulation and an operator: a
simulated preset, or ``"browser"`` for the page's keyboard or gamepad — and goes through the
same runtime as ``phast run``: :func:`~phast.runtime.trial.run_trial` with its input stage,
watchdog and safety stage. The studio only attaches observers: a :class:`~phast.studio.
pacing.Pacer` holding the trial to wall-clock time (with pause), a :class:`~phast.studio.
stream.FrameStream` publishing it, and the trace that the trial's report is drawn from at
the end (without rendered frames: rendering would stall the live view).

The browser operator is the input source ``browser:RUN_ID`` (:mod:`phast.inputs.browser`):
the run opens its link, the websocket feeds it. Every source is wrapped so that *stop* ends
the trial at the next tick, cleanly, as a device's stop button does (the trial's reason
says so).

A run starts when its first watcher connects (one nobody watches within
:data:`UNWATCHED_S` is dropped), runs in a daemon thread (the event loop is
never blocked) and hands its messages to the event loop, which passes them to every watcher
(:class:`Watcher`); a watcher that falls behind loses the oldest frames, never the order. A
watcher that joins late gets the ``start`` message, the newest frame and, when the run is
over, its ``end`` and ``report``.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import shutil
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from phast.baselines.registry import BASELINES, load_controller
from phast.controller import Controller, ControllerError, TreeController
from phast.diagnostics import TreeFileError
from phast.formats.btcpp import load_tree_string
from phast.inputs.base import InputEnded, InputSource, Sample, SourceError, TrialView
from phast.inputs.browser import close_link, open_link
from phast.inputs.registry import PRESETS
from phast.robots.registry import simulation_names
from phast.runtime.config import TrialConfig
from phast.runtime.observer import Observer
from phast.runtime.sources import make_source
from phast.runtime.trial import check_duration_s, check_rate_hz, run_trial
from phast.scene import Scene, SceneError, load_scene
from phast.studio.pacing import Pacer
from phast.studio.stream import FrameStream
from phast.studio.workspace import Workspace, WorkspaceError

BROWSER = "browser"
"""The operator that is the page's keyboard or gamepad."""
MAX_ACTIVE_RUNS = 2
"""Runs that may be set up or running at once (the machine's cores)."""
MAX_KEPT_RUNS = 16
"""Finished runs kept with their reports; older ones are forgotten."""
UNWATCHED_S = 30.0
"""A run nobody has watched this long after it was made is dropped (it never started)."""
WATCHER_BACKLOG = 256
"""Messages a watcher may fall behind before its oldest are dropped."""

STOPPED_REASON = "stopped by the user"
"""How a run the page's Stop ended says so (then ``after T s``): a stop, never a failure."""


class RunError(ValueError):
    """A run that cannot be made: an unknown tree, scene, simulation or operator, a bad rate
    or duration, too many runs at once."""


@dataclass(frozen=True)
class RunRequest:
    """What a run is: ``tree`` a workspace path of a tree file or a baseline's name (or
    ``xml``, the editor's tree as text, named ``tree``), ``scene`` a workspace path of a scene
    file (``None``: the packaged default), ``sim`` a simulation, ``operator`` a preset or
    ``"browser"``, the operator's ``seed``, the tick rate (Hz) and the duration (s; ``None``:
    the scene's time limit)."""

    tree: str
    sim: str = "kinematic"
    operator: str = "joystick"
    scene: str | None = None
    seed: int = 0
    rate_hz: float = 100.0
    duration_s: float | None = None
    xml: str | None = None


class StoppableSource:
    """An input source that ends the trial at the next tick once :meth:`stop` is called (an
    :class:`~phast.inputs.base.InputEnded`, the person ending it on purpose: ``stopped by the
    user after 9.2 s``), else passes the inner source through."""

    def __init__(self, inner: InputSource) -> None:
        self.inner = inner
        self.name = inner.name
        self.stopped = False

    @property
    def mode_switches(self) -> int:
        return self.inner.mode_switches

    def stop(self) -> None:
        self.stopped = True

    def start(self, view: TrialView, seed: int) -> None:
        self.inner.start(view, seed)

    def read(self, t: float) -> Sequence[Sample]:
        if self.stopped:
            raise InputEnded(f"{STOPPED_REASON} after {t:.1f} s")
        return self.inner.read(t)


class Watcher:
    """One websocket's view of a run: the messages it has yet to send."""

    def __init__(self) -> None:
        self.queue: deque[str] = deque(maxlen=WATCHER_BACKLOG)
        self.ready = asyncio.Event()

    def put(self, message: str) -> None:
        self.queue.append(message)
        self.ready.set()

    async def next_batch(self) -> list[str]:
        """Wait for messages; all that are there, oldest first."""
        while not self.queue:
            self.ready.clear()
            await self.ready.wait()
        out = list(self.queue)
        self.queue.clear()
        return out


class Run:
    """One studio run (see the module docstring). ``state``: ``ready``, ``running``,
    ``paused``, ``done`` or ``failed``."""

    def __init__(self, run_id: str, request: RunRequest, config: TrialConfig,
                 source: StoppableSource, report_dir: Path, tree_source: str,
                 loop: asyncio.AbstractEventLoop, on_finish: Callable[[Run], None]) -> None:
        self.id = run_id
        self.request = request
        self.config = config
        self.source = source
        self.report_dir = report_dir
        self.tree_source = tree_source
        self.loop = loop
        self.state = "ready"
        self.error = ""
        self.result: dict[str, Any] | None = None
        self.pacer = Pacer()
        self.stream = FrameStream(self._publish)
        self.watchers: list[Watcher] = []
        self.start_message: str | None = None
        self.last_frame: str | None = None
        self.closing: list[str] = []
        self.created = time.time()
        self._on_finish = on_finish
        self._thread: threading.Thread | None = None

    @property
    def active(self) -> bool:
        return self.state in ("ready", "running", "paused")

    # --- messages (called in the event loop) ---------------------------------------------
    def watch(self) -> Watcher:
        """A new watcher, given what it missed; the first one starts the run."""
        w = Watcher()
        for message in (self.start_message, self.last_frame, *self.closing):
            if message is not None:
                w.put(message)
        if self.state not in ("running", "paused", "done", "failed"):
            w.put(self._status())
        self.watchers.append(w)
        if self.state == "ready" and self._thread is None:
            self.start()
        return w

    def unwatch(self, w: Watcher) -> None:
        if w in self.watchers:
            self.watchers.remove(w)

    def _deliver(self, kind: str, message: str) -> None:
        if kind == "start":
            self.start_message = message
        elif kind == "frame":
            self.last_frame = message
        elif kind in ("end", "report", "error"):
            self.closing.append(message)
        for w in self.watchers:
            w.put(message)

    def _publish(self, kind: str, message: str) -> None:
        """From the trial's thread: hand a message to the event loop."""
        with contextlib.suppress(RuntimeError):  # a closed event loop: nobody is watching
            self.loop.call_soon_threadsafe(self._deliver, kind, message)

    def _status(self) -> str:
        return json.dumps({"type": "status", "state": self.state, "id": self.id})

    def _say_status(self) -> None:
        self._deliver("status", self._status())

    # --- control ---------------------------------------------------------------------------
    def start(self) -> None:
        self.state = "running"
        self._say_status()
        self._thread = threading.Thread(target=self._work, name=f"studio-run-{self.id}",
                                        daemon=True)
        self._thread.start()

    def pause(self) -> None:
        if self.state == "running":
            self.pacer.pause()
            self.state = "paused"
            self._say_status()

    def resume(self) -> None:
        if self.state == "paused":
            self.pacer.resume()
            self.state = "running"
            self._say_status()

    def stop(self) -> None:
        """End the trial at its next tick (a run not started yet never starts)."""
        if self.state == "ready":
            self.state = "done"
            if self.request.operator == BROWSER:
                close_link(self.id)
            self._deliver("end", json.dumps({"type": "end", "result": None,
                                             "reason": f"{STOPPED_REASON} before it started",
                                             "success": False, "stopped": True}))
            self._on_finish(self)
            return
        self.source.stop()
        self.pacer.release()

    def join(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)

    # --- the trial (in its thread) ---------------------------------------------------------
    def _work(self) -> None:
        from phast.observers.trace import TraceObserver

        trace = TraceObserver()
        observers: list[Observer] = [self.pacer, self.stream, trace]
        try:
            result = run_trial(self.config, observers=observers)
        except Exception as exc:  # a trial that cannot be set up: say why, in the page
            self._fail(f"{type(exc).__name__}: {exc}" if not isinstance(exc, ValueError)
                       else str(exc))
            return
        finally:
            if self.request.operator == BROWSER:
                close_link(self.id)
        data = result.to_json()
        data["pacing"] = {"missed_deadlines": self.pacer.missed, "stalls": self.pacer.stalls,
                          "max_late_ms": round(self.pacer.max_late_s * 1e3, 2),
                          "frames": self.stream.frames}
        self.result = data
        self.state = "done"
        self._publish("end", json.dumps({"type": "end", "result": data, "reason": result.reason,
                                         "success": result.success,
                                         "stopped": self.source.stopped and not result.success}))
        try:
            self._report(result, trace)
        except Exception as exc:  # the run is over; the report is a bonus
            self._publish("report", json.dumps({"type": "report", "url": None,
                                      "error": f"no report: {exc}"}))
        finally:
            self.loop.call_soon_threadsafe(self._on_finish, self)

    def _fail(self, message: str) -> None:
        self.state = "failed"
        self.error = message
        self._publish("error", json.dumps({"type": "error", "message": message}))
        with contextlib.suppress(RuntimeError):
            self.loop.call_soon_threadsafe(self._on_finish, self)

    def _report(self, result: Any, trace: Any) -> None:
        from phast.report.page import write_trial_report
        from phast.studio.plotting import PLOT_LOCK

        controller = self.config.controller
        tree = controller.tree if isinstance(controller, TreeController) else None
        notes = []
        if self.config.sim != "kinematic":
            notes.append("The studio's report has no rendered frames: the run view showed the "
                         "scene live, and rendering would stall it. phast run --report renders "
                         "them.")
        with PLOT_LOCK:
            write_trial_report(self.report_dir, result, trace.trace, self.config.scene, (),
                               tree=tree, tree_source=self.tree_source, notes=notes)
        self._publish("report", json.dumps({"type": "report",
                                            "url": f"/api/runs/{self.id}/report/report.html"}))


class RunManager:
    """The studio's runs, by id (see the module docstring)."""

    def __init__(self, workspace: Workspace, reports_root: Path) -> None:
        self.workspace = workspace
        self.reports_root = reports_root
        self.runs: dict[str, Run] = {}

    def create(self, request: RunRequest, loop: asyncio.AbstractEventLoop) -> Run:
        """Check ``request`` and make its run (not started); :class:`RunError` says what is
        wrong."""
        for old in list(self.runs.values()):
            if old.state == "ready" and time.time() - old.created > UNWATCHED_S:
                old.stop()
        active = [r for r in self.runs.values() if r.active]
        if len(active) >= MAX_ACTIVE_RUNS:
            raise RunError(f"{len(active)} runs are going on already; stop one first "
                           f"(at most {MAX_ACTIVE_RUNS} at once)")
        controller, tree_source = self._controller(request)
        scene = self._scene(request.scene)
        if isinstance(controller, TreeController):
            try:
                controller.check(scene.build_world())
            except ControllerError as exc:
                raise RunError(str(exc)) from None
        if request.sim not in simulation_names():
            raise RunError(f"unknown simulation {request.sim!r} (choose from "
                           f"{', '.join(simulation_names())})")
        problem = check_rate_hz(request.rate_hz) or check_duration_s(request.duration_s)
        if problem:
            raise RunError(problem)
        run_id = uuid.uuid4().hex[:12]
        if request.operator == BROWSER:
            open_link(run_id)
            spec = f"{BROWSER}:{run_id}"
        elif request.operator in PRESETS:
            spec = request.operator
        else:
            raise RunError(f"unknown operator {request.operator!r} (a preset: "
                           f"{PRESETS.listing()}; or {BROWSER!r} for this page's keyboard "
                           "or gamepad)")
        try:
            source = StoppableSource(make_source(spec))
        except SourceError as exc:
            close_link(run_id)
            raise RunError(str(exc)) from None
        config = TrialConfig(controller, scene, source, seed=request.seed,
                             rate_hz=request.rate_hz, duration_s=request.duration_s,
                             sim=request.sim)
        run = Run(run_id, request, config, source, self.reports_root / run_id, tree_source,
                  loop, self._finished)
        self.runs[run_id] = run
        return run

    def get(self, run_id: str) -> Run | None:
        return self.runs.get(run_id)

    def _controller(self, request: RunRequest) -> tuple[Controller, str]:
        if request.xml is not None:
            result = load_tree_string(request.xml, request.tree or "<editor>")
            if result.tree is None or result.errors:
                raise RunError(str(TreeFileError(result.diagnostics)))
            name = Path(request.tree).stem if request.tree else result.tree.name
            return TreeController(result.tree, name=name), request.tree
        if request.tree in BASELINES:
            return load_controller(request.tree), ""
        try:
            path = self.workspace.resolve(request.tree)
        except WorkspaceError as exc:
            raise RunError(f"{exc} (or a baseline: {BASELINES.listing()})") from None
        if not path.is_file():
            raise RunError(f"{request.tree}: no such tree in the workspace (or a baseline: "
                           f"{BASELINES.listing()})")
        try:
            return load_controller(path), request.tree
        except ControllerError as exc:
            raise RunError(str(exc)) from None

    def _scene(self, rel: str | None) -> Scene:
        if rel is None:
            return load_scene()
        try:
            path = self.workspace.resolve(rel, ".toml")
        except WorkspaceError as exc:
            raise RunError(str(exc)) from None
        try:
            return replace(load_scene(path), source=rel)
        except SceneError as exc:
            raise RunError(str(exc)) from None

    def _finished(self, run: Run) -> None:
        done = sorted((r for r in self.runs.values() if not r.active), key=lambda r: r.created)
        for old in done[:max(0, len(done) - MAX_KEPT_RUNS)]:
            self.runs.pop(old.id, None)
            shutil.rmtree(old.report_dir, ignore_errors=True)

    def stop_all(self, timeout_s: float = 5.0) -> None:
        """Stop every run and wait for their threads (the server is shutting down)."""
        for run in list(self.runs.values()):
            if run.active:
                run.stop()
        for run in list(self.runs.values()):
            run.join(timeout_s)
