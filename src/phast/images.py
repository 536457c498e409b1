"""Writing images: rendered frames and figures' pictures as PNG files (Pillow)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
from PIL import Image


def write_png(rgb: np.ndarray, path: str | Path) -> Path:
    """Write an ``(H, W, 3)`` uint8 array as an 8-bit RGB PNG; makes the directory."""
    arr = np.ascontiguousarray(rgb, dtype=np.uint8)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) array, got shape {arr.shape}")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(arr, "RGB").save(out, format="PNG")
    return out


def write_frames(frames: Iterable[np.ndarray], directory: str | Path,
                 stem: str = "frame") -> list[Path]:
    """Write frames as ``stem_000.png``, ``stem_001.png``, … in ``directory``."""
    return [write_png(f, Path(directory) / f"{stem}_{i:03d}.png") for i, f in enumerate(frames)]
