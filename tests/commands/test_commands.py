"""Semantics of the six pose commands on the real MuJoCo kinematic model."""

import math

import numpy as np
import pytest

from freemotion.body import SKELETON
from freemotion.body.frames import agent_to_mj, mj_to_agent
from freemotion.commands import (
    CameraRotation,
    CommandError,
    EndEffectorMovement,
    JointMovement,
    JointRoll,
    PelvisWithoutSupport,
    PelvisWithSupport,
    Poser,
    parse_command,
)


@pytest.fixture()
def poser() -> Poser:
    return Poser()


def pos(poser: Poser, joint: str) -> np.ndarray:
    return poser.joint_positions_agent()[SKELETON.index[joint]]


def test_end_effector_lands_on_target(poser):
    start = pos(poser, "right_toes")
    report = poser.execute(EndEffectorMovement("right_toes", (0.0, 0.1, 0.1)))
    assert report.reachable and report.residual_m < 1e-3
    np.testing.assert_allclose(pos(poser, "right_toes"), start + [0, 0.1, 0.1], atol=1e-3)
    # only the right leg chain (hip, knee, ankle) moved; the knee bends, it does not hyper-extend
    assert set(report.moved_joints) <= {"right_hip", "right_knee", "right_ankle"}
    assert poser.pose.joint_angles("right_knee")["y"] > 0


def test_fingers_reach_forward(poser):
    start = pos(poser, "left_fingers")
    report = poser.execute(EndEffectorMovement("left_fingers", (0.0, 0.5, 0.4)))
    assert report.reachable
    np.testing.assert_allclose(pos(poser, "left_fingers"), start + [0, 0.5, 0.4], atol=1e-3)
    assert set(report.moved_joints) <= {"left_shoulder", "left_elbow", "left_wrist"}


def test_single_joint_movement_rotates_only_the_parent(poser):
    before = poser.pose.copy()
    report = poser.execute(JointMovement("left_elbow", (0.0, 0.1, 0.25)))
    assert report.moved_joints == ["left_shoulder"]
    # the shoulder->elbow distance is a bone: it cannot change
    p = poser.joint_positions_agent()
    rest = poser.km.joint_positions_agent(before)
    i, j = SKELETON.index["left_shoulder"], SKELETON.index["left_elbow"]
    assert np.linalg.norm(p[j] - p[i]) == pytest.approx(np.linalg.norm(rest[j] - rest[i]), abs=1e-9)


def test_unreachable_target_reports_closest_point_not_nan(poser):
    report = poser.execute(EndEffectorMovement("left_fingers", (0.0, 1.4, 0.0)))
    assert not report.reachable
    assert report.residual_m > 0.1
    assert np.all(np.isfinite(poser.pose.angles))
    assert "could not be reached" in report.to_text()
    assert not poser.pose.limit_violations()


def test_support_points_stay_while_pelvis_crouches(poser):
    feet = {s: pos(poser, s) for s in ("left_toes", "right_ankle")}
    report = poser.execute(PelvisWithSupport((0, 15, 0), (0.0, -0.2, 0.03),
                                             ("left_toes", "right_ankle")))
    assert report.reachable
    for s, p in feet.items():
        assert np.linalg.norm(pos(poser, s) - p) < 1e-3
    assert pos(poser, "pelvis")[1] == pytest.approx(Poser().joint_positions_agent()[0][1] - 0.2,
                                                    abs=1e-9)
    assert poser.pose.joint_angles("left_knee")["y"] > math.radians(20)  # knees bend


def test_supported_ankle_keeps_foot_flat(poser):
    rot0 = poser.km.body_rotations(poser.pose)[SKELETON.index["left_ankle"]]
    poser.execute(PelvisWithSupport((0, 0, 0), (0.0, -0.15, 0.0), ("left_ankle", "right_ankle")))
    rot1 = poser.km.body_rotations(poser.pose)[SKELETON.index["left_ankle"]]
    assert np.degrees(np.arccos(np.clip((np.trace(rot0.T @ rot1) - 1) / 2, -1, 1))) < 1.0


