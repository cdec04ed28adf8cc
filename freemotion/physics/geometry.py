"""Static scene geometry: primitives and height fields, their MJCF, and their exact heights.

Every scene is built from these two things, so one code path writes the MJCF fragments
(:class:`~freemotion.body.mjcf.ModelParts`) and one answers "how high is the ground at (x, y)?"
for height maps and fall detection. World frame (MuJoCo: +Z up), metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from freemotion.body.mjcf import ModelParts

PrimitiveKind = Literal["box", "cylinder", "sphere"]

#: Group of every scene geom (the humanoid's geoms are in group 0), for ray casts that skip the
#: humanoid and for renderers that toggle the scene.
SCENE_GEOM_GROUP = 2
SCENE_PREFIX = "scene_"
_FLOOR_RGBA = (0.55, 0.58, 0.62, 1.0)


@dataclass(frozen=True)
class Primitive:
    """A static box (half sizes ``size`` = (hx, hy, hz)), upright cylinder (``size`` = (r, hz))
    or sphere (``size`` = (r,)) centred at ``pos``, turned by ``yaw`` about +Z."""

    name: str
    kind: PrimitiveKind
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    yaw: float = 0.0
    rgba: tuple[float, float, float, float] = (0.6, 0.5, 0.4, 1.0)

    def geom_xml(self) -> str:
        mj_type = {"box": "box", "cylinder": "cylinder", "sphere": "sphere"}[self.kind]
        q = (np.cos(self.yaw / 2), 0.0, 0.0, np.sin(self.yaw / 2))
        return (f'<geom name="{SCENE_PREFIX}{self.name}" type="{mj_type}" pos="{_fmt(self.pos)}" '
                f'size="{_fmt(self.size)}" quat="{_fmt(q)}" rgba="{_fmt(self.rgba)}" '
                f'group="{SCENE_GEOM_GROUP}"/>')

    @property
    def top(self) -> float:
        """Highest z of the primitive (m)."""
        return float(self.pos[2] + (self.size[0] if self.kind == "sphere" else self.size[-1]))

    def height(self, xy: np.ndarray, z: np.ndarray | None = None) -> np.ndarray:
        """(N,) top-surface height above each (x, y) in ``xy`` (N, 2), ``-inf`` off the shape;
        with ``z`` (N,) also ``-inf`` where that height is under the shape's underside (a hand
        under a table's top is not on it)."""
        d = np.asarray(xy, dtype=float) - np.asarray(self.pos[:2])
        out = np.full(len(d), -np.inf)
        under = np.full(len(d), float(self.pos[2] - self.size[-1]))
        if self.kind == "box":
            c, s = np.cos(self.yaw), np.sin(self.yaw)
            u = d[:, 0] * c + d[:, 1] * s
            v = -d[:, 0] * s + d[:, 1] * c
            inside = (np.abs(u) <= self.size[0]) & (np.abs(v) <= self.size[1])
            out[inside] = self.top
        elif self.kind == "cylinder":
            out[np.hypot(d[:, 0], d[:, 1]) <= self.size[0]] = self.top
        else:
            r2 = self.size[0] ** 2 - (d ** 2).sum(axis=1)
            inside = r2 >= 0
            out[inside] = self.pos[2] + np.sqrt(r2[inside])
            under[inside] = self.pos[2] - np.sqrt(r2[inside])
        if z is not None:
            out[np.asarray(z, dtype=float) < under] = -np.inf
        return out


