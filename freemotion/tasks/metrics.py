"""The tasks' own metrics (pure functions on clips and scenes; MuJoCo world frame, metres).

* Human-scene interaction (paper, supplementary "Human Scene Interaction"): a trial succeeds
  when the target joint is within :data:`SUCCESS_DISTANCE_M` (20 cm) of the target point at the
  end of the motion; the contact error is the distance from the point to the joint's body
  surface (its skin), the joint-centre distance is kept beside it (see
  :func:`contact_metrics`).
* Stepping stones (ALLSTEPS): a run succeeds when every stone after the start platform is
  reached by a foot and the character never falls. A foot is on a stone in a frame when the
  centre of the foot (midway between the ankle and the toes joint) lies inside the stone's top
  rectangle and the ankle is at most :data:`ANKLE_ON_STONE_M` above the stone's top (and not more
  than :data:`ANKLE_BELOW_M` below it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from freemotion.body.kinematics import KinematicModel
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip

if TYPE_CHECKING:
    from freemotion.physics.scene import Scene

#: HSI success: the target joint within this distance of the target point (m).
SUCCESS_DISTANCE_M = 0.20
#: A foot stands on a stone when its ankle is at most this high above the stone's top (m):
#: the standing ankle height is 0.081 m, a swinging foot is lifted ~0.14 m more.
ANKLE_ON_STONE_M = 0.16
#: … and not lower than this below the top (m; a kinematic foot may sink a little).
ANKLE_BELOW_M = 0.05
FEET = (("left_ankle", "left_toes"), ("right_ankle", "right_toes"))


def contact_error(clip: Clip, joint: str, target: np.ndarray, frame: int = -1) -> float:
    """Distance (m) between ``joint``'s centre and ``target`` (world point) at ``frame``
    (default: the last): the paper's measure."""
    pos = clip.joint_positions()[frame, SKELETON.index[joint]]
    return float(np.linalg.norm(pos - np.asarray(target, dtype=float)))


def contact_metrics(clip: Clip, joint: str, target: np.ndarray,
                    km: KinematicModel | None = None) -> dict:
    """At the end of ``clip``: ``contact_error_m``, the distance from ``target`` to the skin of
    ``joint``'s body (:meth:`~freemotion.body.kinematics.KinematicModel.skin_distance`, 0 when
    touching); ``joint_distance_m``, the paper's distance from the joint's centre, and
    ``success``, that distance within 20 cm (paper); and over the clip the closest approach of
    the joint's centre (``min_distance_m``, for diagnosis).

    The skin is what touches: a seated pelvis joint rests 0.156 m above the seat (the hip
    joints 0.091 m below it, the thighs 0.065 m thick) and a head on a pillow about 0.12 m from
    it, so the joint's centre cannot come closer than that to a point of the object's surface,
    whatever the motion."""
    pos = clip.joint_positions()[:, SKELETON.index[joint]]
    target = np.asarray(target, dtype=float)
    dist = np.linalg.norm(pos - target, axis=-1)
    err = float(dist[-1])
    skin = (km or KinematicModel()).skin_distance(joint, target, clip.pose(clip.num_frames - 1))
    return {"contact_error_m": skin, "joint_distance_m": err,
            "success": bool(err <= SUCCESS_DISTANCE_M),
            "min_distance_m": float(dist.min()), "frames": int(clip.num_frames)}


def stone_rectangles(scene: Scene) -> list[tuple[np.ndarray, float, np.ndarray, float]]:
    """Per stone (the start platform first): top centre (x, y), yaw, half sizes (hx, hy) and top
    height, read from the scene's ``stone<i>`` boxes."""
    prims = {p.name: p for p in scene.geometry.primitives}
    out: list[tuple[np.ndarray, float, np.ndarray, float]] = []
    i = 0
    while f"stone{i}" in prims:
        p = prims[f"stone{i}"]
        out.append((np.array(p.pos[:2]), float(p.yaw), np.array(p.size[:2]), p.top))
        i += 1
    return out


def feet_on_stones(joints: np.ndarray, scene: Scene) -> np.ndarray:
    """(T, n_stones) bool: whether a foot stands on each stone in each frame; ``joints`` is the
    (T, 24, 3) world joint positions."""
    stones = stone_rectangles(scene)
    out = np.zeros((len(joints), len(stones)), dtype=bool)
    for ankle, toes in FEET:
        a = joints[:, SKELETON.index[ankle]]
        centre = (a + joints[:, SKELETON.index[toes]]) / 2
        for k, (xy, yaw, half, top) in enumerate(stones):
            d = centre[:, :2] - xy
            c, s = np.cos(yaw), np.sin(yaw)
            u, v = d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c
            inside = (np.abs(u) <= half[0]) & (np.abs(v) <= half[1])
            height = a[:, 2] - top
            out[:, k] |= inside & (height <= ANKLE_ON_STONE_M) & (height >= -ANKLE_BELOW_M)
    return out


def stepping_metrics(clip: Clip, scene: Scene) -> dict:
    """``reached`` (per stone after the platform), ``stones_reached``, ``n_stones``, ``fell``
    (the scene's :meth:`~freemotion.physics.scene.Scene.fell_off` in any frame, with
    ``fell_frame``) and ``success`` (every stone reached, no fall)."""
    joints = clip.joint_positions()
    on = feet_on_stones(joints, scene)
    reached = [bool(x) for x in np.any(on[:, 1:], axis=0).tolist()]
    fell_frame = next((t for t in range(len(joints)) if scene.fell_off(joints[t])), None)
    return {"reached": reached, "stones_reached": int(sum(reached)), "n_stones": len(reached),
            "fell": fell_frame is not None, "fell_frame": fell_frame,
            "success": bool(all(reached) and fell_frame is None)}