def test_pelvis_without_support_moves_body_rigidly(poser):
    before = poser.joint_positions_agent()
    poser.execute(PelvisWithoutSupport((0, 0, 0), (0.0, 0.3, 0.2)))
    np.testing.assert_allclose(poser.joint_positions_agent(), before + [0, 0.3, 0.2], atol=1e-9)
    # turning left: +90 about the up axis makes the humanoid face agent +X (its old left)
    poser.execute(PelvisWithoutSupport((0, 90, 0), (0, 0, 0)))
    p = poser.joint_positions_agent()
    toes = p[SKELETON.index["left_toes"]] - p[SKELETON.index["left_ankle"]]
    assert toes[0] > 0.08 and abs(toes[2]) < 0.05


def test_roll_changes_twist_only(poser):
    p0 = poser.joint_positions_agent()
    report = poser.execute(JointRoll("left_shoulder", 40.0))
    p1 = poser.joint_positions_agent()
    i = SKELETON.index
    # the elbow lies on the rolled bone's axis: it does not move
    np.testing.assert_allclose(p1[i["left_elbow"]], p0[i["left_elbow"]], atol=1e-9)
    assert report.roll_achieved_deg == pytest.approx(40.0, abs=0.1)
    # the bent forearm swings around the upper arm
    assert np.linalg.norm(p1[i["left_wrist"]] - p0[i["left_wrist"]]) > 0.01


def test_roll_is_clockwise_looking_down_the_bone(poser):
    """Clockwise seen looking from the joint toward its child = right-hand rotation about the
    bone vector: the bent forearm turns positively about the upper-arm axis."""
    poser.execute(JointMovement("left_wrist", (0.0, 0.0, 0.25)))  # bend the elbow forward
    p0 = poser.km.joint_positions(poser.pose)
    i = SKELETON.index
    axis = p0[i["left_elbow"]] - p0[i["left_shoulder"]]
    axis /= np.linalg.norm(axis)
    poser.execute(JointRoll("left_shoulder", 30.0))
    p1 = poser.km.joint_positions(poser.pose)
    r0 = p0[i["left_wrist"]] - p0[i["left_elbow"]]
    r1 = p1[i["left_wrist"]] - p1[i["left_elbow"]]
    # positive rotation about the axis: cross(r0, r1) points along +axis
    assert np.dot(np.cross(r0, r1), axis) > 0


def test_limits_never_exceeded_random_commands():
    rng = np.random.default_rng(1)
    poser = Poser()
    for _ in range(60):
        kind = rng.integers(3)
        if kind == 0:
            eff = str(rng.choice(["left_toes", "right_toes", "left_fingers", "right_fingers"]))
            poser.execute(EndEffectorMovement(eff, tuple(rng.uniform(-0.6, 0.6, 3))))
        elif kind == 1:
            j = str(rng.choice(["left_knee", "right_elbow", "head", "upper_chest"]))
            poser.execute(JointMovement(j, tuple(rng.uniform(-0.4, 0.4, 3))))
        else:
            j = str(rng.choice(["left_hip", "right_shoulder", "spine", "neck"]))
            poser.execute(JointRoll(j, float(rng.uniform(-120, 120))))
        assert not poser.pose.limit_violations(tol=1e-9)
        assert np.all(np.isfinite(poser.pose.angles))


def test_camera_rotation_changes_only_the_view(poser):
    before = poser.pose.copy()
    report = poser.execute(CameraRotation(90))
    poser.execute(CameraRotation(-30))
    assert poser.camera_yaw_deg == pytest.approx(60)
    assert report.camera_yaw_deg == pytest.approx(90)
    np.testing.assert_array_equal(poser.pose.angles, before.angles)


def test_text_round_trip_executes_like_paper_example(poser):
    cmd = parse_command("command2, selected end effector right_toes, movement [0, 0.1, 0.1]",
                        "right_leg")
    assert cmd == EndEffectorMovement("right_toes", (0, 0.1, 0.1))
    assert poser.execute(cmd).reachable
    assert mj_to_agent(agent_to_mj([1, 2, 3])).tolist() == [1, 2, 3]


def test_bad_command_leaves_pose_unchanged(poser):
    before = poser.pose.copy()
    with pytest.raises(CommandError):
        poser.execute(parse_command("command1, selected joint right_knee, movement [0, nan, 0]",
                                    "right_leg"))
    np.testing.assert_array_equal(poser.pose.angles, before.angles)
