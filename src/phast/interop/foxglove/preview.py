"""A still picture of a recording's 3D scene, drawn from its ``SceneUpdate`` and ``/tf``.

What Foxglove's 3D panel does, in small: every entity is placed in its frame (a frame-locked
entity moves with the frame's latest transform at the chosen time), every primitive at its
pose in the entity, and the faces are drawn with matplotlib's 3D axes (painter's order per
face, flat shading by the face's angle to a light). It reads the decoded messages of
:func:`~phast.formats.recording.read_recording`, so the picture shows what the file holds,
not what the simulation had.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from phast.formats.recording import Recording
from phast.interop.foxglove.messages import WORLD_FRAME
from phast.interop.foxglove.output import SCENE, TF

_CYL_SEGMENTS = 24
_SPHERE_SEGMENTS = 10


class PreviewError(ValueError):
    """A recording without the scene or the frames a picture needs."""


def _quat(q: Mapping[str, float]) -> np.ndarray:
    """A rotation matrix from a Foxglove quaternion dict (missing fields are 0, w 1 if empty)."""
    x, y, z = q.get("x", 0.0), q.get("y", 0.0), q.get("z", 0.0)
    w = q.get("w", 0.0 if (x or y or z) else 1.0)
    n = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _vec(v: Mapping[str, float] | None) -> np.ndarray:
    v = v or {}
    return np.array([v.get("x", 0.0), v.get("y", 0.0), v.get("z", 0.0)])


def _pose(p: Mapping[str, Any] | None) -> tuple[np.ndarray, np.ndarray]:
    p = p or {}
    return _quat(p.get("orientation", {})), _vec(p.get("position"))


def _rgba(c: Mapping[str, float] | None) -> tuple[float, float, float, float]:
    c = c or {}
    return (c.get("r", 0.0), c.get("g", 0.0), c.get("b", 0.0), c.get("a", 0.0))


def _box(size: np.ndarray) -> list[np.ndarray]:
    hx, hy, hz = 0.5 * size
    c = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1)
                  for sz in (-1, 1)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return [c[list(q)] for q in quads]


def _cylinder(size: np.ndarray, bottom: float, top: float) -> list[np.ndarray]:
    rx, ry, h = 0.5 * size[0], 0.5 * size[1], size[2]
    a = np.linspace(0.0, 2 * math.pi, _CYL_SEGMENTS, endpoint=False)
    ring = np.stack([np.cos(a) * rx, np.sin(a) * ry], axis=1)
    lo = np.column_stack([ring * bottom, np.full(len(a), -0.5 * h)])
    hi = np.column_stack([ring * top, np.full(len(a), 0.5 * h)])
    faces = [np.array([lo[i], lo[(i + 1) % len(a)], hi[(i + 1) % len(a)], hi[i]])
             for i in range(len(a))]
    return [*faces, lo[::-1], hi]


def _sphere(size: np.ndarray) -> list[np.ndarray]:
    n = _SPHERE_SEGMENTS
    th = np.linspace(0.0, math.pi, n + 1)
    ph = np.linspace(0.0, 2 * math.pi, 2 * n + 1)
    r = 0.5 * size
    pts = np.array([[[r[0] * math.sin(t) * math.cos(p), r[1] * math.sin(t) * math.sin(p),
                      r[2] * math.cos(t)] for p in ph] for t in th])
    return [np.array([pts[i, j], pts[i, j + 1], pts[i + 1, j + 1], pts[i + 1, j]])
            for i in range(n) for j in range(2 * n)]


def _triangles(prim: Mapping[str, Any]) -> list[np.ndarray]:
    pts = np.array([_vec(p) for p in prim.get("points", [])])
    if len(pts) == 0:
        return []
    idx = prim.get("indices")
    tri = np.asarray(idx, dtype=int).reshape(-1, 3) if idx else np.arange(len(pts)).reshape(-1, 3)
    return list(pts[tri])


def _subdivide(face: np.ndarray, max_edge_m: float) -> list[np.ndarray]:
    """A quad cut into a grid of quads no longer than ``max_edge_m`` (the painter's sort of
    matplotlib orders faces by their centres, so large faces must become small ones)."""
    if len(face) != 4:
        return [face]
    a, b, c, d = face
    nu = max(1, math.ceil(max(np.linalg.norm(b - a), np.linalg.norm(c - d)) / max_edge_m))
    nv = max(1, math.ceil(max(np.linalg.norm(d - a), np.linalg.norm(c - b)) / max_edge_m))
    if nu == 1 and nv == 1:
        return [face]
    u = np.linspace(0.0, 1.0, nu + 1)
    v = np.linspace(0.0, 1.0, nv + 1)
    grid = (a[None, None] * ((1 - u)[:, None, None] * (1 - v)[None, :, None])
            + b[None, None] * (u[:, None, None] * (1 - v)[None, :, None])
            + c[None, None] * (u[:, None, None] * v[None, :, None])
            + d[None, None] * ((1 - u)[:, None, None] * v[None, :, None]))
    return [np.array([grid[i, j], grid[i + 1, j], grid[i + 1, j + 1], grid[i, j + 1]])
            for i in range(nu) for j in range(nv)]


def scene_faces(rec: Recording, at_s: float | None = None
                ) -> list[tuple[np.ndarray, tuple[float, float, float, float]]]:
    """Every face of the scene in the world frame, with its colour, at trial time ``at_s``
    (default: the end of the recording)."""
    scenes = rec.messages(SCENE)
    if not scenes:
        raise PreviewError(f"{rec.path}: no {SCENE} message (no scene to draw)")
    at = at_s if at_s is not None else rec.end_s
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = {WORLD_FRAME: (np.eye(3), np.zeros(3))}
    for t, msg in rec.messages(TF):
        if t > at:
            break
        for tr in msg.get("transforms", []):
            parent = frames.get(tr.get("parent_frame_id", WORLD_FRAME))
            if parent is None:
                continue
            rot, pos = _quat(tr.get("rotation", {})), _vec(tr.get("translation"))
            frames[tr["child_frame_id"]] = (parent[0] @ rot, parent[0] @ pos + parent[1])
    entities: dict[str, Mapping[str, Any]] = {}
    for t, msg in scenes:
        if t <= at or not entities:
            for e in msg.get("entities", []):
                entities[e.get("id", "")] = e
    out: list[tuple[np.ndarray, tuple[float, float, float, float]]] = []
    for e in entities.values():
        frame = frames.get(e.get("frame_id", WORLD_FRAME))
        if frame is None:
            continue
        fr, fp = frame
        for kind in ("cubes", "cylinders", "spheres", "triangles"):
            for prim in e.get(kind, []):
                pr, pp = _pose(prim.get("pose"))
                size = _vec(prim.get("size"))
                if kind == "cubes":
                    faces = _box(size)
                elif kind == "cylinders":
                    faces = _cylinder(size, prim.get("bottom_scale", 0.0),
                                      prim.get("top_scale", 0.0))
                elif kind == "spheres":
                    faces = _sphere(size)
                else:
                    faces = _triangles(prim)
                color = _rgba(prim.get("color"))
                rot, pos = fr @ pr, fr @ pp + fp
                out.extend(((f @ rot.T) + pos, color) for face in faces
                           for f in _subdivide(face, 0.04))
    return out


def render_png(rec: Recording, path: str | Path, *, at_s: float | None = None,
               size_px: tuple[int, int] = (1000, 750), elev_deg: float = 22.0,
               azim_deg: float = 35.0, limits_m: Sequence[tuple[float, float]] = (
                   (-0.15, 0.85), (-0.45, 0.45), (-0.05, 0.65)),
               title: str = "") -> Path:
    """Draw the scene at trial time ``at_s`` as a PNG of ``size_px`` pixels; returns the
    path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    faces = scene_faces(rec, at_s)
    light = np.array([0.4, 0.3, 0.85])
    light /= np.linalg.norm(light)
    polys, colors = [], []
    lo = np.array([lim[0] for lim in limits_m])
    hi = np.array([lim[1] for lim in limits_m])
    for f, (r, g, b, a) in faces:
        if a <= 0.0 or len(f) < 3 or not np.isfinite(f).all():
            continue
        c = f.mean(axis=0)
        if np.any(c < lo) or np.any(c > hi):
            continue
        n = np.cross(f[1] - f[0], f[2] - f[0])
        norm = np.linalg.norm(n)
        shade = 0.55 + 0.45 * abs(float(n @ light)) / norm if norm > 0 else 0.8
        polys.append(f)
        colors.append((min(1.0, r * shade), min(1.0, g * shade), min(1.0, b * shade), a))
    if not polys:
        raise PreviewError(f"{rec.path}: nothing of the scene lies within {list(limits_m)} m "
                           f"({len(faces)} faces in all)")
    with plt.style.context("default"):  # whatever styles the process set elsewhere
        fig = plt.figure(figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100)
        ax = fig.add_subplot(projection="3d")
        ax.add_collection3d(Poly3DCollection(polys, facecolors=colors, edgecolors="none",
                                             linewidths=0.0), autolim=False)
        ax.set_xlim(*limits_m[0])
        ax.set_ylim(*limits_m[1])
        ax.set_zlim(*limits_m[2])
        ax.set_box_aspect([top - bottom for bottom, top in limits_m])
        ax.view_init(elev=elev_deg, azim=azim_deg)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        if title:
            ax.set_title(title)
        fig.tight_layout()
        out = Path(path)
        # matplotlib's 3D projection multiplies 4x4 matrices with NumPy; after other libraries
        # ran in the process, the BLAS kernel can leave a floating-point overflow flag raised
        # for finite inputs, which NumPy reports as a warning. The data here is checked finite.
        with np.errstate(over="ignore"):
            fig.savefig(out)
        plt.close(fig)
    return out
