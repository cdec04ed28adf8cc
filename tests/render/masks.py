"""Pixel classifiers for rendered pictures (uint8 RGB), tuned to the renderer's palette."""

from __future__ import annotations

import numpy as np


def _f(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = img.astype(np.int32)
    return a[..., 0], a[..., 1], a[..., 2]


def pure_red(img: np.ndarray) -> np.ndarray:
    r, g, b = _f(img)
    return (r > 220) & (g < 35) & (b < 35)


def pure_green(img: np.ndarray) -> np.ndarray:
    r, g, b = _f(img)
    return (g > 220) & (r < 35) & (b < 35)


def left_blue(img: np.ndarray) -> np.ndarray:
    """The left limbs' saturated blue (not the pale sky)."""
    r, g, b = _f(img)
    return (b > 60) & (b - r > 0.55 * b) & (b - g > 0.3 * b)


def right_yellow(img: np.ndarray) -> np.ndarray:
    r, g, b = _f(img)
    return (r > 80) & (g > 0.55 * r) & (g < 0.95 * r) & (b < 0.35 * r)


def purple(img: np.ndarray) -> np.ndarray:
    """The test box (rgba 0.6 0.1 0.8)."""
    r, g, b = _f(img)
    return (b > 60) & (r > 0.5 * b) & (g < 0.35 * b)


def teal(img: np.ndarray) -> np.ndarray:
    """The test height field (rgba 0.1 0.7 0.6)."""
    r, g, b = _f(img)
    return (g > 60) & (r < 0.4 * g) & (b > 0.6 * g) & (b < 1.0 * g)


def centroid_x(mask: np.ndarray) -> float:
    ys, xs = np.nonzero(mask)
    return float(xs.mean())
