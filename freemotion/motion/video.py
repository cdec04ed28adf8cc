"""Clip -> preview video (MP4 through imageio-ffmpeg, GIF through Pillow).

Frames are rendered by :class:`freemotion.render.Renderer`, whose orbit camera follows the
pelvis. MP4 is H.264 (``libx264``) in ``yuv420p`` (what browsers and players expect), so the
picture is padded to even width and height. When the ffmpeg binary is missing, or the path ends
in ``.gif``, a GIF is written instead (next to the requested path, with a ``.gif`` suffix).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from freemotion.motion.clip import Clip, ClipError
from freemotion.motion.interpolate import resample

DEFAULT_SIZE_PX = 512


class VideoError(ClipError):
    """A video that cannot be written or made (bad size, bad or differing frame rates, no frames);
    also the error of :mod:`freemotion.motion.side_by_side`."""


def ffmpeg_available() -> bool:
    try:
        import imageio_ffmpeg

        return Path(imageio_ffmpeg.get_ffmpeg_exe()).exists()
    except Exception:  # noqa: BLE001 - any failure means "no ffmpeg"
        return False


def _even(img: np.ndarray) -> np.ndarray:
    h, w = img.shape[:2]
    ph, pw = h % 2, w % 2
    if ph or pw:
        img = np.pad(img, ((0, ph), (0, pw), (0, 0)), mode="edge")
    return img


def _write_mp4(frames: Iterator[np.ndarray], path: Path, fps: float) -> None:
    import imageio.v2 as imageio

    # Not ``with get_writer(...) as w``: imageio's stubs type ``__enter__`` as the base class.
    writer = imageio.get_writer(str(path), format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                pixelformat="yuv420p", macro_block_size=1,
                                ffmpeg_log_level="error")
    with writer:
        for img in frames:
            writer.append_data(_even(img))


def _write_gif(frames: Iterator[np.ndarray], path: Path, fps: float) -> None:
    from PIL import Image

    images = [Image.fromarray(img) for img in frames]
    if not images:
        raise VideoError("no frames to write")
    images[0].save(path, save_all=True, append_images=images[1:], loop=0,
                   duration=max(1, round(1000.0 / fps)), optimize=False)


def write_frames(frames: Iterable[np.ndarray], path: str | Path, fps: float) -> Path:
    """Write (H, W, 3) uint8 ``frames`` to ``path`` as MP4, or as GIF when the path ends in
    ``.gif`` or ffmpeg is missing (then with a ``.gif`` suffix); returns the path written."""
    path = Path(path)
    gif = path.suffix.lower() == ".gif" or not ffmpeg_available()
    if gif and path.suffix.lower() != ".gif":
        path = path.with_suffix(".gif")
    path.parent.mkdir(parents=True, exist_ok=True)
    (_write_gif if gif else _write_mp4)(iter(frames), path, float(fps))
    return path


def _default_renderer(width: int, height: int) -> Any:
    from freemotion.render import Renderer

    return Renderer(width=width, height=height)


def export_video(clip: Clip, path: str | Path, *, fps: float | None = None,
                 width: int = DEFAULT_SIZE_PX, height: int = DEFAULT_SIZE_PX,
                 camera: Any = None, max_frames: int | None = None,
                 renderer: Callable[[int, int], Any] | None = None,
                 progress: bool = True) -> Path:
    """Render ``clip`` and write an MP4 (or a GIF; see the module docstring).

    ``fps``: video frame rate (default: the clip's; other rates resample the clip). ``camera``:
    a ``freemotion.render.CameraState`` (default: the renderer's). ``max_frames``: render only
    the first frames (previews, tests). ``renderer``: factory ``(width, height) -> Renderer``
    (default ``freemotion.render.Renderer``). Returns the path written."""
    path = Path(path)
    for name, v in (("width", width), ("height", height)):
        if not isinstance(v, (int, np.integer)) or v < 2:
            raise VideoError(f"{name} must be an integer number of pixels >= 2, got {v!r}")
    if fps is not None and not (np.isfinite(fps) and fps > 0):
        raise VideoError(f"fps must be a positive number, got {fps!r}")
    c = clip if fps is None else resample(clip, float(fps))
    n = c.num_frames if max_frames is None else max(1, min(int(max_frames), c.num_frames))
    r = (renderer or _default_renderer)(int(width), int(height))

    def frames() -> Iterator[np.ndarray]:
        poses = (c.pose(i) for i in range(n))
        if progress:
            from rich.progress import Progress

            with Progress(transient=True) as bar:
                task = bar.add_task(f"rendering {path.name}", total=n)
                for img in r.render_poses(poses, camera=camera):
                    bar.advance(task)
                    yield np.asarray(img, dtype=np.uint8)
        else:
            for img in r.render_poses(poses, camera=camera):
                yield np.asarray(img, dtype=np.uint8)

    try:
        return write_frames(frames(), path, float(c.fps))
    finally:
        close = getattr(r, "close", None)
        if close is not None:
            close()
