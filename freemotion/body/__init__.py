"""The humanoid: joint table, MJCF, poses, forward kinematics and frames."""

from freemotion.body.kinematics import KinematicModel, QposLayout
from freemotion.body.pose import Pose, PoseError
from freemotion.body.skeleton import BODY_PART_ORDER, JOINT_NAMES, SKELETON, Joint, Skeleton

__all__ = ["BODY_PART_ORDER", "JOINT_NAMES", "SKELETON", "Joint", "KinematicModel", "Pose",
           "PoseError", "QposLayout", "Skeleton"]
