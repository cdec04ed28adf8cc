"""Clip -> HumanML3D-style joint positions.

``(T, 22, 3)`` float32 ``.npy``: the first 22 joints (HumanML3D's joints, in HumanML3D's order,
which is SMPL's and ours), in the Y-up agent frame (+Y up, +Z the humanoid's initial forward, +X
its left; metres, origin on the ground under the initial pelvis), at 20 fps (clips at other rates
are resampled by slerp first). These are the positions HumanML3D's ``new_joints`` hold before
its feature extraction; they are not the 263-dim feature vectors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from freemotion.atomic import atomic_path
from freemotion.body.frames import mj_to_agent
from freemotion.motion.clip import Clip
from freemotion.motion.interpolate import resample

HUMANML3D_FPS = 20.0
HUMANML3D_JOINTS = 22


def humanml3d_joints(clip: Clip) -> np.ndarray:
    """(T, 22, 3) float32 joint positions, agent frame, metres, 20 fps."""
    c = resample(clip, HUMANML3D_FPS)
    return mj_to_agent(c.joint_positions()[:, :HUMANML3D_JOINTS]).astype(np.float32)


def export_humanml3d(clip: Clip, path: str | Path) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.save(f, humanml3d_joints(clip))
    return path
