"""Keys typed into MuJoCo's viewer window reach the keyboard device (Xvfb and xdotool)."""

from __future__ import annotations

import threading
import time

import pytest

from phast.devices import open_device
from phast.devices.viewer_keys import ViewerKeys, glfw_key_name
from xvfb import xdotool, xvfb_display

pytestmark = [pytest.mark.viewer]

SCENE = """<mujoco><worldbody><light pos="0 0 3"/><geom type="plane" size="1 1 .1"/>
<geom type="box" pos="0 0 .1" size=".1 .1 .1" rgba=".8 .2 .2 1"/></worldbody></mujoco>"""


def wait_for(predicate, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def test_glfw_key_names():
    assert glfw_key_name(87) == "w"
    assert glfw_key_name(340) == "shift"
    assert glfw_key_name(32) == "space"
    assert glfw_key_name(256) == "escape"
    assert glfw_key_name(49) == "1"
    assert glfw_key_name(290) is None  # F1 stays the viewer's


@pytest.mark.slow
def test_keys_in_the_viewer_window_are_exact_and_do_not_toggle_its_shortcuts(monkeypatch):
    from PIL import ImageChops, ImageGrab

    with xvfb_display() as display:
        monkeypatch.setenv("DISPLAY", display)
        import mujoco
        import mujoco.viewer

        model = mujoco.MjModel.from_xml_string(SCENE)
        data = mujoco.MjData(model)
        kb = open_device("keyboard", terminal=False, window=True, ramp_s=0.0)
        keys = ViewerKeys(kb.key_event)
        before = set(threading.enumerate())
        viewer = mujoco.viewer.launch_passive(model, data, key_callback=keys.key_callback,
                                              show_left_ui=False, show_right_ui=False)
        threads = [t for t in threading.enumerate() if t not in before]
        try:
            assert wait_for(lambda: subprocess_ok(display, "search", "--name", "MuJoCo"))
            xdotool(display, "search", "--name", "MuJoCo", "windowfocus", "--sync")
            time.sleep(0.5)
            first = ImageGrab.grab(xdisplay=display).convert("RGB")
            xdotool(display, "keydown", "w")
            assert wait_for(lambda: kb.read().axes[0] == 1.0)
            assert keys.exact
            xdotool(display, "keyup", "w")
            assert wait_for(lambda: kb.read().axes == (0.0,) * 6)
            xdotool(display, "keydown", "shift", "keydown", "r")
            assert wait_for(lambda: kb.read().axes == (0.0, 0.0, 0.0, 0.0, 0.0, 1.0))
            xdotool(display, "keyup", "r", "keyup", "shift")
            assert wait_for(lambda: kb.read().axes == (0.0,) * 6)
            xdotool(display, "keydown", "space")
            assert wait_for(lambda: kb.read().buttons == frozenset({"clutch"}))  # releases: a real clutch
            xdotool(display, "keyup", "space")
            xdotool(display, "key", "w", "s", "d", "f")
            time.sleep(0.5)
            last = ImageGrab.grab(xdisplay=display).convert("RGB")
            # W wireframe, S shadows, F contact forces: the viewer saw none of these keys.
            assert ImageChops.difference(first, last).getbbox() is None
        finally:
            viewer.close()
            for t in threads:
                t.join(10)
            kb.close()
            import glfw

            glfw.terminate()  # before the display goes away (else Xlib exits at interpreter exit)


def subprocess_ok(display: str, *args: str) -> bool:
    import subprocess

    try:
        xdotool(display, *args)
    except subprocess.CalledProcessError:
        return False
    return True
