"""Heading-aligned height maps around the pelvis.

A :class:`HeightMap` is a ``rows × cols`` grid of points ``spacing`` metres apart, centred on the
pelvis' ground projection and turned with the pelvis' heading (grid x along the heading, grid y to
its left). Each value is the terrain height under the point **minus the pelvis height** (so flat
ground reads about −0.94 m while standing), flattened row-major (rows along +x of the heading
frame, from back to front; columns from right to left).

Heights come from the scene's analytic geometry (:meth:`SceneGeometry.height`: bilinear lookup on
the height field, exact tops of boxes, cylinders, spheres), which is vectorised numpy and needs no
MuJoCo call. :func:`ray_heights` gives the same values by ``mujoco.mj_multiRay`` against whatever
geoms a model has (scene geom group only), for arbitrary geometry and for cross-checking.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np

from freemotion.physics.geometry import SCENE_GEOM_GROUP

if TYPE_CHECKING:
    from freemotion.physics.sim import BodyState


class HeightSource(Protocol):
    """Anything with a ground height (a :class:`~freemotion.physics.scene.Scene`, its geometry)."""

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(N,) ground height (m) under each world (x, y) of the (N, 2) ``xy``."""
        ...


@dataclass(frozen=True)
class HeightMap:
    """Grid layout: ``rows`` × ``cols`` points ``spacing`` metres apart
    (default 11 × 11 at 0.1 m)."""

    rows: int = 11
    cols: int = 11
    spacing: float = 0.1

    @property
    def size(self) -> int:
        return self.rows * self.cols

    def local_grid(self) -> np.ndarray:
        """(rows*cols, 2) grid points in the heading frame (m), centred on the origin."""
        gx = (np.arange(self.rows) - (self.rows - 1) / 2) * self.spacing
        gy = (np.arange(self.cols) - (self.cols - 1) / 2) * self.spacing
        xx, yy = np.meshgrid(gx, gy, indexing="ij")
        return np.stack([xx.ravel(), yy.ravel()], axis=1)

    def world_points(self, pelvis_pos: np.ndarray, heading: float) -> np.ndarray:
        """(rows*cols, 2) world (x, y) of the grid points for a pelvis position and heading
        (rad)."""
        c, s = np.cos(heading), np.sin(heading)
        g = self.local_grid()
        return np.stack([pelvis_pos[0] + c * g[:, 0] - s * g[:, 1],
                         pelvis_pos[1] + s * g[:, 0] + c * g[:, 1]], axis=1)

    def sample(self, scene: HeightSource, pelvis_pos: np.ndarray, heading: float) -> np.ndarray:
        """(rows*cols,) terrain heights relative to the pelvis height (m) for ``scene`` (a
        :class:`~freemotion.physics.scene.Scene` or anything with ``height(xy)``)."""
        pelvis_pos = np.asarray(pelvis_pos, dtype=float)
        return scene.height(self.world_points(pelvis_pos, heading)) - pelvis_pos[2]

    def sample_state(self, scene: HeightSource, state: BodyState) -> np.ndarray:
        """:meth:`sample` at a world :class:`~freemotion.physics.sim.BodyState`'s pelvis."""
        return self.sample(scene, state.pos[0], heading_of_quat(state.quat[0]))


def heading_of_quat(quat: np.ndarray) -> float:
    """Yaw (rad) of the body's x axis projected on the ground, for a (w, x, y, z) quaternion."""
    w, x, y, z = np.asarray(quat, dtype=float)
    fx = 1 - 2 * (y * y + z * z)
    fy = 2 * (x * y + w * z)
    return float(np.arctan2(fy, fx))


def ray_heights(model: mujoco.MjModel, data: mujoco.MjData, xy: np.ndarray,
                z_from: float = 10.0) -> np.ndarray:
    """(N,) height of the first scene geom hit by a vertical ray cast down from ``z_from`` at each
    (x, y) (``mj_ray`` restricted to the scene geom group, so the humanoid is never hit); NaN where
    nothing is hit. ``data`` must have had ``mj_forward`` (geom poses). ``mj_multiRay`` casts
    many directions from one point, which does not fit a grid
    of vertical rays, so this loops over ``mj_ray``: slower than :meth:`HeightMap.sample`, meant
    for arbitrary geometry and for checking it."""
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    groups = np.zeros(6, dtype=np.uint8)
    groups[SCENE_GEOM_GROUP] = 1
    down = np.array([0.0, 0.0, -1.0])
    start = np.array([0.0, 0.0, z_from])
    hit = np.zeros(1, dtype=np.int32)
    out = np.full(len(xy), np.nan)
    for i, (x, y) in enumerate(xy):
        start[0], start[1] = x, y
        d = mujoco.mj_ray(model, data, start, down, groups, 1, -1, hit)
        if hit[0] >= 0:
            out[i] = z_from - d
    return out
