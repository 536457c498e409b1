"""Offscreen rendering of the MuJoCo scene (headless: EGL, Mesa's software rasterizer)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco's rendering

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from phast.images import write_frames, write_png
from phast.scene import load_scene
from phast.sim import render
from phast.sim.mujoco_robot import MujocoRobot

pytestmark = pytest.mark.mujoco


@pytest.fixture(scope="module")
def robot() -> MujocoRobot:
    r = MujocoRobot()
    r.connect(load_scene().build_world())
    yield r
    r.close()


def _read_png(path: Path) -> np.ndarray:
    """Decode a PNG that :func:`phast.images.write_png` wrote: 8-bit RGB."""
    with Image.open(path) as im:
        assert im.format == "PNG" and im.mode == "RGB"
        return np.asarray(im)


def test_renders_the_scene_headless(robot: MujocoRobot, tmp_path: Path) -> None:
    frame = robot.render(320, 240)
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    # not blank: sky, table, arm and objects give many distinct colours and real contrast
    assert frame.std() > 20.0
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 500
    path = write_png(frame, tmp_path / "frame.png")
    np.testing.assert_array_equal(_read_png(path), frame)


def test_the_bottle_is_in_the_frame(robot: MujocoRobot) -> None:
    """Hiding the bottle changes the picture: the camera frames it."""
    m = robot.model
    before = robot.render(320, 240)
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == robot.sm.bottle_body]
    saved = m.geom_rgba[geoms].copy()
    m.geom_rgba[geoms, 3] = 0.0
    try:
        hidden = robot.render(320, 240)
    finally:
        m.geom_rgba[geoms] = saved
    changed = np.any(before != hidden, axis=2)
    assert changed.sum() > 300           # the bottle covers a visible patch of pixels
    rows, cols = np.nonzero(changed)
    assert 0 < cols.mean() < 320 and 0 < rows.mean() < 240


def test_frames_follow_the_simulation(robot: MujocoRobot, tmp_path: Path) -> None:
    from phast.geometry import Pose

    a = robot.render(160, 120)
    robot.command(Pose((0.45, 0.2, 0.35), (1.0, 0.0, 0.0, 0.0)))
    for _ in range(100):
        robot.step(0.01)
    b = robot.render(160, 120)
    assert np.mean(np.any(a != b, axis=2)) > 0.01
    paths = write_frames([a, b], tmp_path)
    assert [p.name for p in paths] == ["frame_000.png", "frame_001.png"]


def test_backend_choice_and_errors(robot: MujocoRobot) -> None:
    assert render.gl_backend("EGL") == "egl"
    with pytest.raises(render.RenderError, match="unknown OpenGL backend"):
        render.gl_backend("vulkan")
    with pytest.raises(render.RenderError, match="larger than"):
        render.SceneRenderer(robot.model, 4000, 3000)
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        write_png(np.zeros((4, 4)), "unused.png")


def test_render_options_take_effect(robot: MujocoRobot) -> None:
    plain = robot.render(160, 120)
    shadowed = robot.render(160, 120, shadows=True)   # a new renderer, not the cached one
    assert np.mean(np.any(plain != shadowed, axis=2)) > 0.01
    # shadows only darken
    assert shadowed.astype(int).sum() < plain.astype(int).sum()
