"""MuJoCo's viewer window on a running trial: :class:`ViewerObserver` (``phast teleop``).

The window is ``mujoco.viewer.launch_passive``: it draws on its own thread; a thread of the
observer hands it the newest snapshot of the trial, which the loop leaves at most ``fps``
times a second of wall time (the control loop never waits for drawing). A robot simulated in MuJoCo
(:class:`~phast.robots.MujocoViewable`) is shown as it is; any other (the kinematic arm) through
a model of the scene's objects (:func:`phast.sim.mujoco_scene.build_view_spec`) whose grasped
object and end-effector marker follow the world. The task's markers (a stream of liquid) are
drawn in.

On top, an overlay: the time, the active phase, the task's live features (the distance to the
cup, the tilt, ...), lines the caller adds (the device's state, the mode) and, at the bottom,
a help text (the keyboard's keys). Key presses go to ``key_sink`` through
:class:`~phast.devices.viewer_keys.ViewerKeys`; closing the window calls ``on_close``.

A window needs a display (:func:`display_available`); under Xvfb it works like any other.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from phast.devices.viewer_keys import KeySink, ViewerKeys
from phast.robots.base import MujocoViewable
from phast.runtime.observer import Observer, RunningTrial

Overlay = Callable[[], Sequence[tuple[str, str]]]
"""Extra overlay lines, (label, value) pairs, asked for when the window is drawn."""

_GUARD = threading.Lock()
"""Held while this module's threads call into a viewer, and by a viewer's destruction: a window
the person closes is torn down by the viewer's own thread, which must not happen in the middle
of a call from another thread (it crashes the process)."""
_made: list[Any] = []


class ViewerError(RuntimeError):
    """The viewer window cannot be opened (no display, no OpenGL)."""


def display_available() -> bool:
    """Whether a window can be opened here (a display on Linux; always on macOS and Windows)."""
    if sys.platform.startswith("linux") or "bsd" in sys.platform:
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


class ViewerObserver(Observer):
    """Shows the trial in MuJoCo's viewer (see the module docstring).

    The window draws from a copy of the state of its own (a private ``MjData``), which a
    thread of this observer updates and hands to the viewer; the control loop only leaves a
    snapshot (positions, overlay, markers) at most ``fps`` times a second and never waits for
    drawing, however slow the OpenGL is.
    """

    def __init__(self, *, fps: float = 30.0, key_sink: KeySink | None = None,
                 overlay: Overlay | None = None, help_text: Sequence[tuple[str, str]] = (),
                 on_close: Callable[[], None] | None = None) -> None:
        self.period_s = 1.0 / fps
        self.key_sink = key_sink
        self.keys: ViewerKeys | None = None
        self.overlay = overlay
        self.help_text = tuple(help_text)
        self.on_close = on_close
        self.handle: Any = None
        self.frames = 0
        """Snapshots handed to the window so far."""
        self._viewer_thread: threading.Thread | None = None
        self._pump: threading.Thread | None = None
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._latest: tuple[Any, list[tuple[int, int, str, str]], Sequence[Any]] | None = None
        self._next = 0.0
        self._take: Callable[[], Any] | None = None
        self._apply: Callable[[Any], None] | None = None
        self._series: list[tuple[int, Any]] = []
        self._sim: Any = None

    # --- the window --------------------------------------------------------------------
    def open(self, trial: RunningTrial) -> None:
        """Open the window for ``trial`` (also done by :meth:`on_start`)."""
        if not display_available():
            raise ViewerError("no display for the viewer window (set DISPLAY, or use --view none)")
        import glfw
        import mujoco
        import mujoco.viewer

        if not glfw.init():
            raise ViewerError("cannot open a window: GLFW found no usable display")
        _guard_viewer_teardown(mujoco.viewer)
        robot = trial.robot
        if isinstance(robot, MujocoViewable):
            model, data = robot.model, mujoco.MjData(robot.model)
            self._take, self._apply = _copy_of(robot, model, data, mujoco)
        else:
            model, data, self._take, self._apply = _view_of(trial, mujoco)
        self._apply(self._take())
        self.keys = ViewerKeys(self.key_sink) if self.key_sink is not None else None
        before = set(threading.enumerate())
        self.handle = mujoco.viewer.launch_passive(
            model, data, key_callback=self.keys.key_callback if self.keys else None,
            show_left_ui=False, show_right_ui=False)
        started = [t for t in threading.enumerate() if t not in before]
        self._viewer_thread = started[0] if started else None
        self._sim = _made.pop() if _made else None
        _overview(self.handle.cam)
        self._series = [(i, s) for i, s in enumerate(trial.task.SERIES) if s.live or s.feature]
        self.snapshot(trial)
        self._pump = threading.Thread(target=self._run, name="phast-viewer", daemon=True)
        self._pump.start()

    def snapshot(self, trial: RunningTrial) -> None:
        """Leave the trial's current state for the window (called from the loop's thread)."""
        if self._take is None:
            return
        import mujoco

        self._latest = (self._take(), self._texts(trial, mujoco), list(trial.task.markers()))
        self._wake.set()

    def _run(self) -> None:
        """The observer's thread: hand the newest snapshot to the window, again and again."""
        import mujoco

        handle = self.handle
        while not self._stop.is_set():
            self._wake.wait(0.25)
            self._wake.clear()
            if self._stop.is_set():
                break
            latest = self._latest
            if latest is None or self._apply is None:
                continue
            with _GUARD:
                if getattr(self._sim, "torn_down", False) or not handle.is_running():
                    closed = True
                else:
                    closed = False
                    self._hand_over(handle, latest, mujoco)
            if closed:
                if self.on_close is not None:
                    self.on_close()
                break

    def _hand_over(self, handle: Any, latest: Any, mujoco: Any) -> None:
        state, texts, markers = latest
        assert self._apply is not None
        self._apply(state)
        handle.set_texts(texts)
        scn = handle.user_scn
        if scn is not None:
            with handle.lock():
                scn.ngeom = 0
                for centre, radius, rgba in markers[:scn.maxgeom]:
                    mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                                        [radius, 0.0, 0.0], list(centre), _EYE9, list(rgba))
                    scn.ngeom += 1
        handle.sync()
        self.frames += 1

    def _texts(self, trial: RunningTrial, mujoco: Any) -> list[tuple[int, int, str, str]]:
        tick = trial.tick
        names = trial.policy.phase_names
        phase = "—" if tick is None else (names[tick.active] if tick.active >= 0 else
                                          "none (holding)")
        rows = [("time", f"{trial.t:.1f} s"), ("phase", phase)]
        if self._series:
            values = trial.task.sample()
            rows += [(s.label, f"{values[i]:{s.fmt}} {s.unit}") for i, s in self._series]
        if self.overlay is not None:
            rows += list(self.overlay())
        font = mujoco.mjtFontScale.mjFONTSCALE_150
        grid = mujoco.mjtGridPos
        texts = [(font, grid.mjGRID_TOPLEFT, "\n".join(r[0] for r in rows),
                  "\n".join(r[1] for r in rows))]
        if self.help_text:
            texts.append((font, grid.mjGRID_BOTTOMLEFT, "\n".join(k for k, _ in self.help_text),
                          "\n".join(v for _, v in self.help_text)))
        return texts

    # --- observer ----------------------------------------------------------------------
    def on_start(self, trial: RunningTrial) -> None:
        if self.handle is None:
            self.open(trial)

    def on_tick(self, trial: RunningTrial) -> None:
        now = time.monotonic()
        if now >= self._next:
            self._next = now + self.period_s
            self.snapshot(trial)

    def on_end(self, trial: RunningTrial, result: Any) -> None:
        self.snapshot(trial)

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._pump is not None:
            self._pump.join(10.0)
            self._pump = None
        if self.handle is not None:
            self.handle.close()
            self.handle = None
        if self._viewer_thread is not None:
            self._viewer_thread.join(10.0)
            self._viewer_thread = None


