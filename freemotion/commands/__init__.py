"""The six pose commands of the paper, their parser, the IK they use and their reports."""

from freemotion.commands.catalog import PartCommand, part_commands
from freemotion.commands.errors import CommandError
from freemotion.commands.execute import CommandReport, Poser
from freemotion.commands.parse import format_command, parse_command, parse_json
from freemotion.commands.types import (
    CameraRotation,
    Command,
    EndEffectorMovement,
    JointMovement,
    JointRoll,
    PelvisWithoutSupport,
    PelvisWithSupport,
)

__all__ = ["CameraRotation", "Command", "CommandError", "CommandReport", "EndEffectorMovement",
           "JointMovement", "JointRoll", "PartCommand", "PelvisWithSupport",
           "PelvisWithoutSupport", "Poser", "format_command", "parse_command", "parse_json",
           "part_commands"]
