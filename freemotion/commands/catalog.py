"""Which commands and joints each body part may use, and how each command is written.

The paper's Table "Correspondence between body parts and available commands" decides the
commands; the joints follow from the skeleton: a *single joint movement* of joint j rotates j's
parent, so j is movable by a part when its parent belongs to that part (the paper's right leg:
right_knee, right_ankle, right_toes); a *roll* is allowed on the part's joints (the arms' collar
excepted, whose roll is the shoulder's); end effectors are the part's toes or fingers. Commands
are numbered per body part (``command1`` … in the order listed here), as in the paper's prompts.

This module is the single source of the command descriptions and formats that the animator's
prompt shows; the parser reads the same definitions.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from freemotion.body.skeleton import BODY_PART_ORDER, SKELETON
from freemotion.commands.types import CommandKind

#: Largest movement accepted in one command (metres).
MAX_MOVEMENT_M = 1.5
#: Largest rotation accepted in one command (degrees).
MAX_ROTATION_DEG = 180.0
MAX_CAMERA_DEG = 360.0

#: Joints that may serve as support points of the pelvis command, and the limb root of the IK
#: chain that restores them.
SUPPORT_CHAIN_ROOT: dict[str, str] = {
    **{f"{s}_{j}": f"{s}_hip" for s in ("left", "right") for j in ("knee", "ankle", "toes")},
    **{f"{s}_{j}": f"{s}_shoulder" for s in ("left", "right")
       for j in ("elbow", "wrist", "fingers")},
}
#: End effectors and the root of their fixed IK chain (paper, supplementary "Command Set").
EFFECTOR_CHAIN_ROOT: dict[str, str] = {
    "left_fingers": "left_shoulder", "right_fingers": "right_shoulder",
    "left_toes": "left_hip", "right_toes": "right_hip",
}

NAMES: dict[CommandKind, str] = {
    "joint_movement": "Single joint movement",
    "end_effector_movement": "End effector movement",
    "pelvis_with_support": "Pelvis rotation/movement with support points on the ground",
    "pelvis_without_support": "Pelvis rotation/movement without support points on the ground",
    "joint_roll": "Single joint roll",
    "camera_rotation": "Camera rotation",
}

_DESCRIPTIONS: dict[CommandKind, str] = {
    "joint_movement": (
        "When you use this command, the selected joint will rotate around its parent joint to "
        "reach the target position. This is a basic command. You can use it if you want to "
        "change a certain joint's position."),
    "end_effector_movement": (
        "When you use this command, the selected end effector will try its best to reach the "
        "target position. You can use it if you want a certain end effector to move to a target "
        "position quicker and more directly."),
    "pelvis_with_support": (
        "When you use this command, the pelvis rotates by [rx, ry, rz] degrees about the x, y "
        "and z axes (for example [0, 30, 0] turns the body 30 degrees to its left) and then "
        "moves by [dx, dy, dz] meters, while the selected support points stay where they are on "
        "the ground. You can use it to crouch, lean, shift the weight or turn while the feet "
        "(or hands) keep their contact."),
    "pelvis_without_support": (
        "When you use this command, the pelvis rotates by [rx, ry, rz] degrees about the x, y "
        "and z axes and then moves by [dx, dy, dz] meters, and the whole body follows it "
        "rigidly. You can use it when no body part touches the ground, for example in the air "
        "during a jump."),
    "joint_roll": (
        "When you use this command, the selected joint will roll clockwise around its own bone "
        "(seen looking from the joint toward the next joint). You can use it if you want to "
        "roll a certain joint."),
    "camera_rotation": (
        "When you use this command, the camera will rotate clockwise from a top-down "
        "perspective. You can use it if you want to rotate the camera to get a better view of "
        "a body part."),
}

_FORMATS: dict[CommandKind, str] = {
    "joint_movement": "command{n}, selected joint {{CHOICE: {choices}}}, "
                      "movement {{[dx, dy, dz]: [0, 0, 0]}}",
    "end_effector_movement": "command{n}, selected end effector {{CHOICE: {choices}}}, "
                             "movement {{[dx, dy, dz]: [0, 0, 0]}}",
    "pelvis_with_support": "command{n}, rotation {{[rx, ry, rz]: [0, 0, 0]}}, "
                           "movement {{[dx, dy, dz]: [0, 0, 0]}}, "
                           "support points {{CHOICES: {choices}}}",
    "pelvis_without_support": "command{n}, rotation {{[rx, ry, rz]: [0, 0, 0]}}, "
                              "movement {{[dx, dy, dz]: [0, 0, 0]}}",
    "joint_roll": "command{n}, selected joint {{CHOICE: {choices}}}, roll_degree {{α: 0}}",
    "camera_rotation": "command{n}, rotate_degree {{α: 0}}",
}


@dataclass(frozen=True)
class PartCommand:
    """One command as offered to a body part: its number, kind and joint choices."""

    number: int
    kind: CommandKind
    choices: tuple[str, ...]

    @property
    def name(self) -> str:
        return NAMES[self.kind]

    @property
    def description(self) -> str:
        return _DESCRIPTIONS[self.kind]

    @property
    def format(self) -> str:
        return _FORMATS[self.kind].format(n=self.number, choices=", ".join(self.choices))

    def prompt_line(self) -> str:
        """``"1. Single joint movement. <description> Command format: <format>"``."""
        return f"{self.number}. {self.name}. {self.description} Command format: {self.format}"


def _part_kinds(part: str) -> tuple[CommandKind, ...]:
    if part == "pelvis":
        return ("pelvis_with_support", "pelvis_without_support", "camera_rotation")
    if part in ("torso", "head"):
        return ("joint_movement", "joint_roll", "camera_rotation")
    return ("joint_movement", "end_effector_movement", "joint_roll", "camera_rotation")


def _choices(part: str, kind: CommandKind) -> tuple[str, ...]:
    joints = SKELETON.part_joints(part)
    if kind == "joint_movement":
        return tuple(j for j in joints if SKELETON.joint(j).parent in joints)
    if kind == "end_effector_movement":
        return tuple(j for j in joints if j in EFFECTOR_CHAIN_ROOT)
    if kind == "joint_roll":
        return tuple(j for j in joints if not j.endswith("_collar"))
    if kind == "pelvis_with_support":
        return tuple(SUPPORT_CHAIN_ROOT)
    return ()


@cache
def part_commands(part: str) -> tuple[PartCommand, ...]:
    """The numbered commands of a body part (paper order)."""
    if part not in BODY_PART_ORDER:
        raise KeyError(f"unknown body part {part!r}; parts are: {', '.join(BODY_PART_ORDER)}")
    return tuple(PartCommand(i + 1, k, _choices(part, k)) for i, k in enumerate(_part_kinds(part)))


def find(part: str, kind: CommandKind) -> PartCommand | None:
    return next((c for c in part_commands(part) if c.kind == kind), None)
