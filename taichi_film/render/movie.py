"""MP4 movies, streamed frame by frame (never all frames in memory).

H.264 in yuv420p through imageio-ffmpeg, which plays everywhere; frames must have
even sizes (``macro_block_size=2`` keeps ffmpeg from resizing them).
"""
from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np

__all__ = ["MovieWriter"]


class MovieWriter:
    """``with MovieWriter(path, fps) as movie: movie.append(rgb)``."""

    def __init__(self, path: Path, fps: float = 12.0):
        if not fps > 0:
            raise ValueError(f"fps={fps!r} is out of range: fps > 0")
        self.path = Path(path)
        self.fps = float(fps)
        self.frames = 0
        self._writer = None
        self._shape = None

    def append(self, rgb: np.ndarray) -> None:
        rgb = np.ascontiguousarray(rgb[..., :3], dtype=np.uint8)
        if rgb.shape[0] % 2 or rgb.shape[1] % 2:
            raise ValueError(f"frame of shape {rgb.shape[:2]} must have even sizes for yuv420p")
        if self._writer is None:
            self._shape = rgb.shape
            self._writer = imageio.get_writer(self.path, format="FFMPEG", mode="I", fps=self.fps,
                                              codec="libx264", pixelformat="yuv420p",
                                              macro_block_size=2, quality=8)
        elif rgb.shape != self._shape:
            raise ValueError(f"frame of shape {rgb.shape} differs from the movie's {self._shape}")
        self._writer.append_data(rgb)
        self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
