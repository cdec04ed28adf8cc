"""Our motion on a user's rig (``freemotion export … --target-skeleton FILE``), checked by the
target's own forward kinematics: every mapped target bone points where ours points, per frame.

The target is built here: Mixamo names (``mixamorig:`` namespace), an A-pose rest (arms 45°
down), other bone lengths, centimetres, Mixamo's Z-X-Y channel order, extra joints no map
names (a third spine joint, a thumb, end joints), in a Y-up or a Z-up file."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from freemotion.body.frames import YUP_FROM_ZUP, mj_to_agent
from freemotion.body.pose import Pose
from freemotion.body.skeleton import END_SITES, SKELETON
from freemotion.motion.bvh import Bvh, BvhJoint, read_bvh, write_bvh
from freemotion.motion.export_target import export_target_bvh, retarget_to_target
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.motion.retarget import MAPS_BY_NAME, RetargetError
from tests.support.clips import random_keyframe_clip

MIXAMO = {ours: alts[0] for ours, alts in MAPS_BY_NAME["mixamo"].joints.items()}
#: Per-bone length factors of the target against ours, and its unit (cm).
LEG, ARM, SPINE, CM = 1.12, 0.9, 1.05, 100.0
A_POSE_DEG = 45.0
MAX_ANGLE_DEG = 3.0


def _rest_positions() -> dict[str, np.ndarray]:
    """Target joint positions (agent frame, cm) named by Mixamo; extras included."""
    rest = {n: SKELETON.rest_agent[i] for i, n in enumerate(SKELETON.names)}
    ends = {"head_top": "head", "left_toes_tip": "left_toes", "right_toes_tip": "right_toes",
            "left_fingers_tip": "left_fingers", "right_fingers_tip": "right_fingers"}
    rest.update({k: np.asarray(END_SITES[k]) for k in ends})
    parent = {n: (SKELETON.names[p] if p >= 0 else None)
              for n, p in zip(SKELETON.names, SKELETON.parents, strict=True)}
    parent.update(ends)
    out: dict[str, np.ndarray] = {}
    order = list(SKELETON.names) + list(ends)
    for n in order:
        p = parent[n]
        if p is None:
            out[n] = rest[n].copy()
            continue
        bone = rest[n] - rest[p]
        side = "left" if n.startswith("left") else "right" if n.startswith("right") else ""
        limb = n.split("_", 1)[-1]
        if limb in ("elbow", "wrist", "fingers", "fingers_tip"):
            sign = -1.0 if side == "left" else 1.0  # arms hang 45° down: an A-pose
            bone = Rotation.from_euler("z", sign * A_POSE_DEG, degrees=True).apply(bone) * ARM
        elif limb in ("knee", "ankle"):
            bone = bone * LEG
        elif n in ("spine", "chest", "upper_chest", "neck"):
            bone = bone * SPINE
        out[n] = out[p] + bone
    return {k: v * CM for k, v in out.items()}


def mixamo_target(up: str = "y") -> Bvh:
    """The target skeleton (no motion) as a :class:`Bvh`."""
    pos = _rest_positions()
    conv = np.eye(3) if up == "y" else YUP_FROM_ZUP.T  # agent -> file
    rot = ("Zrotation", "Xrotation", "Yrotation")
    joints: list[BvhJoint] = []
    col = 0

    def add(name: str, parent: int, at: np.ndarray, parent_at: np.ndarray,
            end: np.ndarray | None) -> int:
        nonlocal col
        chans = (("Xposition", "Yposition", "Zposition") + rot) if parent < 0 else rot
        off = at if parent < 0 else at - parent_at
        joints.append(BvhJoint(f"mixamorig:{name}", parent, conv @ off, chans,
                               None if end is None else conv @ end, col))
        col += len(chans)
        return len(joints) - 1

    def visit(ours: str, parent: int, parent_at: np.ndarray) -> None:
        at = pos[ours]
        kids = SKELETON.children[ours]
        tips = {"head": "head_top", "left_toes": "left_toes_tip",
                "right_toes": "right_toes_tip", "left_fingers": "left_fingers_tip",
                "right_fingers": "right_fingers_tip"}
        end = pos[tips[ours]] - at if ours in tips else None
        me = add(MIXAMO[ours], parent, at, parent_at, end)
        if ours == "upper_chest":  # a third spine joint no map names, halfway to the neck
            mid = 0.5 * (at + pos["neck"])
            extra = add("Spine3", me, mid, at, None)
            for k in kids:
                visit(k, extra, mid)
            return
        if ours.endswith("_wrist"):  # a thumb no map names
            side = "Left" if ours.startswith("left") else "Right"
            add(f"{side}HandThumb1", me, at + np.array([0.0, -3.0, 3.0]), at,
                np.array([0.0, -2.0, 2.0]))
        for k in kids:
            visit(k, me, at)

    visit("pelvis", -1, np.zeros(3))
    return Bvh(joints, 1.0 / 30.0, np.zeros((0, col)), {"source": "test"})


def moving_clip():
    return random_keyframe_clip(11, (0.3, 0.1), turn_deg=40.0)


#: (our bone start, our bone end, target bone start, target bone end)
BONES = [(a, b, MIXAMO[a], MIXAMO[b]) for a, b in (
    ("left_shoulder", "left_elbow"), ("right_shoulder", "right_elbow"),
    ("left_elbow", "left_wrist"), ("right_elbow", "right_wrist"),
    ("left_hip", "left_knee"), ("right_hip", "right_knee"),
    ("left_knee", "left_ankle"), ("right_knee", "right_ankle"), ("pelvis", "spine"),
    ("left_collar", "left_shoulder"), ("neck", "head"))]


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1.0, 1.0)))


@pytest.mark.parametrize("up", ["y", "z"])
def test_target_bones_follow_ours_frame_by_frame(tmp_path, up):
    clip = moving_clip()
    target = mixamo_target(up)
    tpath = write_bvh(target.with_motion(np.zeros((1, target.num_channels))), tmp_path / "t.bvh")
    out = export_target_bvh(clip, tpath, tmp_path / "on_rig.bvh")
    rig = read_bvh(out)
    # the target's hierarchy, names and rest offsets, the clip's frames and rate
    assert rig.names == target.names
    for a, b in zip(rig.joints, target.joints, strict=True):
        np.testing.assert_allclose(a.offset, b.offset, atol=1e-6)
        assert a.channels == b.channels
    assert rig.num_frames == clip.num_frames and rig.fps == pytest.approx(clip.fps)

    pos, _ = rig.forward_kinematics()
    conv = np.eye(3) if up == "y" else YUP_FROM_ZUP  # file -> agent
    pos = pos @ conv.T
    ours = mj_to_agent(clip.joint_positions())
    for a, b, ta, tb in BONES:
        i, j = SKELETON.index[a], SKELETON.index[b]
        ti, tj = rig.index(f"mixamorig:{ta}"), rig.index(f"mixamorig:{tb}")
        err = _angles_deg(ours[:, j] - ours[:, i], pos[:, tj] - pos[:, ti])
        assert err.max() < MAX_ANGLE_DEG, f"{ta}->{tb}: {err.max():.2f}°"
    # the root goes where our pelvis goes, in the rig's units (its legs are LEG x ours)
    hips = pos[:, rig.index("mixamorig:Hips")]
    start = mj_to_agent(clip.root_pos) * CM * LEG
    np.testing.assert_allclose(hips, start, rtol=0.02, atol=0.5)


def test_an_a_pose_rest_is_a_t_pose_when_ours_stands_in_its_rest_pose():
    rest = Pose.standing()
    rest.angles = np.zeros_like(rest.angles)  # our rest (T-) pose
    clip = interpolate_keyframes([rest, rest], [0.2])
    rig = retarget_to_target(clip, mixamo_target())
    pos, _ = rig.forward_kinematics()
    arm = pos[0, rig.index("mixamorig:LeftForeArm")] - pos[0, rig.index("mixamorig:LeftArm")]
    ours = SKELETON.rest_agent
    mine = ours[SKELETON.index["left_elbow"]] - ours[SKELETON.index["left_shoulder"]]
    assert _angles_deg(arm, mine) < 1.0
    # the thumb (no map names it) follows its hand rigidly: zero local rotation
    cols = rig.joints[rig.index("mixamorig:LeftHandThumb1")].channel_start
    np.testing.assert_allclose(rig.motion[:, cols:cols + 3], 0.0, atol=1e-9)


def test_cli_export_target_skeleton(tmp_path):
    from freemotion.cli import app

    clip = moving_clip()
    src = clip.save(tmp_path / "c.npz")
    target = mixamo_target()
    tpath = write_bvh(target.with_motion(np.zeros((1, target.num_channels))), tmp_path / "t.bvh")
    out = tmp_path / "rig.bvh"
    r = CliRunner().invoke(app, ["export", str(src), "--format", "bvh", "--target-skeleton",
                                 str(tpath), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "wrote" in r.output and out.is_file()
    assert read_bvh(out).names == target.names
    bad = CliRunner().invoke(app, ["export", str(src), "--format", "humanml3d",
                                   "--target-skeleton", str(tpath), "--out",
                                   str(tmp_path / "x.npy")])
    assert bad.exit_code == 2 and "--target-skeleton" in bad.output


def test_a_target_without_the_needed_joints_is_refused_by_name():
    j = [BvhJoint("Root", -1, np.zeros(3), ("Xposition", "Yposition", "Zposition",
                                           "Zrotation", "Yrotation", "Xrotation"), None, 0)]
    with pytest.raises(RetargetError, match="no joint-name map fits"):
        retarget_to_target(moving_clip(), Bvh(j, 0.05, np.zeros((0, 6))))
