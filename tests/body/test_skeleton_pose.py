"""The joint table, the MJCF built from it, poses and forward kinematics."""

import math

import numpy as np
import pytest

from freemotion.body import JOINT_NAMES, SKELETON, KinematicModel, Pose, PoseError
from freemotion.body.frames import agent_to_mj, mj_to_agent, rotmat_agent_to_mj, rotmat_mj_to_agent
from freemotion.body.mjcf import rest_layout


@pytest.fixture(scope="module")
def km() -> KinematicModel:
    return KinematicModel()


def test_table_is_smpl_topology():
    assert len(JOINT_NAMES) == 24
    assert SKELETON.parents == (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17,
                                18, 19, 20, 21)
    assert 65.0 <= SKELETON.total_mass <= 80.0


def test_model_mass_and_bodies_come_from_table(km):
    assert math.isclose(float(km.model.body_mass.sum()), SKELETON.total_mass, rel_tol=1e-9)
    assert km.model.nu == 0
    assert km.model.njnt == 1 + 23 * 3


def test_rest_fk_matches_template(km):
    pos = km.joint_positions(Pose.rest())
    expected = rest_layout().joints
    np.testing.assert_allclose(pos, expected, atol=1e-9)
    # the template offsets, e.g. left knee -> left ankle is 41.3 cm
    d = np.linalg.norm(pos[SKELETON.index["left_ankle"]] - pos[SKELETON.index["left_knee"]])
    assert d == pytest.approx(0.4146, abs=1e-3)


def test_standing_pose_feet_flat_on_ground(km):
    pose = Pose.standing()
    assert km.lowest_point(pose) == pytest.approx(0.0, abs=1e-9)
    for side in ("left", "right"):
        heel = km.site_position(f"{side}_heel")
        toe = km.site_position(f"{side}_toes_tip")
        assert abs(heel[2] - 0.03) < 1e-6 and abs(toe[2] - 0.02) < 1e-6
    # arms hang at the sides: wrists well below the shoulders
    p = km.joint_positions(pose)
    assert p[SKELETON.index["left_wrist"], 2] < p[SKELETON.index["left_shoulder"], 2] - 0.4
    assert p[SKELETON.index["left_wrist"], 1] > 0 > p[SKELETON.index["right_wrist"], 1]


def test_known_fk_knee_flexion(km):
    """Bending the left knee 90 degrees puts the ankle one shank length behind the knee."""
    pose = Pose.rest()
    pose.set_joint("left_knee", {"y": math.radians(90)})
    p = km.joint_positions(pose)
    knee, ankle = p[SKELETON.index["left_knee"]], p[SKELETON.index["left_ankle"]]
    rest = rest_layout().joints
    shank = rest[SKELETON.index["left_ankle"]] - rest[SKELETON.index["left_knee"]]
    # rotation by +90 deg about +y maps (x, y, z) -> (z, y, -x)
    np.testing.assert_allclose(ankle - knee, [shank[2], shank[1], -shank[0]], atol=1e-9)
    assert ankle[0] < knee[0] - 0.4  # behind


def test_hinge_composition_matches_local_rotation(km):
    pose = Pose.rest()
    pose.set_joint("left_shoulder", {"x": 0.3, "y": -0.4, "z": 0.2})
    km.set_pose(pose)
    np.testing.assert_allclose(km.body_rotations()[SKELETON.index["left_shoulder"]],
                               pose.local_rotations_mj()[SKELETON.index["left_shoulder"] - 1],
                               atol=1e-12)


def test_frames_are_a_rotation():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(mj_to_agent(agent_to_mj(p)), p)
    # agent +Y is up, +Z is initial forward (+X in MuJoCo), +X is left (+Y in MuJoCo)
    np.testing.assert_allclose(agent_to_mj([0, 1, 0]), [0, 0, 1])
    np.testing.assert_allclose(agent_to_mj([0, 0, 1]), [1, 0, 0])
    np.testing.assert_allclose(agent_to_mj([1, 0, 0]), [0, 1, 0])
    r = rotmat_agent_to_mj(np.eye(3))
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(rotmat_mj_to_agent(r), np.eye(3))


def test_agent_local_rotations_round_trip():
    pose = Pose.standing()
    pose.set_joint("right_hip", {"y": -0.5, "x": -0.1})
    pose.root_quat = np.array([math.cos(0.3), 0, 0, math.sin(0.3)])
    back = Pose.from_local_rotations_agent(pose.local_rotations_agent(), pose.root_pos_agent())
    np.testing.assert_allclose(back.angles, pose.angles, atol=1e-9)
    np.testing.assert_allclose(back.root_pos, pose.root_pos, atol=1e-12)
    assert abs(abs(np.dot(back.root_quat, pose.root_quat)) - 1) < 1e-12


def test_json_round_trip(tmp_path):
    pose = Pose.standing()
    pose.set_joint("left_knee", {"y": 1.0})
    path = tmp_path / "pose.json"
    pose.to_json(path)
    back = Pose.from_json(path)
    np.testing.assert_allclose(back.angles, pose.angles, atol=1e-12)
    np.testing.assert_allclose(back.root_pos, pose.root_pos)


@pytest.mark.parametrize("text, fragment", [
    ("{", "malformed"),
    ('{"root_position": [0, 0, 1]}', "root_quaternion_wxyz"),
    ('{"root_position": [0, 0, 1], "root_quaternion_wxyz": [1, 0, 0, 0],'
     ' "joint_angles_deg": {"left_tail": {"x": 1}}}', "unknown joint"),
    ('{"root_position": [0, 0, NaN], "root_quaternion_wxyz": [1, 0, 0, 0]}', "NaN"),
])
def test_bad_pose_json(text, fragment):
    with pytest.raises(PoseError, match=fragment):
        Pose.from_json(text)


def test_limits_clamp():
    pose = Pose.rest()
    pose.set_joint("left_knee", {"y": math.radians(200)})
    assert pose.limit_violations() == ["left_knee.y"]
    assert pose.clamp_to_limits() == ["left_knee.y"]
    assert pose.joint_angles("left_knee")["y"] == pytest.approx(math.radians(150))
