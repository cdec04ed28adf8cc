"""The one table that defines the humanoid.

Everything that knows about bones (the MJCF, forward kinematics, the pose commands, the
exports, the physics) reads this module; nothing else hard-codes joints.

Topology and rest positions are SMPL's: 24 joints in SMPL order, rest positions taken from the
SMPL(-H) neutral template's joint locations (``J_regressor @ v_template``, metres), written here
in the *agent frame* in which SMPL itself is expressed (+Y up, +Z forward, +X the body's left;
see :mod:`freemotion.body.frames`). The finger joints are placed 8.7 cm beyond the wrists along
the forearm, where SMPL's hand joints sit.

Joint ranges, hinge orders and PD gains are expressed in the *MuJoCo frame* (+Z up, +X forward,
+Y left), because each joint is simulated as three hinges about the axes of its body frame, and
every body frame is aligned with the world at the rest (T-) pose. Ranges are given for the left
side; the right side is their mirror image through the sagittal (XZ) plane.

Masses (kg) follow segment fractions of a ~71 kg adult (de Leva 1996, rounded). PD gains
(N m / rad, N m s / rad) and torque limits (N m) are starting values for the physics, in the range
used by SMPL-based simulated characters.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal, TypedDict

import numpy as np

Axis = Literal["x", "y", "z"]
GeomKind = Literal["capsule", "box", "sphere"]

#: Body parts in the order the paper's animator adjusts them.
BODY_PART_ORDER: tuple[str, ...] = (
    "pelvis",
    "left_leg",
    "right_leg",
    "torso",
    "head",
    "left_arm",
    "right_arm",
)


@dataclass(frozen=True)
class Segment:
    """A collision/visual shape attached to a joint's body.

    ``start``/``end`` name landmarks (joints or :data:`END_SITES`); positions are taken at the
    rest pose. A capsule runs between them (shortened by ``inset`` metres at each end); a box
    spans them along its long axis with the given half ``size`` across; a sphere sits at
    ``start`` shifted by ``offset`` (agent frame, metres).
    """

    kind: GeomKind
    start: str
    end: str | None = None
    radius: float = 0.0
    half_width: float = 0.0
    inset: float = 0.0
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Boxes only: height range (metres above the ground plane at rest) covered by the box.
    z_range: tuple[float, float] | None = None
    #: A marker for the eye (e.g. the nose that shows where the head faces): no mass, no contact.
    visual_only: bool = False


@dataclass(frozen=True)
class Joint:
    """One joint of the skeleton and the rigid body it rotates.

    ``ranges`` are (lo, hi) degrees per MuJoCo-frame axis for the left side (or the centre);
    ``hinge_order`` is the order in which the three hinges compose (intrinsic rotations), chosen
    so that the middle hinge, whose ±90° is the singular configuration, is one with a small range.
    """

    name: str
    parent: str | None
    rest: tuple[float, float, float]  # agent frame, metres (SMPL template)
    part: str
    mass: float  # kg
    ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    hinge_order: str = "xyz"
    kp: float = 300.0
    kd: float = 30.0
    torque: float = 300.0
    segments: tuple[Segment, ...] = ()

    @property
    def side(self) -> Literal["left", "right", "centre"]:
        if self.name.startswith("left_"):
            return "left"
        if self.name.startswith("right_"):
            return "right"
        return "centre"


# Landmarks that are not joints (agent frame, metres, rest pose). Used for segment shapes,
# for the bone axis of leaf joints (roll) and for the ground-contact geometry.
_GROUND_Y = -1.1685  # SMPL template sole height: 2.5 cm below the toe joints
END_SITES: dict[str, tuple[float, float, float]] = {
    "head_top": (0.0050, 0.5150, 0.0300),
    "left_toes_tip": (0.1190, _GROUND_Y + 0.020, 0.1500),
    "right_toes_tip": (-0.1185, _GROUND_Y + 0.020, 0.1520),
    "left_heel": (0.0880, _GROUND_Y + 0.030, -0.0850),
    "right_heel": (-0.0890, _GROUND_Y + 0.030, -0.0810),
    "left_fingers_tip": (0.8420, 0.2230, -0.0420),
    "right_fingers_tip": (-0.8360, 0.2190, -0.0390),
}


def _mirror_ranges(ranges: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """Mirror left-side hinge ranges through the sagittal plane (MuJoCo XZ plane).

    A reflection y -> -y keeps rotations about the y axis and negates those about x and z.
    """
    out: dict[str, tuple[float, float]] = {}
    for axis, (lo, hi) in ranges.items():
        out[axis] = (lo, hi) if axis == "y" else (-hi, -lo)
    return out


class _Drive(TypedDict):
    """The keyword arguments of :class:`Joint` shared by a kind of joint (ranges, hinges, gains)."""

    ranges: dict[str, tuple[float, float]]
    hinge_order: str
    kp: float
    kd: float
    torque: float


class _LimbDrive(_Drive):
    """A limb joint's :class:`_Drive` and its mass (kg), the same on both sides."""

    mass: float


