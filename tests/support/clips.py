"""Small keyframe clips for the exporter and importer tests."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.motion.clip import Clip
from freemotion.motion.interpolate import interpolate_keyframes


def random_keyframe_clip(seed: int, step_xy: tuple[float, float],
                         turn_deg: float | None = None) -> Clip:
    """Four keyframes (0.3, 0.4, 0.3 s apart) with random hinge angles within the middle 60 % of
    their ranges, the root ``step_xy`` (m, MuJoCo frame) further per keyframe at 0.9 m height
    and, with ``turn_deg``, turned that much more about +Z per keyframe; interpolated."""
    rng = np.random.default_rng(seed)
    keys = []
    for k in range(4):
        p = Pose.standing()
        mid, half = (HINGE_LO + HINGE_HI) / 2, (HINGE_HI - HINGE_LO) / 2 * 0.6
        p.angles = rng.uniform(mid - half, mid + half)
        p.root_pos = np.array([step_xy[0] * k, step_xy[1] * k, 0.9])
        if turn_deg is not None:
            p.root_quat = Rotation.from_euler("z", turn_deg * k, degrees=True).as_quat()[
                [3, 0, 1, 2]]
        keys.append(p)
    return interpolate_keyframes(keys, [0.3, 0.4, 0.3])


def held_last_frame(clip: Clip, seconds: float) -> Clip:
    """``clip``'s last pose held still for ``seconds`` (a clip of that length)."""
    n = int(seconds * clip.fps) + 1
    last = clip.num_frames - 1
    return Clip(clip.fps, np.repeat(clip.root_pos[last:], n, axis=0),
                np.repeat(clip.root_quat[last:], n, axis=0),
                np.repeat(clip.angles[last:], n, axis=0))
