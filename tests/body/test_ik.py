"""The position IK bends a limb where a body bends: its small-range hinges (a knee's varus and
twist) stay where they were unless only they can reach, for reachable and unreachable targets."""

import numpy as np
import pytest

from freemotion.body import SKELETON
from freemotion.body.ik import POSITION_TOLERANCE, PositionIK, Target, hinges_of
from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import Pose


@pytest.fixture(scope="module")
def ik() -> PositionIK:
    return PositionIK(KinematicModel())


def _knee(pose: Pose, side: str = "left") -> dict[str, float]:
    return {k: float(np.degrees(v)) for k, v in pose.joint_angles(f"{side}_knee").items()}


def _ankle(ik: PositionIK, pose: Pose) -> np.ndarray:
    return ik.km.joint_positions(pose)[SKELETON.index["left_ankle"]]


def test_a_reachable_foot_target_bends_the_knee_without_varus_or_twist(ik):
    pose = Pose.standing()
    goal = _ankle(ik, pose) + [0.12, 0.0, 0.15]  # the foot forward and up: the knee bends
    res = ik.solve(pose, [Target("left_ankle", goal)], hinges_of(["left_hip", "left_knee"]))
    assert res.residuals["left_ankle"] < POSITION_TOLERANCE
    knee = _knee(res.pose)
    assert knee["y"] > 20
    assert abs(knee["x"]) < 0.5 and abs(knee["z"]) < 0.5  # the hinges of ±5° and ±20°


def test_an_unreachable_foot_target_ends_with_a_straight_untwisted_leg(ik):
    """6 cm beyond the leg's reach: the closest a straight leg comes, pointing at the target.
    The bare least-squares minimum is a millimetre closer with the knee at its varus and
    hyper-extension limits and twisted (what the contact clean-up's plants looked like)."""
    pose = Pose.standing()
    hip = ik.km.joint_positions(pose)[SKELETON.index["left_hip"]]
    ankle = _ankle(ik, pose)
    reach = float(np.linalg.norm(ankle - hip))
    direction = np.array([0.35, 0.05, -1.0]) / np.linalg.norm([0.35, 0.05, -1.0])
    goal = hip + direction * (reach + 0.06)
    all_hinges = hinges_of(["left_hip", "left_knee"])
    res = ik.solve(pose, [Target("left_ankle", goal)], all_hinges)
    primary = [h for h in all_hinges if h != (SKELETON.index["left_knee"] - 1, 1)
               and h != (SKELETON.index["left_knee"] - 1, 2)]
    bare = ik.solve(pose, [Target("left_ankle", goal)], primary)
    knee = _knee(res.pose)
    assert abs(knee["x"]) < 1.0 and abs(knee["z"]) < 1.0
    assert abs(np.degrees(res.pose.joint_angles("left_hip")["z"])) < 2.0
    # as close as the leg comes with its knee flexing only, within a millimetre
    assert res.residuals["left_ankle"] == pytest.approx(bare.residuals["left_ankle"], abs=1e-3)
    assert 0.05 < res.residuals["left_ankle"] < 0.07


def test_an_out_of_reach_target_is_given_up_in_tens_of_iterations_keeping_the_start_twist(ik):
    """1 cm beyond the leg's reach from a twisted, bent start: the leg straightens towards the
    target within a millimetre of the closest point, keeps the hip's twist (the relax pass
    anchors at the start), and the stall rule ends each descent once it only gains micrometres
    (without it the descents, retries and restarts ran 326 iterations)."""
    pose = Pose.standing()
    hip_row = SKELETON.index["left_hip"] - 1
    knee_row = SKELETON.index["left_knee"] - 1
    pose.angles[hip_row, SKELETON.joint("left_hip").hinge_order.index("z")] = np.radians(25.0)
    pose.angles[knee_row, SKELETON.joint("left_knee").hinge_order.index("y")] = np.radians(30.0)
    standing = Pose.standing()
    hip = ik.km.joint_positions(standing)[SKELETON.index["left_hip"]]
    reach = float(np.linalg.norm(_ankle(ik, standing) - hip))
    direction = np.array([0.35, 0.05, -1.0]) / np.linalg.norm([0.35, 0.05, -1.0])
    res = ik.solve(pose, [Target("left_ankle", hip + direction * (reach + 0.01))],
                   hinges_of(["left_hip", "left_knee"]))
    assert res.residuals["left_ankle"] == pytest.approx(0.01, abs=1e-3)
    assert abs(_knee(res.pose)["y"]) < 1.0  # straight, not hyper-extended
    assert np.degrees(res.pose.joint_angles("left_hip")["z"]) == pytest.approx(25.0, abs=1.0)
    assert res.iterations < 120


def test_a_target_on_a_point_of_a_body_moves_that_point(ik):
    """A fingertip target (the end of the fingers' capsule, in the fingers' own frame) puts
    that point on the goal, not the fingers' joint, which ends the offset's length from it."""
    offset, radius = ik.km.capsule_end("right_fingers")
    assert 0.04 < np.linalg.norm(offset) < 0.1 and radius > 0.01
    pose = Pose.standing()
    fingers = SKELETON.index["right_fingers"]
    goal = ik.km.joint_positions(pose)[fingers] + [0.25, 0.0, 0.3]  # forward and up
    res = ik.solve(pose, [Target("right_fingers", goal, offset)],
                   hinges_of(["right_shoulder", "right_elbow", "right_wrist"]))
    assert res.residuals["right_fingers"] < 1e-3
    ik.km.set_pose(res.pose)
    body = ik.km.layout.body_ids[fingers]
    tip = ik.km.data.xpos[body] + ik.km.data.xmat[body].reshape(3, 3) @ offset
    assert np.linalg.norm(tip - goal) < 1e-3
    joint = ik.km.joint_positions()[fingers]
    assert np.linalg.norm(joint - goal) == pytest.approx(np.linalg.norm(offset), abs=1e-3)
