"""Height-field terrains: random rough ground, slopes and steps (elevation grids, metres).

The character starts at the origin facing +X; every terrain is flat for ``flat_start`` metres
around the start and its features begin at ``x = flat_start`` and run along +X.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter

from freemotion.physics.geometry import HeightField, SceneGeometry


@dataclass(frozen=True)
class TerrainGrid:
    """Where the grid lies: x from ``x0`` over ``length``, y centred over ``width``, spacing
    ``resolution`` (m)."""

    x0: float = -4.0
    length: float = 20.0
    width: float = 10.0
    resolution: float = 0.1

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        nx = int(round(self.length / self.resolution)) + 1
        ny = int(round(self.width / self.resolution)) + 1
        return (self.x0 + np.arange(nx) * self.resolution,
                -self.width / 2 + np.arange(ny) * self.resolution)


def rough(grid: TerrainGrid, *, amplitude: float, seed: int, wavelength: float = 0.5,
          flat_start: float = 1.0) -> np.ndarray:
    """Random rough ground: smoothed Gaussian noise scaled so its peak-to-peak height is
    ``2 * amplitude`` (m); features have about ``wavelength`` metres; flat and at z = 0 for
    ``|x| < flat_start``, blending in over half a metre."""
    xs, ys = grid.axes()
    rng = np.random.default_rng(seed)
    noise = gaussian_filter(rng.standard_normal((len(ys), len(xs))),
                            sigma=max(wavelength / grid.resolution / 4.0, 0.5))
    noise -= noise.mean()
    noise *= amplitude / max(np.abs(noise).max(), 1e-9)
    ramp = np.clip((np.abs(xs) - flat_start) / 0.5, 0.0, 1.0)
    return noise * ramp[None, :]


def slope(grid: TerrainGrid, *, angle_deg: float, flat_start: float = 1.0,
          run: float = 6.0) -> np.ndarray:
    """An incline rising (negative angle: falling) at ``angle_deg`` along +X from ``x=flat_start``
    over ``run`` metres, then a plateau."""
    xs, ys = grid.axes()
    z = np.tan(np.radians(angle_deg)) * np.clip(xs - flat_start, 0.0, run)
    return np.broadcast_to(z[None, :], (len(ys), len(xs))).copy()


def steps(grid: TerrainGrid, *, height: float, width: float, count: int = 6,
          flat_start: float = 1.0) -> np.ndarray:
    """A staircase along +X: ``count`` steps of rise ``height`` (m; negative goes down) and tread
    ``width`` (m), the first riser at ``x = flat_start``, then a landing."""
    xs, ys = grid.axes()
    n = np.clip(np.floor((xs - flat_start) / width) + 1, 0, count)
    z = height * n
    return np.broadcast_to(z[None, :], (len(ys), len(xs))).copy()


def terrain_geometry(kind: str, grid: TerrainGrid, **params: float) -> SceneGeometry:
    """Scene geometry of a terrain ``kind`` (``rough``, ``slope``, ``steps``) with its params."""
    makers: dict[str, Callable[..., np.ndarray]] = {"rough": rough, "slope": slope, "steps": steps}
    if kind not in makers:
        raise KeyError(kind)
    z = makers[kind](grid, **params)
    xs, ys = grid.axes()
    field = HeightField("terrain", x0=float(xs[0]), y0=float(ys[0]),
                        extent_x=float(xs[-1] - xs[0]), extent_y=float(ys[-1] - ys[0]),
                        elevation=z)
    return SceneGeometry(heightfield=field, floor_z=None, kill_z=float(z.min()) - 1.0)