_EYE9 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]


def _guard_viewer_teardown(viewer: Any) -> None:
    """Make the viewers ``mujoco.viewer`` creates wait for :data:`_GUARD` before they tear down
    (and say that they did), by giving it a subclass of its simulate object to create."""
    base = viewer._Simulate
    if getattr(base, "phast_guarded", False):
        return

    class GuardedSimulate(base):  # type: ignore[misc, valid-type]
        phast_guarded = True

        def __init__(self, *args: Any) -> None:
            super().__init__(*args)
            self.torn_down = False
            _made.append(self)

        def destroy(self) -> None:
            with _GUARD:
                self.torn_down = True
                super().destroy()

    viewer._Simulate = GuardedSimulate


def _overview(cam: Any, closer: float = 0.7) -> None:
    """A free camera looking as the scene's overview camera does, ``closer`` times as far (the
    window is wider than a report's frame); the mouse moves it as usual."""
    from phast.sim.mujoco_scene import OVERVIEW_EYE, OVERVIEW_TARGET

    f = [t - e for t, e in zip(OVERVIEW_TARGET, OVERVIEW_EYE, strict=True)]
    dist = math.sqrt(sum(c * c for c in f))
    cam.lookat[:] = OVERVIEW_TARGET
    cam.distance = closer * dist
    cam.azimuth = math.degrees(math.atan2(f[1], f[0]))
    cam.elevation = math.degrees(math.asin(f[2] / dist))


def _copy_of(robot: Any, model: Any, data: Any, mujoco: Any) -> tuple[Callable[[], Any],
                                                                        Callable[[Any], None]]:
    """Snapshots of a MuJoCo robot's positions, and how to put one into the window's data."""
    live = robot.data

    def take() -> Any:
        return (live.qpos.copy(), live.mocap_pos.copy(), live.mocap_quat.copy())

    def apply(state: Any) -> None:
        qpos, mocap_pos, mocap_quat = state
        data.qpos[:] = qpos
        data.mocap_pos[:] = mocap_pos
        data.mocap_quat[:] = mocap_quat
        mujoco.mj_kinematics(model, data)

    return take, apply


def _view_of(trial: RunningTrial, mujoco: Any) -> tuple[Any, Any, Callable[[], Any],
                                                       Callable[[Any], None]]:
    """A model of the scene's objects, snapshots of the world's poses of the moving ones, and
    how to put one into the model's data."""
    from phast.sim.mujoco_scene import VIEW_EE_BODY, build_view_spec

    scene, world = trial.scene, trial.world
    model = build_view_spec(scene).compile()
    data = mujoco.MjData(model)
    mocaps = [int(model.body(VIEW_EE_BODY).mocapid[0])]
    objects = [world.ee]
    if scene.grasped is not None:
        mocaps.append(int(model.body(scene.grasped).mocapid[0]))
        objects.append(world.get(scene.grasped))

    def take() -> Any:
        return [obj.pose for obj in objects]

    def apply(poses: Any) -> None:
        for mocap, pose in zip(mocaps, poses, strict=True):
            data.mocap_pos[mocap] = pose.position
            data.mocap_quat[mocap] = pose.quat
        mujoco.mj_kinematics(model, data)

    return model, data, take, apply


__all__ = ["Overlay", "ViewerError", "ViewerObserver", "display_available"]
