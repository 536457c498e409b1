"""Offscreen rendering of the MuJoCo scene to numpy RGB arrays (:mod:`phast.images` writes them).

Headless: no display, no GPU needed. The OpenGL backend is chosen by ``backend`` or the
``MUJOCO_GL`` environment variable — ``egl`` (default on Linux without a display; Mesa's
software rasterizer llvmpipe does the work on a machine without a GPU), ``osmesa``, or ``glfw``
(needs a display). The context is created by this module directly, so the choice holds even if
``mujoco`` was imported before ``MUJOCO_GL`` was set. One backend per process: EGL and OSMesa
both fix PyOpenGL's platform on first use.

Debian packages for the ``egl`` backend on a fresh machine (bookworm):
``libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0`` (``libgbm1`` and ``libglvnd0`` come with
them). For ``osmesa``: ``libosmesa6``. PyOpenGL comes with the ``mujoco`` wheel.

Cost on a 2-core machine without GPU (``benchmarks/render.py``): see that benchmark; shadows
and reflections are off by default because they roughly double the software-rendering time.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from types import TracebackType
from typing import Any

if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from phast.robots.base import Marker

BACKENDS = ("egl", "osmesa", "glfw")


class RenderError(RuntimeError):
    """Rendering is not possible here (no OpenGL backend, missing system libraries)."""


def gl_backend(backend: str | None = None) -> str:
    """The backend that :class:`SceneRenderer` will use: ``backend``, else ``MUJOCO_GL``."""
    name = (backend or os.environ.get("MUJOCO_GL") or "").strip().lower()
    if not name:
        name = "egl" if sys.platform.startswith("linux") and not os.environ.get("DISPLAY") \
            else "glfw"
    if name not in BACKENDS:
        raise RenderError(f"unknown OpenGL backend {name!r}: use one of {', '.join(BACKENDS)}")
    return name


_APT_HINT = {
    "egl": "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0",
    "osmesa": "apt-get install -y libosmesa6",
    "glfw": "a display (DISPLAY) and libglfw3; for headless use MUJOCO_GL=egl",
}


def _gl_context(backend: str, width: int, height: int) -> Any:
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.glfw import GLContext
        ctx = GLContext(width, height)
    except Exception as exc:
        raise RenderError(
            f"cannot create an OpenGL context with the {backend!r} backend ({exc}); "
            f"it needs: {_APT_HINT[backend]}"
        ) from exc
    return ctx


def default_camera() -> mujoco.MjvCamera:
    """A free camera in front of and left of the table, framing arm, table, cup and bottle."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (0.33, 0.06, 0.22)
    cam.distance = 1.4
    cam.azimuth = 210.0
    cam.elevation = -20.0
    return cam


class SceneRenderer:
    """Renders frames of a model's state offscreen.

    >>> with SceneRenderer(model, 640, 480) as r:      # doctest: +SKIP
    ...     rgb = r.render(data)                        # (480, 640, 3) uint8
    """

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480, *,
                 backend: str | None = None, shadows: bool = False,
                 reflections: bool = False, camera: mujoco.MjvCamera | str | None = None,
                 max_geoms: int = 2000) -> None:
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise RenderError(
                f"{width}x{height} is larger than the model's offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        self.model = model
        self.width, self.height = width, height
        self.backend = gl_backend(backend)
        self._ctx = _gl_context(self.backend, width, height)
        self._ctx.make_current()
        self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scene = mujoco.MjvScene(model, maxgeom=max_geoms)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = reflections
        self.option = mujoco.MjvOption()
        self.camera = self._camera(camera)
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.zeros((height, width, 3), dtype=np.uint8)

    def _camera(self, camera: mujoco.MjvCamera | str | None) -> mujoco.MjvCamera:
        if camera is None:
            return default_camera()
        if isinstance(camera, str):
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = self.model.camera(camera).id
            return cam
        return camera

    def render(self, data: mujoco.MjData,
               camera: mujoco.MjvCamera | str | None = None,
               markers: Iterable[Marker] = ()) -> np.ndarray:
        """One RGB frame (height, width, 3), uint8, of ``data``'s current state.

        ``markers`` are extra spheres drawn into this frame only (e.g. a liquid stream):
        (centre xyz in metres, radius in metres, rgba).
        """
        if self._con is None:
            raise RenderError("renderer is closed")
        cam = self.camera if camera is None else self._camera(camera)
        self._ctx.make_current()
        mujoco.mjv_updateScene(self.model, data, self.option, None, cam,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        scn = self._scene
        eye = np.eye(3).flatten()
        for centre, radius, rgba in markers:
            if scn.ngeom >= scn.maxgeom:
                break
            mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                                np.array([radius, radius, radius]), np.asarray(centre, float),
                                eye, np.asarray(rgba, np.float32))
            scn.ngeom += 1
        mujoco.mjr_render(self._rect, self._scene, self._con)
        mujoco.mjr_readPixels(self._rgb, None, self._rect, self._con)
        return np.flipud(self._rgb).copy()

    def close(self) -> None:
        if self._con is not None:
            self._ctx.make_current()
            self._con.free()
            self._con = None
            self._ctx.free()

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
