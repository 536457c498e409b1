"""MuJoCo's viewer on a teleoperation session, under Xvfb: keys typed into the window drive the
arm, the overlay shows the phase, and a screenshot is saved."""

from __future__ import annotations

import time

import pytest
from PIL import Image

from phast.baselines.registry import load_controller
from phast.devices import open_device
from phast.devices.source import DeviceSource
from phast.observers.viewer import ViewerError, ViewerObserver, display_available
from phast.runtime.observer import Observer
from phast.scene import load_scene
from phast.teleop import run_teleop
from xvfb import screenshot, window_box, xdotool, xvfb_display

pytestmark = [pytest.mark.viewer]
POUR = "activities/pour.xml"


class Person(Observer):
    """At the keyboard in front of the window: holds the clutch (Space) and W, and once the
    keyboard has them, half a second more; takes a picture, lets go, and ends the session."""

    def __init__(self, display: str, shot_path, source: DeviceSource) -> None:
        self.display = display
        self.shot_path = shot_path
        self.source = source
        self.box = None
        self.seen_at = None
        self.x_when_pressed = None
        self.x_when_released = None

    def on_tick(self, trial) -> None:
        if trial.k == 30:
            xdotool(self.display, "search", "--name", "MuJoCo", "windowfocus", "--sync")
            xdotool(self.display, "keydown", "space", "keydown", "w")
        elif trial.k > 30 and self.seen_at is None:
            if {"space", "w"} <= self.source.device.held():
                self.seen_at = trial.k
                self.x_when_pressed = trial.world.ee.pose.position[0]
        elif self.seen_at is not None and trial.k == self.seen_at + 50 and self.box is None:
            self.x_when_released = trial.world.ee.pose.position[0]
            time.sleep(0.5)  # let the window draw the newest state
            self.box = window_box(self.display, "MuJoCo")
            screenshot(self.display, self.shot_path, self.box)
            xdotool(self.display, "keyup", "w", "keyup", "space")
            self.source.stop.set("the test is done")


def glfw_done() -> None:
    import glfw

    glfw.terminate()  # before the display goes away


@pytest.mark.parametrize("sim", ["kinematic", pytest.param("mujoco", marks=pytest.mark.mujoco)])
@pytest.mark.slow
def test_the_viewer_window_shows_the_session_and_takes_the_keys(monkeypatch, tmp_path, sim):
    with xvfb_display() as display:
        monkeypatch.setenv("DISPLAY", display)
        assert display_available()
        source = DeviceSource(open_device("keyboard", terminal=False, window=True))
        person = Person(display, tmp_path / f"teleop_{sim}.png", source)
        try:
            session = run_teleop(load_controller(POUR), source, scene=load_scene(), sim=sim,
                                 view="window", duration_s=30.0, live=False, observers=[person])
        finally:
            source.close()
            glfw_done()
    viewer = next(o for o in session.observers if isinstance(o, ViewerObserver))
    assert viewer.frames >= 2  # the first state and later ones (how many: as fast as GL draws)
    assert viewer.keys is not None and viewer.keys.exact
    # Space and W held in the window moved the bottle forward (+x), through the tree and the
    # safety stage; before, without the clutch, nothing moved.
    assert person.seen_at is not None, "the keys never reached the keyboard"
    # 0.5 s held, ramping from a quarter to five eighths of 0.1 m/s: about 2 cm
    assert person.x_when_released > person.x_when_pressed + 0.015
    assert session.result.reason == "the test is done"
    shot = Image.open(person.shot_path).convert("RGB")
    assert shot.size == (person.box[2] - person.box[0], person.box[3] - person.box[1])
    assert len(shot.getcolors(1 << 20) or []) > 500  # a rendered scene, not a blank window
    # The overlay's panel in the top left corner: dark, with the values (time, phase) in white.
    low, high = shot.crop((140, 0, 330, 40)).convert("L").getextrema()
    assert low < 90 and high > 220


@pytest.mark.slow
def test_closing_the_window_stops_the_session(monkeypatch):
    class CloseWindow(Observer):
        """Presses a key in the window (which hands PHAST the GLFW window), then closes it as a
        window manager's close button does (WM_DELETE_WINDOW: GLFW's "should close")."""

        def __init__(self, display):
            self.display = display

        def on_tick(self, trial):
            import glfw

            if trial.k == 10:
                xdotool(self.display, "search", "--name", "MuJoCo", "windowfocus", "--sync")
                xdotool(self.display, "key", "shift")
            keys = viewers[0].keys
            if trial.k >= 20 and keys.window is not None:
                glfw.set_window_should_close(keys.window, True)

    viewers: list[ViewerObserver] = []
    opened = ViewerObserver.open

    def open_and_keep(self, trial):
        viewers.append(self)
        opened(self, trial)

    monkeypatch.setattr(ViewerObserver, "open", open_and_keep)

    with xvfb_display() as display:
        monkeypatch.setenv("DISPLAY", display)
        source = DeviceSource(open_device("keyboard", terminal=False, window=True))
        try:
            session = run_teleop(load_controller(POUR), source, scene=load_scene(),
                                 view="window", duration_s=10.0, live=False,
                                 observers=[CloseWindow(display)])
        finally:
            source.close()
            glfw_done()
    assert session.result.reason == "the viewer window was closed"
    assert session.result.time_s < 5.0


def test_no_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert not display_available()
    source = DeviceSource(open_device("keyboard", terminal=False, window=True))
    try:
        with pytest.raises(ViewerError, match="no display"):
            run_teleop(load_controller(POUR), source, scene=load_scene(), view="window",
                       duration_s=1.0, live=False)
    finally:
        source.close()
