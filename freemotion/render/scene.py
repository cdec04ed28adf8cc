"""The look of the pictures: ground grid, sky, lights, render quality, and the axis arrows.

Everything here is an MJCF fragment or a constant; :mod:`freemotion.render.renderer` puts them
together with the humanoid (:func:`freemotion.body.mjcf.humanoid_xml`) and any scene objects.
Colours avoid the humanoid's side colours (blue left, yellow right, grey centre) and the arrows'
pure red and green, so each can be found in a picture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
SKY_TOP_RGB = (0.55, 0.68, 0.85)
SKY_BOTTOM_RGB = (0.93, 0.94, 0.96)

#: Key light (casts the shadows): offset from the pelvis' ground point (metres, MuJoCo frame);
#: the renderer moves it with the humanoid and aims it at the pelvis.
KEY_LIGHT_OFFSET_M = np.array([2.0, 1.2, 4.5])
KEY_LIGHT_CUTOFF_DEG = 40.0

#: Arrow colours: pure, saturated, unlit (emission 1) so they stay pure in the picture.
GREEN_RGBA = (0.0, 1.0, 0.0, 1.0)
RED_RGBA = (1.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class ArrowSpec:
    """The paper's coordinate arrows: green along agent +X (MuJoCo +Y, the initial left), red
    along agent +Z (MuJoCo +X, the initial forward), lying just above the ground.

    ``origin`` (MuJoCo frame, metres) is their common tail: fixed in the world, or, with
    ``follow=True``, an offset from the ground point under the current pelvis. ``length`` and
    ``radius`` are in metres; ``text`` writes "+X"/"+Z" next to the tips."""

    origin: tuple[float, float, float] = (0.45, -0.65, 0.03)
    length: float = 0.6
    radius: float = 0.03
    follow: bool = False
    text: bool = True

    def segments(self, pelvis: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, tuple, str]]:
        """``(tail, tip, rgba, text)`` for each arrow, MuJoCo frame."""
        tail = np.asarray(self.origin, dtype=float).copy()
        if self.follow:
            tail[:2] += np.asarray(pelvis, dtype=float)[:2]
        return [(tail, tail + self.length * GREEN_ARROW_MJ, GREEN_RGBA, "+X"),
                (tail, tail + self.length * RED_ARROW_MJ, RED_RGBA, "+Z")]


def _f(v) -> str:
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
        f'<light name="fm_key" pos="{_f(KEY_LIGHT_OFFSET_M)}" dir="0 0 -1" castshadow="true" '
        f'cutoff="{KEY_LIGHT_CUTOFF_DEG}" exponent="1" diffuse="0.75 0.75 0.75" '
        'specular="0.15 0.15 0.15"/>'
        '<light name="fm_fill" pos="-3 -2 4" dir="0.6 0.4 -0.7" directional="true" '
        'castshadow="false" diffuse="0.3 0.3 0.3" specular="0 0 0"/>'
    )
    if ground:
        n = GRID_TEXELS_PER_CELL
        asset += (
            f'<texture name="fm_grid" type="2d" builtin="checker" rgb1="{_f(GROUND_RGB[0])}" '
            f'rgb2="{_f(GROUND_RGB[1])}" mark="edge" markrgb="{_f(GRID_LINE_RGB)}" '
            f'width="{2 * n}" height="{2 * n}"/>'
            f'<material name="fm_grid" texture="fm_grid" texuniform="true" '
            f'texrepeat="{1.0 / (2 * GRID_CELL_M):.6g} {1.0 / (2 * GRID_CELL_M):.6g}" '
            'reflectance="0" specular="0.05"/>'
        )
        world = (f'<geom name="fm_ground" type="plane" size="{GROUND_HALF_M} {GROUND_HALF_M} 0.1" '
                 'material="fm_grid" contype="0" conaffinity="0" group="0"/>') + world
    extra = (
        "<visual>"
        f'<global offwidth="{width}" offheight="{height}" fovy="{fovy_deg:.6g}"/>'
        f'<quality shadowsize="{shadow_size}" offsamples="{offsamples}"/>'
        '<headlight ambient="0.35 0.35 0.35" diffuse="0.25 0.25 0.25" specular="0 0 0"/>'
        '<map znear="0.01" zfar="60" shadowclip="1"/>'
        '<rgba haze="0.93 0.94 0.96 1"/>'
        "</visual>"
    )
    return ModelParts(asset_xml=asset, worldbody_xml=world, extra_xml=extra)
