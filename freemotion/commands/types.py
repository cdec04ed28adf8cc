"""The six pose commands as plain data (paper, Table "Command Set").

Vectors are in the **agent frame** shown to the MLLM (+Y up, +Z the humanoid's initial forward,
+X its initial left), metres for movements and degrees for rotations.

Conventions written down once:

* **Single joint roll** by ω degrees is *clockwise as seen looking along the bone from the joint
  toward its child* (the bone axis points away from the viewer), i.e. a right-handed rotation by
  +ω about the unit bone vector joint → child. For leaf joints the bone points to its end site
  (toe tip, finger tip, head top).
* **Camera rotation** by ω degrees orbits the camera clockwise *seen from above* (looking down
  −Y) around the pelvis, i.e. a rotation by −ω about the up axis; the camera keeps its height
  above the pelvis and keeps looking at it.
* **Pelvis rotation** ``[rx, ry, rz]`` is a rotation vector in degrees about the agent axes
  through the pelvis joint: ``[0, 30, 0]`` turns the body 30° to its left (counter-clockwise
  from above), ``[20, 0, 0]`` pitches it forward (bending over), ``[0, 0, 20]`` tilts it toward
  its right. The rotation is applied first, then the movement.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

CommandKind = Literal[
    "joint_movement",
    "end_effector_movement",
    "pelvis_with_support",
    "pelvis_without_support",
    "joint_roll",
    "camera_rotation",
]


def _vec(v: ArrayLike) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float).reshape(3)
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True)
class JointMovement:
    """Move ``joint`` by ``movement`` (m, agent frame) by rotating its parent joint."""

    joint: str
    movement: tuple[float, float, float]
    kind: CommandKind = field(default="joint_movement", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "movement", _vec(self.movement))


@dataclass(frozen=True)
class EndEffectorMovement:
    """Move fingers or toes by ``movement`` (m, agent frame) through shoulder→fingers or
    hip→toes."""

    effector: str
    movement: tuple[float, float, float]
    kind: CommandKind = field(default="end_effector_movement", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "movement", _vec(self.movement))


@dataclass(frozen=True)
class PelvisWithSupport:
    """Rotate (deg, rotation vector) then move (m) the pelvis; IK keeps ``support`` joints in
    place."""

    rotation: tuple[float, float, float]
    movement: tuple[float, float, float]
    support: tuple[str, ...]
    kind: CommandKind = field(default="pelvis_with_support", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation", _vec(self.rotation))
        object.__setattr__(self, "movement", _vec(self.movement))
        object.__setattr__(self, "support", tuple(self.support))


@dataclass(frozen=True)
class PelvisWithoutSupport:
    """Rotate (deg, rotation vector) then move (m) the pelvis; the body follows rigidly."""

    rotation: tuple[float, float, float]
    movement: tuple[float, float, float]
    kind: CommandKind = field(default="pelvis_without_support", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation", _vec(self.rotation))
        object.__setattr__(self, "movement", _vec(self.movement))


@dataclass(frozen=True)
class JointRoll:
    """Roll ``joint`` by ``degrees`` clockwise about its bone axis (see module docstring)."""

    joint: str
    degrees: float
    kind: CommandKind = field(default="joint_roll", init=False)


@dataclass(frozen=True)
class CameraRotation:
    """Orbit the camera ``degrees`` clockwise seen from above, around the pelvis."""

    degrees: float
    kind: CommandKind = field(default="camera_rotation", init=False)


Command = (JointMovement | EndEffectorMovement | PelvisWithSupport | PelvisWithoutSupport
           | JointRoll | CameraRotation)
