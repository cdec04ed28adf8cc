"""Stepping stones parameterised as in ALLSTEPS (Xie et al. 2020).

Stone ``i + 1`` is placed from stone ``i`` by a distance ``d`` (m, centre to centre, along the
slope), a pitch ``Θ`` (the height change angle: ``Δz = d sin Θ``, horizontal distance
``d cos Θ``) and a yaw ``Φ`` (the change of heading: the walking direction turns by ``Φ``, and
the stone is turned with it). Stone 0 is a start platform centred under the character (at the
origin, facing +X, top at z = 0). Stones are ``stone_size`` boxes (length along the heading ×
width across) on narrower pillars that reach the bottom of a pit; there is no floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from freemotion.physics.geometry import Primitive, SceneGeometry

STONE_THICKNESS = 0.1  # m
PILLAR_HALF = 0.15  # m
PIT_DEPTH = 4.0  # m below the lowest stone top: where the pillars end
KILL_DEPTH = 1.0  # m below the lowest stone top: any body below is out of the scene
STONE_RGBA = (0.55, 0.50, 0.45, 1.0)
PILLAR_RGBA = (0.35, 0.33, 0.32, 1.0)


@dataclass(frozen=True)
class Stone:
    """Top-surface centre (x, y, z) in m and heading (rad) of one stone."""

    centre: np.ndarray
    heading: float


def layout(steps: list[tuple[float, float, float]], *, start_heading: float = 0.0,
           first_offset: float = 0.0) -> list[Stone]:
    """Stones from ``steps`` = [(d, Θ, Φ) …] (m, rad, rad); stone 0 at the origin.

    ``first_offset`` (m) is added to the first step's distance (the start platform is longer
    than a stone, so the first gap is measured from the platform's front edge region)."""
    stones = [Stone(np.zeros(3), start_heading)]
    for k, (d, pitch, yaw) in enumerate(steps):
        prev = stones[-1]
        heading = prev.heading + yaw
        dist = d + (first_offset if k == 0 else 0.0)
        horiz = dist * np.cos(pitch)
        dz = dist * np.sin(pitch)
        step = np.array([horiz * np.cos(heading), horiz * np.sin(heading), dz])
        stones.append(Stone(prev.centre + step, heading))
    return stones


def stones_geometry(stones: list[Stone], *, stone_size: tuple[float, float] = (0.5, 0.75),
                    start_size: tuple[float, float] = (1.2, 1.0)) -> SceneGeometry:
    """Boxes on pillars for ``stones`` (the first uses ``start_size``); no floor."""
    tops = np.array([s.centre[2] for s in stones])
    bottom = float(tops.min()) - PIT_DEPTH
    prims: list[Primitive] = []
    targets: dict[str, np.ndarray] = {}
    for i, s in enumerate(stones):
        length, width = start_size if i == 0 else stone_size
        c = s.centre
        prims.append(Primitive(f"stone{i}", "box", (c[0], c[1], c[2] - STONE_THICKNESS / 2),
                               (length / 2, width / 2, STONE_THICKNESS / 2), s.heading, STONE_RGBA))
        pillar_top = c[2] - STONE_THICKNESS
        half_h = (pillar_top - bottom) / 2
        prims.append(Primitive(f"pillar{i}", "box", (c[0], c[1], bottom + half_h),
                               (PILLAR_HALF, PILLAR_HALF, half_h), s.heading, PILLAR_RGBA))
        targets[f"stone{i}"] = c.copy()
    return SceneGeometry(primitives=tuple(prims), floor_z=None,
                         kill_z=float(tops.min()) - KILL_DEPTH, targets=targets)


def random_steps(rng: np.random.Generator, n: int, d: tuple[float, float],
                 pitch_deg: tuple[float, float], yaw_deg: tuple[float, float]
                 ) -> list[tuple[float, float, float]]:
    """``n`` (d, Θ, Φ) triples drawn uniformly from the ranges (m, degrees → radians)."""
    return [(float(rng.uniform(*d)), float(np.radians(rng.uniform(*pitch_deg))),
             float(np.radians(rng.uniform(*yaw_deg)))) for _ in range(n)]
