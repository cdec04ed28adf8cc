"""2-D text drawn over a rendered picture (joint names, arrow names), with Pillow.

Text is outlined (a dark stroke around light letters) so it reads on the sky, the ground and
the humanoid alike. A label goes right of its point, or left/above/below it where that overlaps
less.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

#: Label text height as a fraction of the image height (clamped to MIN/MAX pixels).
FONT_FRACTION = 1.0 / 38.0
FONT_MIN_PX, FONT_MAX_PX = 9, 40
#: Fonts tried in order before Pillow's built-in one.
FONT_FILES = ("DejaVuSans-Bold.ttf", "DejaVuSans.ttf")
MARKER_RADIUS_FRACTION = 0.35  # joint marker radius, as a fraction of the font size


@dataclass(frozen=True)
class Label:
    """One text item: ``text`` placed next to pixel ``(u, v)`` (origin top-left, v down) in
    ``rgb`` (0..255) outlined by ``stroke_rgb``; ``marker`` draws a dot at the point."""

    text: str
    u: float
    v: float
    rgb: tuple[int, int, int] = (255, 255, 255)
    stroke_rgb: tuple[int, int, int] = (0, 0, 0)
    marker: bool = False


def font_px(height: int) -> int:
    """Font size (pixels) for a picture ``height`` pixels tall."""
    return int(np.clip(round(height * FONT_FRACTION), FONT_MIN_PX, FONT_MAX_PX))


@lru_cache(maxsize=16)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    for name in FONT_FILES:
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default(size=size)


def _overlaps(a: tuple, b: tuple) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


_NEAR_CANDIDATES = 6  # the first six places touch the point; the rest are a line away


def _area(a: tuple, b: tuple) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return max(w, 0.0) * max(h, 0.0)


def _place(draw: ImageDraw.ImageDraw, font: ImageFont.FreeTypeFont | ImageFont.ImageFont,
           stroke: int, lab: Label, r: float, size: int,
           placed: list[tuple]) -> tuple[tuple, tuple[float, float], bool]:
    """The text box and anchor for ``lab``: right of the point, else left, above or below it,
    whichever overlaps the labels already placed the least (text never drifts away). The flag
    says the text sits a line away from its point (it then gets a leader line)."""
    w_box = draw.textbbox((0, 0), lab.text, font=font, stroke_width=stroke)
    tw, th = w_box[2] - w_box[0], w_box[3] - w_box[1]
    gap = r + 2
    candidates = [
        (lab.u + gap, lab.v - th / 2),           # right
        (lab.u - gap - tw, lab.v - th / 2),      # left
        (lab.u + gap, lab.v - gap - th),         # above right
        (lab.u + gap, lab.v + gap),              # below right
        (lab.u - gap - tw, lab.v - gap - th),    # above left
        (lab.u - gap - tw, lab.v + gap),         # below left
        (lab.u + gap, lab.v - gap - 2 * th),     # further above/below, right and left
        (lab.u + gap, lab.v + gap + th),
        (lab.u - gap - tw, lab.v - gap - 2 * th),
        (lab.u - gap - tw, lab.v + gap + th),
    ]
    best: tuple[float, tuple, tuple[float, float], bool] | None = None
    for k, (x, y) in enumerate(candidates):
        box = (x + w_box[0], y + w_box[1], x + w_box[2], y + w_box[3])
        cost = sum(_area(box, p) for p in placed)
        if best is None or cost < best[0]:
            best = (cost, box, (x, y), k >= _NEAR_CANDIDATES)
        if cost == 0.0:
            break
    assert best is not None
    return best[1], best[2], best[3]


def draw_labels(image: np.ndarray, labels: list[Label]) -> np.ndarray:
    """A copy of ``image`` (H, W, 3) uint8 with ``labels`` drawn; labels whose point lies off
    the picture are skipped."""
    h, w = image.shape[:2]
    size = font_px(h)
    font = _font(size)
    stroke = max(1, size // 8)
    pil = Image.fromarray(image)
    draw = ImageDraw.Draw(pil)
    placed: list[tuple] = []
    r = max(2.0, size * MARKER_RADIUS_FRACTION)
    for lab in labels:
        if not (np.isfinite(lab.u) and np.isfinite(lab.v) and 0 <= lab.u < w and 0 <= lab.v < h):
            continue
        if lab.marker:
            draw.ellipse((lab.u - r, lab.v - r, lab.u + r, lab.v + r), fill=lab.rgb,
                         outline=lab.stroke_rgb, width=max(1, stroke // 2 + 1))
        box, at, far = _place(draw, font, stroke, lab, r, size, placed)
        placed.append(box)
        if far:
            x = box[0] if box[0] > lab.u else box[2]
            y = box[3] if box[3] < lab.v else box[1]
            draw.line((lab.u, lab.v, x, y), fill=lab.stroke_rgb, width=max(1, stroke))
        draw.text(at, lab.text, font=font, fill=lab.rgb, stroke_width=stroke,
                  stroke_fill=lab.stroke_rgb)
    return np.asarray(pil)
