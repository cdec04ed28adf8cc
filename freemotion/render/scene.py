"""The look of the pictures: ground grid, sky, lights, render quality, and the axis arrows.

Everything here is an MJCF fragment or a constant; :mod:`freemotion.render.renderer` puts them
together with the humanoid (:func:`freemotion.body.mjcf.humanoid_xml`) and any scene objects.
Colours avoid the humanoid's side colours (blue left, yellow right, grey centre) and the arrows'
pure red and green, so each can be found in a picture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from freemotion.body.frames import GREEN_ARROW_MJ, RED_ARROW_MJ
from freemotion.body.mjcf import ModelParts

#: Grid cell edge on the ground (metres): one checker square, outlined by a darker line.
GRID_CELL_M = 0.5
GROUND_RGB = ((0.80, 0.80, 0.78), (0.72, 0.72, 0.70))  # the two checker greys
GRID_LINE_RGB = (0.30, 0.30, 0.32)
#: Texels per grid cell; the outline is one texel wide, so this sets the line width.
GRID_TEXELS_PER_CELL = 64
#: Half extent (metres) of the ground plane (a finite plane keeps shadows crisp).
GROUND_HALF_M = 30.0
#: Names of the ground's geom and of its matte grid material (texture of the same name).
GROUND_GEOM = "fm_ground"
GROUND_MATERIAL = "fm_grid"
#: The lights of the look; the renderer switches off any other light (see Renderer).
LOOK_LIGHTS = ("fm_key", "fm_fill")
SKY_TOP_RGB = (0.55, 0.68, 0.85)
SKY_BOTTOM_RGB = (0.93, 0.94, 0.96)

#: Key light (directional, casts the shadows): its position relative to the pelvis' ground point
#: (metres, MuJoCo frame); it shines from there toward the pelvis. The renderer moves it with the
#: humanoid so the shadow map (which covers SHADOW_EXTENT_M around it) always holds the body.
KEY_LIGHT_OFFSET_M = np.array([2.0, 1.2, 4.5])
#: Model extent (metres) written into <statistic>: sets the directional shadow map's coverage
#: (times <map shadowclip>) and the clip planes (times znear/zfar).
SHADOW_EXTENT_M = 5.0
#: Facets of the capsules, spheres and ellipsoids (MuJoCo's <quality numslices numstacks>,
#: defaults 28 and 16). At the pictures' sizes a limb is some 25 px wide and the coarser
#: mesh changes the picture by 0.15 of 255 on average (no edge is visible), while the
#: software rasteriser draws every facet twice (shadow map and picture): 34 -> 26 ms per 512²
#: picture with shadows on the 2-core CPU machine (bench/results/2026-12-24-agents.md).
MESH_SLICES, MESH_STACKS = 16, 8

#: Arrow colours: pure, saturated, unlit (emission 1) so they stay pure in the picture.
GREEN_RGBA = (0.0, 1.0, 0.0, 1.0)
RED_RGBA = (1.0, 0.0, 0.0, 1.0)


ArrowAnchor = Literal["view", "pelvis", "world"]


@dataclass(frozen=True)
class ArrowSpec:
    """The paper's coordinate arrows: green along agent +X (MuJoCo +Y, the initial left), red
    along agent +Z (MuJoCo +X, the initial forward), lying just above the ground. They show
    *directions*; where their common tail sits is chosen by ``anchor``:

    * ``"view"`` (default): on the ground beside the humanoid's feet, ``view_offset`` =
      (metres toward the camera, metres to the picture's left) from the ground point under the
      pelvis, so both arrows stay in the picture whatever the camera azimuth and wherever the
      humanoid walks;
    * ``"pelvis"``: ``origin`` (x, y) added to the ground point under the pelvis;
    * ``"world"``: fixed at ``origin`` (x, y) near the humanoid's start.

    ``height`` (m) is the tail's z; ``length``/``radius`` in metres; ``text`` writes "+X"/"+Z"
    next to the tips."""

    anchor: ArrowAnchor = "view"
    view_offset: tuple[float, float] = (0.0, 0.7)
    origin: tuple[float, float] = (0.45, -0.65)
    height: float = 0.03
    length: float = 0.5
    radius: float = 0.028
    text: bool = True

    def __post_init__(self) -> None:
        if self.anchor not in ("view", "pelvis", "world"):
            raise ValueError(f"arrow anchor must be 'view', 'pelvis' or 'world', "
                             f"got {self.anchor!r}")
        if not (self.length > 0 and self.radius > 0):
            raise ValueError(f"arrow length and radius must be > 0 m, got {self.length}, "
                             f"{self.radius}")

    def tail(self, pelvis: np.ndarray, azimuth_deg: float) -> np.ndarray:
        """The arrows' common tail (3,), MuJoCo frame, for a pelvis at ``pelvis`` and a camera
        at ``azimuth_deg`` (see :class:`~freemotion.render.camera.CameraState`)."""
        pelvis = np.asarray(pelvis, dtype=float)
        if self.anchor == "world":
            xy = np.asarray(self.origin, dtype=float)
        elif self.anchor == "pelvis":
            xy = pelvis[:2] + np.asarray(self.origin, dtype=float)
        else:
            a = math.radians(azimuth_deg)
            toward = np.array([math.cos(a), math.sin(a)])  # pelvis -> camera
            left = np.array([math.sin(a), -math.cos(a)])  # the picture's left, on the ground
            xy = pelvis[:2] + self.view_offset[0] * toward + self.view_offset[1] * left
        return np.array([xy[0], xy[1], self.height])

    def segments(self, pelvis: np.ndarray,
                 azimuth_deg: float) -> list[tuple[np.ndarray, np.ndarray, tuple, str]]:
        """``(tail, tip, rgba, text)`` for each arrow, MuJoCo frame."""
        tail = self.tail(pelvis, azimuth_deg)
        return [(tail, tail + self.length * GREEN_ARROW_MJ, GREEN_RGBA, "+X"),
                (tail, tail + self.length * RED_ARROW_MJ, RED_RGBA, "+Z")]


def _f(v: ArrayLike) -> str:
    return " ".join(f"{float(x):.6g}" for x in np.atleast_1d(v))


def look_parts(width: int, height: int, *, shadow_size: int, offsamples: int,
               fovy_deg: float, ground: bool = True) -> ModelParts:
    """Sky, ground grid, lights and ``<visual>`` settings for an offscreen buffer of
    ``width`` x ``height`` pixels, a ``shadow_size`` shadow map and ``offsamples`` MSAA samples."""
    asset = (
        f'<texture name="fm_sky" type="skybox" builtin="gradient" rgb1="{_f(SKY_TOP_RGB)}" '
        f'rgb2="{_f(SKY_BOTTOM_RGB)}" width="64" height="64"/>'
    )
    world = (
        f'<light name="{LOOK_LIGHTS[0]}" type="directional" pos="{_f(KEY_LIGHT_OFFSET_M)}" '
        f'dir="{_f(-KEY_LIGHT_OFFSET_M / np.linalg.norm(KEY_LIGHT_OFFSET_M))}" castshadow="true" '
        'diffuse="0.7 0.7 0.7" specular="0.15 0.15 0.15"/>'
        f'<light name="{LOOK_LIGHTS[1]}" type="directional" pos="-3 -2 4" dir="0.6 0.4 -0.7" '
        'castshadow="false" diffuse="0.25 0.25 0.25" specular="0 0 0"/>'
    )
    # The grid material is always there: the renderer also puts it on the floor planes a
    # scene brings (see Renderer), so every picture has the same floor.
    n = GRID_TEXELS_PER_CELL
    asset += (
        f'<texture name="{GROUND_MATERIAL}" type="2d" builtin="checker" '
        f'rgb1="{_f(GROUND_RGB[0])}" rgb2="{_f(GROUND_RGB[1])}" mark="edge" '
        f'markrgb="{_f(GRID_LINE_RGB)}" width="{2 * n}" height="{2 * n}"/>'
        f'<material name="{GROUND_MATERIAL}" texture="{GROUND_MATERIAL}" texuniform="true" '
        f'texrepeat="{1.0 / (2 * GRID_CELL_M):.6g} {1.0 / (2 * GRID_CELL_M):.6g}" '
        'reflectance="0" specular="0" shininess="0"/>'
    )
    if ground:
        world = (f'<geom name="{GROUND_GEOM}" type="plane" '
                 f'size="{GROUND_HALF_M} {GROUND_HALF_M} 0.1" material="{GROUND_MATERIAL}" '
                 'contype="0" conaffinity="0" group="0"/>') + world
    extra = (
        "<visual>"
        f'<global offwidth="{width}" offheight="{height}" fovy="{fovy_deg:.6g}"/>'
        f'<quality shadowsize="{shadow_size}" offsamples="{offsamples}" '
        f'numslices="{MESH_SLICES}" numstacks="{MESH_STACKS}"/>'
        '<headlight ambient="0.35 0.35 0.35" diffuse="0.25 0.25 0.25" specular="0 0 0"/>'
        '<map znear="0.01" zfar="15" shadowclip="1"/>'
        '<rgba haze="0.93 0.94 0.96 1"/>'
        "</visual>"
        f'<statistic extent="{SHADOW_EXTENT_M}" center="0 0 0.9"/>'
    )
    return ModelParts(asset_xml=asset, worldbody_xml=world, extra_xml=extra)
