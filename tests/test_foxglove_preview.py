"""A still of a recording's 3D scene, drawn from the SceneUpdate and /tf read back."""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from phast.formats.recording import read_recording
from phast.geometry import Pose
from phast.interop.foxglove import FoxgloveOutput, WorldView
from phast.interop.foxglove.preview import PreviewError, render_png, scene_faces
from phast.scene import load_scene


def _record(path: Path, with_scene: bool = True) -> None:
    scene = load_scene()
    world = scene.build_world()
    view = WorldView.of_scene(world, scene)
    now = time.time_ns()
    with FoxgloveOutput(record=path) as out:
        if with_scene:
            out.log_scene(view.scene_update(now), now)
        out.log_transforms(view.transforms(now), now)
        cup = world.pose_of("cup").position
        world.set_ee_pose(world.ee_command_for(Pose((cup[0] - 0.1, cup[1], cup[2] + 0.1),
                                                    (1.0, 0.0, 0.0, 0.0))))
        out.log_transforms(view.transforms(now + 1000), now + 1000)


def test_faces_follow_the_frames(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    _record(path)
    rec = read_recording(path)
    scene = load_scene()
    cup = scene.object("cup").pose.position
    green = [f for f, c in scene_faces(rec) if c[:3] == pytest.approx((0.55, 0.8, 0.55))]
    centre = np.mean([f.mean(axis=0) for f in green], axis=0)
    # The bottle was moved 0.1 m before and 0.1 m above the cup's opening.
    assert centre == pytest.approx((cup[0] - 0.1, cup[1], cup[2] + 0.1), abs=0.01)
    first = [f for f, c in scene_faces(rec, at_s=0.0)
             if c[:3] == pytest.approx((0.55, 0.8, 0.55))]
    start = np.mean([f.mean(axis=0) for f in first], axis=0)
    assert start == pytest.approx(scene.object("bottle").pose.position, abs=0.01)


def test_render_png(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    _record(path)
    png = render_png(read_recording(path), tmp_path / "scene.png", size_px=(400, 300))
    img = mpimg.imread(png)
    assert img.shape[:2] == (300, 400)
    wood = np.all(np.abs(img[..., :3] - np.array([0.62, 0.45, 0.30])) < 0.25, axis=-1)
    assert wood.mean() > 0.02  # the table is in the picture


def test_a_recording_without_a_scene_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    _record(path, with_scene=False)
    with pytest.raises(PreviewError, match="no /scene"):
        scene_faces(read_recording(path))


def test_phast_replay_still(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from phast.cli import run_command

    rec = tmp_path / "run.mcap"
    pour = Path(__file__).resolve().parents[1] / "activities" / "pour.xml"
    assert run_command(["run", str(pour), "--duration", "1", "--record", str(rec)]) == 0
    png = tmp_path / "still.png"
    assert run_command(["replay", str(rec), "--still", str(png), "--at", "0.5"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert run_command(["replay", str(rec), "--still", str(tmp_path / "x.jpg")]) == 2
    assert "give a .png file" in capsys.readouterr().err