_LEG: dict[str, _LimbDrive] = {
    "hip": _LimbDrive(ranges={"x": (-30.0, 50.0), "y": (-125.0, 30.0), "z": (-45.0, 45.0)},
                      hinge_order="yxz", kp=500.0, kd=50.0, torque=400.0, mass=9.0),
    "knee": _LimbDrive(ranges={"x": (-5.0, 5.0), "y": (-5.0, 150.0), "z": (-20.0, 20.0)},
                       hinge_order="yxz", kp=500.0, kd=50.0, torque=400.0, mass=3.2),
    "ankle": _LimbDrive(ranges={"x": (-25.0, 25.0), "y": (-35.0, 55.0), "z": (-25.0, 25.0)},
                        hinge_order="yxz", kp=1000.0, kd=60.0, torque=300.0, mass=0.9),
    "toes": _LimbDrive(ranges={"x": (-5.0, 5.0), "y": (-60.0, 30.0), "z": (-5.0, 5.0)},
                       hinge_order="yxz", kp=200.0, kd=20.0, torque=100.0, mass=0.2),
}
_ARM: dict[str, _LimbDrive] = {
    "collar": _LimbDrive(ranges={"x": (-15.0, 30.0), "y": (-15.0, 15.0), "z": (-25.0, 15.0)},
                         hinge_order="xyz", kp=300.0, kd=30.0, torque=150.0, mass=1.0),
    "shoulder": _LimbDrive(ranges={"x": (-100.0, 160.0), "y": (-100.0, 100.0),
                                   "z": (-140.0, 60.0)},
                           hinge_order="xyz", kp=300.0, kd=30.0, torque=150.0, mass=1.9),
    "elbow": _LimbDrive(ranges={"x": (-5.0, 5.0), "y": (-90.0, 90.0), "z": (-150.0, 5.0)},
                        hinge_order="zyx", kp=200.0, kd=20.0, torque=100.0, mass=1.2),
    "wrist": _LimbDrive(ranges={"x": (-80.0, 70.0), "y": (-30.0, 30.0), "z": (-35.0, 25.0)},
                        hinge_order="xzy", kp=60.0, kd=6.0, torque=40.0, mass=0.45),
    "fingers": _LimbDrive(ranges={"x": (-90.0, 20.0), "y": (-10.0, 10.0), "z": (-20.0, 20.0)},
                          hinge_order="xzy", kp=20.0, kd=2.0, torque=15.0, mass=0.15),
}
_SPINE = _Drive(ranges={"x": (-20.0, 20.0), "y": (-25.0, 45.0), "z": (-30.0, 30.0)},
                hinge_order="yxz", kp=800.0, kd=80.0, torque=500.0)
_NECK = _Drive(ranges={"x": (-30.0, 30.0), "y": (-35.0, 45.0), "z": (-50.0, 50.0)},
               hinge_order="yxz", kp=200.0, kd=20.0, torque=100.0)


def _side(kind: _LimbDrive, side: str) -> _LimbDrive:
    d = kind.copy()
    if side == "right":
        d["ranges"] = _mirror_ranges(d["ranges"])
    return d


