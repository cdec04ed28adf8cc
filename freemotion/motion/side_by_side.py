"""Side-by-side video of a reference clip (left) and its simulated tracking (right).

Each frame is two passes of one :class:`freemotion.render.Renderer` (built with the scene's
:class:`~freemotion.body.mjcf.ModelParts`, so terrain and objects appear): the reference pose and
the simulated pose, each seen by the same :class:`~freemotion.render.CameraState` following its
own pelvis, concatenated horizontally, written by :func:`freemotion.motion.video.write_frames`
(MP4, or a GIF when ffmpeg is missing or the path ends in ``.gif``). A tracked clip that ended
early (a fall) holds its last frame. ``freemotion track --video`` writes it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from freemotion.body.mjcf import ModelParts
from freemotion.motion.clip import Clip
from freemotion.motion.video import VideoError, write_frames

if TYPE_CHECKING:
    from freemotion.render import CameraState

#: Default size of each half of the picture (pixels).
DEFAULT_SIDE_PX = 384
#: Gap between the two halves (pixels, white).
GAP_PX = 4


def side_by_side_frames(reference: Clip, tracked: Clip, *, parts: ModelParts | None = None,
                        width: int = DEFAULT_SIDE_PX, height: int = DEFAULT_SIDE_PX,
                        camera: CameraState | None = None,
                        max_frames: int | None = None) -> Iterator[np.ndarray]:
    """(height, 2 * width + GAP_PX, 3) uint8 frames: reference left, tracked right (see the
    module docstring). ``parts``: the scene's ModelParts (None: the renderer's own ground)."""
    from freemotion.render import CameraState, Renderer

    if abs(reference.fps - tracked.fps) > 1e-6:
        raise VideoError(f"frame rates differ: reference {reference.fps} fps, tracked "
                         f"{tracked.fps} fps")
    if tracked.num_frames < 1:
        raise VideoError("the tracked clip has no frames")
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 2:
            raise VideoError(f"{name} must be an integer number of pixels >= 2, got {v!r}")
    n = reference.num_frames if max_frames is None else max(1, min(max_frames,
                                                                   reference.num_frames))
    cam = camera or CameraState()
    gap = np.full((height, GAP_PX, 3), 255, dtype=np.uint8)
    with Renderer(width, height, parts=parts, ground=parts is None, arrows=None) as r:
        for i in range(n):
            left = r.render(reference.pose(i), cam)
            right = r.render(tracked.pose(min(i, tracked.num_frames - 1)), cam)
            yield np.concatenate([left, gap, right], axis=1)


def export_side_by_side(reference: Clip, tracked: Clip, path: str | Path, *,
                        parts: ModelParts | None = None, width: int = DEFAULT_SIDE_PX,
                        height: int = DEFAULT_SIDE_PX, camera: CameraState | None = None,
                        max_frames: int | None = None,
                        on_frame: Callable[[], None] | None = None) -> Path:
    """Render and write the side-by-side video of ``reference`` and ``tracked``; ``on_frame``
    is called after each frame (progress bars). Returns the path written (``.gif`` on fallback)."""
    frames = side_by_side_frames(reference, tracked, parts=parts, width=width, height=height,
                                 camera=camera, max_frames=max_frames)

    def counted() -> Iterator[np.ndarray]:
        for f in frames:
            yield f
            if on_frame is not None:
                on_frame()

    return write_frames(counted(), path, float(reference.fps))
