"""Clip -> BVH: our skeleton, Y-up agent frame, metres.

* Hierarchy: the 24 joints (depth first from the pelvis), OFFSETs from the joint table's rest
  (T-) pose in the agent frame (+Y up, +Z the humanoid's initial forward, +X its left), metres;
  an ``End Site`` on each leaf (head top, toe tips, finger tips). The root's OFFSET is zero, so
  readers that add the offset to the root's position channels and readers that replace it
  agree.
* Channels: root ``Xposition Yposition Zposition Zrotation Yrotation Xrotation``; every other
  joint ``Zrotation Yrotation Xrotation`` (R = Rz·Ry·Rx, degrees). Rotations are the SMPL-style
  local rotations of :meth:`Pose.local_rotations_agent`; root position is the pelvis in the
  agent frame (metres, origin on the ground).
* Names: ours (``pelvis``, ``left_hip`` …) or Mixamo-style (``Hips``, ``LeftUpLeg`` …, no
  ``mixamorig:`` namespace); ``Frame Time`` = 1 / fps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.frames import mj_to_agent, quat_wxyz_to_xyzw, rotmat_mj_to_agent
from freemotion.body.skeleton import END_SITES, SKELETON
from freemotion.motion.bvh import Bvh, BvhJoint, write_bvh
from freemotion.motion.clip import Clip
from freemotion.motion.euler import matrices_from_angles
from freemotion.motion.retarget import MAPS_BY_NAME

NameStyle = Literal["ours", "mixamo"]
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")
JOINT_CHANNELS = ("Zrotation", "Yrotation", "Xrotation")
_LEAF_TIP = {"head": "head_top", "left_toes": "left_toes_tip", "right_toes": "right_toes_tip",
             "left_fingers": "left_fingers_tip", "right_fingers": "right_fingers_tip"}


def joint_names(style: NameStyle = "ours") -> tuple[str, ...]:
    """BVH joint names in SMPL order for a naming style."""
    if style == "ours":
        return SKELETON.names
    if style == "mixamo":
        m = MAPS_BY_NAME["mixamo"].joints
        return tuple(m[n][0] for n in SKELETON.names)
    raise ValueError(f"unknown name style {style!r}; use 'ours' or 'mixamo'")


def depth_first_order() -> list[int]:
    """Our joint indices depth first from the pelvis (children in table order)."""
    order: list[int] = []

    def visit(i: int) -> None:
        order.append(i)
        for c in SKELETON.children[SKELETON.names[i]]:
            visit(SKELETON.index[c])

    visit(0)
    return order


def local_rotations_agent(clip: Clip) -> np.ndarray:
    """(T, 24, 3, 3) SMPL-style local rotations (agent frame), root first (vectorised)."""
    root = Rotation.from_quat(quat_wxyz_to_xyzw(clip.root_quat)).as_matrix()
    mats = np.concatenate([root[:, None], matrices_from_angles(clip.angles)], axis=1)
    return rotmat_mj_to_agent(mats)


def clip_to_bvh(clip: Clip, names: NameStyle = "ours") -> Bvh:
    """The :class:`Bvh` of a clip (see the module docstring)."""
    labels = joint_names(names)
    order = depth_first_order()
    new_index = {old: new for new, old in enumerate(order)}
    rest = SKELETON.rest_agent
    joints: list[BvhJoint] = []
    col = 0
    for old in order:
        parent = SKELETON.parents[old]
        name = SKELETON.names[old]
        offset = np.zeros(3) if parent < 0 else rest[old] - rest[parent]
        chans = ROOT_CHANNELS if parent < 0 else JOINT_CHANNELS
        tip = _LEAF_TIP.get(name)
        end = None if tip is None else np.asarray(END_SITES[tip]) - rest[old]
        joints.append(BvhJoint(labels[old], -1 if parent < 0 else new_index[parent], offset,
                               chans, end, col))
        col += len(chans)
    local = local_rotations_agent(clip)
    # R = Rz Ry Rx  <=>  intrinsic "ZYX" angles (z, y, x)
    eul = np.stack([Rotation.from_matrix(local[:, old]).as_euler("ZYX", degrees=True)
                    for old in order], axis=1)  # (T, 24, 3)
    root = mj_to_agent(clip.root_pos)
    motion = np.concatenate([root, eul.reshape(len(root), -1)], axis=1)
    return Bvh(joints, 1.0 / clip.fps, motion, {"source": "freemotion"})


def export_bvh(clip: Clip, path: str | Path, names: NameStyle = "ours") -> Path:
    """Write ``clip`` as a BVH file (see the module docstring)."""
    return write_bvh(clip_to_bvh(clip, names), path)