def _leg(side: str) -> list[Joint]:
    s = side
    hip, knee, ankle, toes = (f"{s}_hip", f"{s}_knee", f"{s}_ankle", f"{s}_toes")
    rest = {
        "left": [(0.0695, -0.3142, 0.0239), (0.1040, -0.6756, 0.0150),
                 (0.0911, -1.0880, -0.0255), (0.1157, -1.1430, 0.0975)],
        "right": [(-0.0677, -0.3145, 0.0214), (-0.1055, -0.6828, 0.0181),
                  (-0.0920, -1.0950, -0.0216), (-0.1152, -1.1438, 0.0998)],
    }[s]
    g0 = 0.0  # box heights are measured from the ground plane at rest
    return [
        Joint(hip, "pelvis", rest[0], f"{s}_leg", segments=(
            Segment("capsule", hip, knee, radius=0.065, inset=0.06),), **_side(_LEG["hip"], s)),
        Joint(knee, hip, rest[1], f"{s}_leg", segments=(
            Segment("capsule", knee, ankle, radius=0.048, inset=0.05),), **_side(_LEG["knee"], s)),
        Joint(ankle, knee, rest[2], f"{s}_leg", segments=(
            Segment("box", f"{s}_heel", toes, half_width=0.045, z_range=(g0, 0.060)),),
            **_side(_LEG["ankle"], s)),
        Joint(toes, ankle, rest[3], f"{s}_leg", segments=(
            Segment("box", toes, f"{s}_toes_tip", half_width=0.045, z_range=(g0, 0.030)),),
            **_side(_LEG["toes"], s)),
    ]


def _arm(side: str) -> list[Joint]:
    s = side
    names = [f"{s}_{n}" for n in ("collar", "shoulder", "elbow", "wrist", "fingers")]
    rest = {
        "left": [(0.0811, 0.1947, -0.0063), (0.1726, 0.2259, -0.0174),
                 (0.4320, 0.2131, -0.0424), (0.6820, 0.2221, -0.0418),
                 (0.7690, 0.2255, -0.0419)],
        "right": [(-0.0791, 0.1928, -0.0107), (-0.1730, 0.2250, -0.0197),
                  (-0.4303, 0.2085, -0.0359), (-0.6762, 0.2152, -0.0389),
                  (-0.7630, 0.2211, -0.0392)],
    }[s]
    collar, shoulder, elbow, wrist, fingers = names
    return [
        Joint(collar, "upper_chest", rest[0], f"{s}_arm", segments=(
            Segment("capsule", collar, shoulder, radius=0.045, inset=0.01),),
            **_side(_ARM["collar"], s)),
        Joint(shoulder, collar, rest[1], f"{s}_arm", segments=(
            Segment("capsule", shoulder, elbow, radius=0.045, inset=0.05),),
            **_side(_ARM["shoulder"], s)),
        Joint(elbow, shoulder, rest[2], f"{s}_arm", segments=(
            Segment("capsule", elbow, wrist, radius=0.037, inset=0.04),),
            **_side(_ARM["elbow"], s)),
        Joint(wrist, elbow, rest[3], f"{s}_arm", segments=(
            Segment("capsule", wrist, fingers, radius=0.032, inset=0.02),),
            **_side(_ARM["wrist"], s)),
        Joint(fingers, wrist, rest[4], f"{s}_arm", segments=(
            Segment("capsule", fingers, f"{s}_fingers_tip", radius=0.022, inset=0.02),),
            **_side(_ARM["fingers"], s)),
    ]


def _table() -> tuple[Joint, ...]:
    pelvis = Joint(
        "pelvis", None, (-0.0018, -0.2233, 0.0282), "pelvis", mass=8.0,
        kp=0.0, kd=0.0, torque=0.0,
        segments=(Segment("capsule", "left_hip", "right_hip", radius=0.085,
                          offset=(0.0, 0.035, -0.005)),),
    )
    spine = Joint("spine", "pelvis", (-0.0025, -0.1089, 0.0013), "torso", mass=6.0,
                  segments=(Segment("capsule", "spine", "chest", radius=0.080, inset=0.04),),
                  **_SPINE)
    chest = Joint("chest", "spine", (0.0054, 0.0247, 0.0302), "torso", mass=7.0,
                  segments=(Segment("capsule", "chest", "upper_chest", radius=0.090, inset=0.0),),
                  **_SPINE)
    upper_chest = Joint("upper_chest", "chest", (0.0022, 0.0732, 0.0326), "torso", mass=9.0,
                        segments=(Segment("capsule", "left_collar", "right_collar", radius=0.085,
                                          offset=(0.0, 0.01, 0.0)),),
                        **_SPINE)
    neck = Joint("neck", "upper_chest", (-0.0002, 0.2876, -0.0115), "head", mass=1.0,
                 segments=(Segment("capsule", "neck", "head", radius=0.045, inset=0.0),), **_NECK)
    head = Joint("head", "neck", (0.0050, 0.3523, 0.0401), "head", mass=4.5,
                 segments=(Segment("sphere", "head", radius=0.095, offset=(0.0, 0.07, 0.005)),
                           Segment("sphere", "head", radius=0.028, offset=(0.0, 0.075, 0.098),
                                   visual_only=True)),
                 **_NECK)
    left_leg, right_leg = _leg("left"), _leg("right")
    left_arm, right_arm = _arm("left"), _arm("right")
    by_name = {j.name: j for j in
               [pelvis, spine, chest, upper_chest, neck, head, *left_leg, *right_leg,
                *left_arm, *right_arm]}
    return tuple(by_name[n] for n in JOINT_NAMES)


