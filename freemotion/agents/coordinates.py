"""The joint coordinates shown to the agents: one formatter, and its inverse.

Every prompt lists the humanoid's joints as ``name: [x, y, z]`` lines, metres in the **agent
frame** (+Y up, +Z the humanoid's initial forward, +X its initial left; the ground is y = 0),
with :data:`DECIMALS` decimals (millimetres). :func:`parse_joint_coordinates` reads such a list
back (the builtin planner does, to close its loop on the feedback it is given).
"""

from __future__ import annotations

import re
from collections.abc import Iterable

import numpy as np

from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON

#: Decimals of every coordinate shown to a model (3: millimetres).
DECIMALS = 3

_NUM = r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
_LINE_RE = re.compile(r"\b([a-z][a-z_]*[a-z])\s*[:=]\s*\[\s*(" + _NUM + r")\s*,\s*(" + _NUM
                      + r")\s*,\s*(" + _NUM + r")\s*\]")


def format_vector(v: Iterable[float]) -> str:
    """``[x, y, z]`` with :data:`DECIMALS` decimals (``-0.000`` written as ``0.000``)."""
    return "[" + ", ".join(f"{float(x) + 0.0:.{DECIMALS}f}".replace("-0.000", "0.000")
                           for x in v) + "]"


def format_joint_coordinates(positions_agent: np.ndarray,
                             joints: Iterable[str] | None = None) -> str:
    """One ``name: [x, y, z]`` line per joint (agent frame, metres), in SMPL order.

    ``positions_agent``: (24, 3) as given by :meth:`KinematicModel.joint_positions_agent`.
    ``joints``: a subset to list (default: all 24).
    """
    positions_agent = np.asarray(positions_agent, dtype=float).reshape(len(SKELETON.names), 3)
    wanted = set(joints) if joints is not None else None
    return "\n".join(f"{name}: {format_vector(positions_agent[i])}"
                     for i, name in enumerate(SKELETON.names)
                     if wanted is None or name in wanted)


def pose_coordinates(pose: Pose, km: KinematicModel) -> str:
    """:func:`format_joint_coordinates` of ``pose`` (all joints)."""
    return format_joint_coordinates(km.joint_positions_agent(pose))


def parse_joint_coordinates(text: str) -> dict[str, np.ndarray]:
    """Every ``name: [x, y, z]`` (or ``name [x, y, z]`` after ``:``) of a known joint in ``text``;
    a name seen twice keeps its last value."""
    out: dict[str, np.ndarray] = {}
    for m in _LINE_RE.finditer(text):
        if m.group(1) in SKELETON.index:
            out[m.group(1)] = np.array([float(m.group(k)) for k in (2, 3, 4)])
    return out