@dataclass(frozen=True)
class HeightField:
    """A height field over the rectangle ``x0 <= x <= x0 + extent_x``, ``y0 <= y <= …``.

    ``elevation`` (nrow, ncol) are world heights (m) at the grid points: row ``i`` at
    ``y = y0 + i * dy``, column ``j`` at ``x = x0 + j * dx``. Between grid points the ground is
    what MuJoCo collides with: two triangles per cell split along the diagonal from (x_j, y_i) to
    (x_j+1, y_i+1) (checked against ``mj_ray`` to 1e-6 m)."""

    name: str
    x0: float
    y0: float
    extent_x: float
    extent_y: float
    elevation: np.ndarray
    base: float = 1.0  # thickness of the solid below the lowest point (m)
    rgba: tuple[float, float, float, float] = _FLOOR_RGBA

    @property
    def nrow(self) -> int:
        return int(self.elevation.shape[0])

    @property
    def ncol(self) -> int:
        return int(self.elevation.shape[1])

    def mjcf(self) -> ModelParts:
        z = np.asarray(self.elevation, dtype=float)
        lo, hi = float(z.min()), float(z.max())
        span = max(hi - lo, 1e-4)
        norm = (z - lo) / span
        name = f"{SCENE_PREFIX}{self.name}"
        # MuJoCo reads the XML elevation's first row as the +y edge (image order): flip.
        data = " ".join(f"{v:.6f}" for v in norm[::-1].ravel())
        asset = (f'<hfield name="{name}" nrow="{self.nrow}" ncol="{self.ncol}" '
                 f'size="{self.extent_x / 2:.6g} {self.extent_y / 2:.6g} {span:.6g} '
                 f'{self.base:.6g}" elevation="{data}"/>')
        cx, cy = self.x0 + self.extent_x / 2, self.y0 + self.extent_y / 2
        world = (f'<geom name="{name}" type="hfield" hfield="{name}" pos="{cx:.6g} {cy:.6g} '
                 f'{lo:.6g}" rgba="{_fmt(self.rgba)}" group="{SCENE_GEOM_GROUP}"/>')
        return ModelParts(asset_xml=asset, worldbody_xml=world)

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(N,) ground height (piecewise linear on MuJoCo's triangles); points outside the field get
        the nearest edge's height."""
        xy = np.asarray(xy, dtype=float)
        dx = self.extent_x / (self.ncol - 1)
        dy = self.extent_y / (self.nrow - 1)
        fx = np.clip((xy[:, 0] - self.x0) / dx, 0.0, self.ncol - 1.0)
        fy = np.clip((xy[:, 1] - self.y0) / dy, 0.0, self.nrow - 1.0)
        j0 = np.minimum(fx.astype(int), self.ncol - 2)
        i0 = np.minimum(fy.astype(int), self.nrow - 2)
        tx, ty = fx - j0, fy - i0
        z = self.elevation
        z00, z01 = z[i0, j0], z[i0, j0 + 1]
        z10, z11 = z[i0 + 1, j0], z[i0 + 1, j0 + 1]
        return np.where(tx >= ty, z00 + tx * (z01 - z00) + ty * (z11 - z01),
                        z00 + ty * (z10 - z00) + tx * (z11 - z10))


@dataclass(frozen=True)
class SceneGeometry:
    """All static geometry of a scene. ``floor_z`` is the height of an infinite floor plane, or
    None for no floor (stepping stones over a pit); ``kill_z`` is the height below which any body
    means the character has fallen out of the scene."""

    primitives: tuple[Primitive, ...] = ()
    heightfield: HeightField | None = None
    floor_z: float | None = 0.0
    kill_z: float = -1.0
    targets: dict[str, np.ndarray] = field(default_factory=dict)

    def parts(self) -> ModelParts:
        asset = ('<texture name="scene_grid" type="2d" builtin="checker" width="512" height="512" '
                 'rgb1="0.62 0.64 0.68" rgb2="0.50 0.52 0.56"/>'
                 '<material name="scene_grid" texture="scene_grid" texrepeat="1 1" '
                 'texuniform="true" reflectance="0.05"/>')
        world = ('<light name="scene_sun" directional="true" pos="0 0 6" dir="-0.3 -0.2 -1" '
                 'diffuse="0.75 0.75 0.75" specular="0.1 0.1 0.1" castshadow="true"/>')
        if self.floor_z is not None:
            world += (f'<geom name="{SCENE_PREFIX}floor" type="plane" pos="0 0 {self.floor_z:.6g}" '
                      f'size="0 0 0.05" material="scene_grid" group="{SCENE_GEOM_GROUP}"/>')
        parts = ModelParts(asset_xml=asset, worldbody_xml=world)
        if self.heightfield is not None:
            parts = parts + self.heightfield.mjcf()
        return parts + ModelParts(worldbody_xml="".join(p.geom_xml() for p in self.primitives))

    def height(self, xy: np.ndarray, z: np.ndarray | None = None) -> np.ndarray:
        """(N,) highest solid surface below each (x, y) (m): the floor, the height field and the
        tops of all primitives; where there is nothing (a pit), ``kill_z``. With ``z`` (N,), the
        highest surface at or under each point (x, y, z): a primitive the point is under (a
        table top over a hand) does not count."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        out = np.full(len(xy), self.kill_z if self.floor_z is None else self.floor_z)
        if self.heightfield is not None:
            out = np.maximum(out, self.heightfield.height(xy))
        for p in self.primitives:
            out = np.maximum(out, p.height(xy, z))
        return out


def _fmt(v: ArrayLike) -> str:
    return " ".join(f"{float(x):.6g}" for x in np.atleast_1d(v))