#: The 24 joints in SMPL order. The first 22 are HumanML3D's joints in HumanML3D's order.
JOINT_NAMES: tuple[str, ...] = (
    "pelvis", "left_hip", "right_hip", "spine", "left_knee", "right_knee", "chest",
    "left_ankle", "right_ankle", "upper_chest", "left_toes", "right_toes", "neck",
    "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow", "left_wrist", "right_wrist", "left_fingers", "right_fingers",
)


@dataclass(frozen=True)
class Skeleton:
    """Read-only view of the joint table with the derived quantities everything uses."""

    joints: tuple[Joint, ...]

    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @cached_property
    def index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    @cached_property
    def parents(self) -> tuple[int, ...]:
        """Parent index per joint, -1 for the root."""
        return tuple(-1 if j.parent is None else self.index[j.parent] for j in self.joints)

    @cached_property
    def children(self) -> dict[str, tuple[str, ...]]:
        out: dict[str, list[str]] = {n: [] for n in self.names}
        for j in self.joints:
            if j.parent is not None:
                out[j.parent].append(j.name)
        return {k: tuple(v) for k, v in out.items()}

    @cached_property
    def rest_agent(self) -> np.ndarray:
        """(24, 3) rest joint positions, agent frame, metres, SMPL template origin."""
        return np.array([j.rest for j in self.joints], dtype=float)

    @cached_property
    def ground_height_agent(self) -> float:
        """Agent-frame Y of the sole plane in the rest template (metres)."""
        return _GROUND_Y

    @cached_property
    def total_mass(self) -> float:
        return float(sum(j.mass for j in self.joints))

    def joint(self, name: str) -> Joint:
        try:
            return self.joints[self.index[name]]
        except KeyError:
            raise KeyError(f"unknown joint {name!r}; joints are: {', '.join(self.names)}") from None

    def parent_index(self, name: str) -> int:
        """Index of joint ``name``'s parent; the pelvis (the root) has none."""
        parent = self.joint(name).parent
        if parent is None:
            raise ValueError(f"{name} is the root joint and has no parent")
        return self.index[parent]

    def part_joints(self, part: str) -> tuple[str, ...]:
        """Joints of a body part, proximal to distal."""
        if part not in BODY_PART_ORDER:
            raise KeyError(f"unknown body part {part!r}; parts are: {', '.join(BODY_PART_ORDER)}")
        return tuple(j.name for j in self.joints if j.part == part)

    def chain(self, start: str, end: str) -> tuple[str, ...]:
        """Joints from ``start`` down to ``end`` (both included); ``start`` must be an ancestor."""
        path = [end]
        while path[-1] != start:
            parent = self.joint(path[-1]).parent
            if parent is None:
                raise ValueError(f"{start!r} is not an ancestor of {end!r}")
            path.append(parent)
        return tuple(reversed(path))

    def landmark_agent(self, name: str) -> np.ndarray:
        """Rest position of a joint or an end site, agent frame (metres)."""
        if name in self.index:
            return self.rest_agent[self.index[name]]
        if name in END_SITES:
            return np.array(END_SITES[name], dtype=float)
        raise KeyError(f"unknown landmark {name!r}")

    def bone_end(self, name: str) -> str:
        """The landmark a joint's bone points to (for roll axes and labels).

        The single child, or for leaves the end site; the pelvis points to the spine and the
        upper chest to the neck.
        """
        kids = self.children[name]
        if name == "pelvis":
            return "spine"
        if name == "upper_chest":
            return "neck"
        if len(kids) == 1:
            return kids[0]
        tip = {"head": "head_top", "left_toes": "left_toes_tip", "right_toes": "right_toes_tip",
               "left_fingers": "left_fingers_tip", "right_fingers": "right_fingers_tip"}
        return tip[name]


SKELETON = Skeleton(_table())
