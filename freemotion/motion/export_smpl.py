"""Clip -> SMPL-style (AMASS-like) ``.npz``.

==================  ==============  =========================================================
key                 shape / dtype   meaning
==================  ==============  =========================================================
``poses``           (T, 72) f64     axis-angle (rad) per SMPL joint, SMPL order; joint 0 is the
                                    global orientation of the pelvis in SMPL's frame (= our
                                    agent frame: +Y up, +Z initial forward, +X left); the rest
                                    are local rotations (:meth:`Pose.local_rotations_agent`)
``trans``           (T, 3) f64      ``pelvis_agent - SKELETON.rest_agent[0]`` (m): SMPL's FK
                                    with zero betas puts its pelvis where ours is
``betas``           (16,) f64       zeros (AMASS's 16 shape coefficients; our body is the
                                    neutral template)
``gender``          str             ``"neutral"``
``mocap_framerate`` float           the clip's frame rate (fps)
``joint_names``     (24,) str       SMPL joint names in FreeMotion's spelling
``format``          str             ``"freemotion.smpl/1"``
==================  ==============  =========================================================

Our rest offsets are SMPL-neutral's template joints, so with ``betas = 0`` SMPL's joints land on
ours (the hand joints, 22 and 23, are placed along the forearm, see the skeleton module).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.atomic import atomic_path
from freemotion.body.frames import mj_to_agent
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.motion.export_bvh import local_rotations_agent

SMPL_FORMAT = "freemotion.smpl/1"
NUM_BETAS = 16


def smpl_params(clip: Clip) -> dict[str, np.ndarray]:
    """The arrays of the SMPL-style file (see the module docstring)."""
    local = local_rotations_agent(clip)  # (T, 24, 3, 3)
    t = clip.num_frames
    poses = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_rotvec().reshape(t, 72)
    trans = mj_to_agent(clip.root_pos) - SKELETON.rest_agent[0]
    return {
        "poses": poses,
        "trans": trans,
        "betas": np.zeros(NUM_BETAS),
        "gender": np.array("neutral"),
        "mocap_framerate": np.array(float(clip.fps)),
        "joint_names": np.array(SKELETON.names),
        "format": np.array(SMPL_FORMAT),
    }


def export_smpl(clip: Clip, path: str | Path) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **smpl_params(clip))  # type: ignore[arg-type]  # mypy maps ** onto allow_pickle
    return path
