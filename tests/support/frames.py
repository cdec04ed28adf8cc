"""Read the frames of an exported video (MP4 or GIF) and find the humanoid in them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.render import masks


def read_frames(path: str | Path) -> np.ndarray:
    """(N, H, W, 3) uint8 frames of an MP4 (imageio's ffmpeg reader) or a GIF (Pillow)."""
    import imageio.v3 as iio

    path = Path(path)
    frames = iio.imread(path, index=None)
    if frames.ndim == 3:  # a single picture
        frames = frames[None]
    return np.ascontiguousarray(frames[..., :3])


def figure_pixels(frames: np.ndarray) -> np.ndarray:
    """(N,) per frame the smaller of the humanoid's left-blue and right-yellow pixel counts:
    both sides of the figure are in the picture when it is well above zero."""
    return np.array([min(int(masks.left_blue(f).sum()), int(masks.right_yellow(f).sum()))
                     for f in frames])
