"""The HumanML3D and SMPL exports read back by an independent reader: SMPL's own forward
kinematics (its published kinematic tree, axis-angle poses, root translation) rebuilds the
joints, which must be the HumanML3D file's and stand upright, face +Z and stand on y = 0."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.motion.export_humanml3d import export_humanml3d
from freemotion.motion.export_smpl import export_smpl
from freemotion.motion.interpolate import interpolate_keyframes
from tests.support.shared import CMU_STEMS

#: SMPL's kinematic tree (parent of each of its 24 joints), as published with the model.
SMPL_PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21)
PELVIS, L_HIP, R_HIP, HEAD = 0, 1, 2, 15


def smpl_joints(poses: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """(T, 24, 3) joints of SMPL with zero betas, Y-up, from (T, 72) axis-angle ``poses`` and
    (T, 3) ``trans``: joint j = parent + R_parent · (J_j − J_parent), R_j = R_parent · exp(θ_j).
    The template joints J are SMPL-neutral's, which the skeleton table holds (its docstring)."""
    rest = np.asarray(SKELETON.rest_agent)
    t = len(poses)
    local = Rotation.from_rotvec(poses.reshape(-1, 3)).as_matrix().reshape(t, 24, 3, 3)
    glob = np.empty_like(local)
    out = np.empty((t, 24, 3))
    for j, p in enumerate(SMPL_PARENTS):
        if p < 0:
            glob[:, j] = local[:, j]
            out[:, j] = rest[j] + trans
        else:
            glob[:, j] = glob[:, p] @ local[:, j]
            out[:, j] = out[:, p] + np.einsum("tab,b->ta", glob[:, p], rest[j] - rest[p])
    return out


def read_both(clip: Clip, folder) -> tuple[np.ndarray, np.ndarray, dict]:
    """(HumanML3D joints, SMPL-FK joints of the SMPL file, the SMPL file's arrays)."""
    hml = np.load(export_humanml3d(clip, folder / "c.npy"))
    with np.load(export_smpl(clip, folder / "c.npz")) as z:
        smpl = {k: z[k] for k in z.files}
    return hml, smpl_joints(smpl["poses"], smpl["trans"]), smpl


def facing(joints: np.ndarray) -> np.ndarray:
    """(T, 2) horizontal (x, z) unit forward of the pelvis: up × (left hip − right hip)."""
    left = joints[:, L_HIP] - joints[:, R_HIP]
    fwd = np.cross(left, np.array([0.0, 1.0, 0.0]))  # Y-up, +X left: left × up = forward
    fwd = fwd[:, [0, 2]]
    return fwd / np.linalg.norm(fwd, axis=1, keepdims=True)


def test_the_skeleton_is_smpls_kinematic_tree():
    parents = [SKELETON.index[j.parent] if j.parent else -1 for j in SKELETON.joints]
    assert tuple(parents) == SMPL_PARENTS


def test_a_turn_and_a_crouch_read_back_through_smpl(tmp_path):
    """A standing humanoid that turns 90° to its left, drops its pelvis and bends both knees:
    the files say so."""
    a, b = Pose.standing(), Pose.standing()
    # MuJoCo frame: yaw about +Z by +90° turns the humanoid from +X to +Y, its left.
    b.root_quat = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    b.root_pos = b.root_pos - np.array([0.0, 0.0, 0.1])
    for knee in ("left_knee", "right_knee"):
        b.set_joint(knee, {"y": 0.6})
    clip = interpolate_keyframes([a, b], [0.5])
    hml, fk, smpl = read_both(clip, tmp_path)
    assert hml.shape == (clip.num_frames, 22, 3)
    np.testing.assert_allclose(fk[:, :22], hml, atol=1e-4)  # float32 file against float64 FK
    f = facing(fk)
    # Agent frame: +Z the initial forward, +X the initial left; a left turn faces +X (SMPL's
    # template hips are 1° off square, hence the tolerance).
    np.testing.assert_allclose(f[0], [0.0, 1.0], atol=0.03)
    np.testing.assert_allclose(f[-1], [1.0, 0.0], atol=0.03)
    # The root turned +90° about +Y (up), each knee (SMPL joints 4, 5) bent 0.6 rad.
    np.testing.assert_allclose(smpl["poses"][-1, :3], [0.0, np.pi / 2, 0.0], atol=1e-6)
    for knee in (4, 5):
        assert np.linalg.norm(smpl["poses"][-1, 3 * knee:3 * knee + 3]) == pytest.approx(0.6)
    # The pelvis drops 0.1 m, the head stays ~0.6 m above it, and the bent knees lift the
    # ankles towards the pelvis: a 0.41 m shank turned 0.6 rad, about 7–10 cm.
    assert fk[-1, PELVIS, 1] == pytest.approx(fk[0, PELVIS, 1] - 0.1, abs=1e-6)
    assert 0.5 < fk[-1, HEAD, 1] - fk[-1, PELVIS, 1] < 0.7
    for ankle in (7, 8):
        below = fk[:, PELVIS, 1] - fk[:, ankle, 1]
        assert 0.06 < below[0] - below[-1] < 0.12


@pytest.mark.shared("cmu")
@pytest.mark.parametrize("stem", CMU_STEMS)
def test_cmu_exports_agree_and_stand_upright_on_the_floor(tmp_path, cmu_clips, stem):
    clip = cmu_clips[stem]
    hml, fk, smpl = read_both(clip, tmp_path)
    assert float(smpl["mocap_framerate"]) == clip.fps == 20.0
    np.testing.assert_allclose(fk[:, :22], hml, atol=1e-4)
    # Upright: the head stays well above the pelvis (sitting and crouching included).
    assert (fk[:, HEAD, 1] - fk[:, PELVIS, 1]).min() > 0.3
    # Floor: the lowest joint centre (toes/ankles, 2–10 cm above the sole) never sinks below
    # y = 0 and comes down to within a few cm of it.
    low = fk[:, :, 1].min(axis=1)
    assert low.min() > 0.0 and low.min() < 0.08
    # Facing: the capture starts facing +Z (the importer turns it there) …
    np.testing.assert_allclose(facing(fk[:1])[0], [0.0, 1.0], atol=0.1)


@pytest.mark.shared("cmu")
@pytest.mark.parametrize("stem", ["02_02", "02_03"])
def test_cmu_walk_and_run_head_plus_z_in_the_exports(tmp_path, cmu_clips, stem):
    _, fk, _ = read_both(cmu_clips[stem], tmp_path)
    d = fk[-1, PELVIS] - fk[0, PELVIS]
    assert d[2] > 2.5 and abs(d[0]) < 0.3 * d[2]  # metres along +Z, the initial forward
    assert np.median(facing(fk)[:, 1]) > 0.9  # and it keeps facing that way
