"""Target poses of the builtin planner, built from a few anatomical angles.

A :class:`Posture` is a dict of angles in degrees with readable names (``hip_l`` = left thigh
forward, ``knee_r`` = right knee bend …, see :data:`PARAMS`) plus how the body is placed:
``anchor`` keeps one foot's ankle where it was in the previous keyframe (no sliding),
``advance``/``side`` move the pelvis (m, along the heading / to its left) when no foot is
anchored, ``lift`` raises the lowest point of the body above the ground (m, airborne), ``yaw``
turns the body to the left (deg) and ``pitch`` tilts it forward (deg, negative = backward).

Angles are applied as rotations about the axes of the body's heading frame, proximal joints
first, then converted to the joint's hinge angles and clamped to its range (so every target is
a pose the commands can reach). Feet are set level (pitched by ``ankle_*``, toes up positive)
unless ``feet_follow`` is set.

Scene tasks (stepping stones, human-scene contacts) add ``place``: absolute targets in the agent
frame for named joints. ``pelvis`` or ``head`` (or the head's centre, :data:`BODY_POINTS`)
moves the whole body there (the pelvis wins when both are given); ``left_ankle``/``right_ankle``
and ``right_fingers``/``left_fingers`` (or a fingertip, :data:`BODY_POINTS`) are then reached by
position IK on the limb (hip and knee; shoulder, elbow and wrist), the feet kept level.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.frames import (
    GRAVITY,
    agent_to_mj,
    mj_to_agent,
    quat_xyzw_to_wxyz,
    rotmat_agent_to_mj,
)
from freemotion.body.ik import PositionIK, Target, hinges_of
from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON

#: Joints (or body points, :data:`BODY_POINTS`) ``Posture.place`` can put the whole body at
#: (first given wins).
ROOT_PLACED = ("pelvis", "head", "head_centre")
#: Limb end joints ``Posture.place`` reaches by IK, with the joints whose hinges move.
LIMB_PLACED: dict[str, tuple[str, ...]] = {
    "left_ankle": ("left_hip", "left_knee"),
    "right_ankle": ("right_hip", "right_knee"),
    "left_fingers": ("left_shoulder", "left_elbow", "left_wrist"),
    "right_fingers": ("right_shoulder", "right_elbow", "right_wrist"),
}
#: Placed points that are not a joint's origin: the joint whose body carries each, and which
#: point. A fingertip is the centre of the end sphere of the fingers' capsule
#: (:meth:`~freemotion.body.kinematics.KinematicModel.capsule_end`): a hand touching a point
#: from above is placed one capsule radius over it (the fingers' joint on the point put the
#: fingers into the object under it). The head's centre is its sphere's
#: (:meth:`~freemotion.body.kinematics.KinematicModel.sphere`): a head resting on a point has
#: it under that centre (the head's joint is 7 cm from it, toward the crown).
BODY_POINTS: dict[str, tuple[str, str]] = {"left_fingertip": ("left_fingers", "tip"),
                                           "right_fingertip": ("right_fingers", "tip"),
                                           "head_centre": ("head", "centre")}
#: … a body point on a limb is reached by its joint's chain.
LIMB_PLACED.update({p: LIMB_PLACED[j] for p, (j, _) in BODY_POINTS.items() if j in LIMB_PLACED})

#: Posture angles (degrees) and what positive values mean.
PARAMS: dict[str, str] = {
    "spine": "torso leans forward", "spine_side": "torso leans to its left",
    "spine_twist": "torso turns to its left", "chest": "upper torso leans forward",
    "neck": "head bends down", "neck_turn": "head turns to its left",
    "neck_side": "head tilts to its left",
    "hip_l": "left thigh swings forward", "hip_r": "right thigh swings forward",
    "hip_out_l": "left leg spreads outward", "hip_out_r": "right leg spreads outward",
    "knee_l": "left knee bends", "knee_r": "right knee bends",
    "ankle_l": "left toes point up", "ankle_r": "right toes point up",
    "sh_l": "left arm swings forward and up", "sh_r": "right arm swings forward and up",
    "sh_out_l": "left arm rises sideways", "sh_out_r": "right arm rises sideways",
    "elb_l": "left elbow bends", "elb_r": "right elbow bends",
}


@dataclass(frozen=True)
class Posture:
    """Angles (see :data:`PARAMS`) and placement of one planned keyframe."""

    angles: dict[str, float] = field(default_factory=dict)
    anchor: str | None = "left"  # "left" / "right" ankle stays put; None: move by advance/side
    advance: float = 0.0
    side: float = 0.0
    lift: float = 0.0
    yaw: float = 0.0
    pitch: float = 0.0
    feet_follow: bool = False
    #: ``((joint, (x, y, z)), …)``: absolute agent-frame targets (m), see the module docstring.
    place: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    #: the angles rest the body on a surface (seated, lying): the planner's sampled variants
    #: keep them as they are (varied by a few degrees, the thighs sank into a seat)
    exact: bool = False
    #: in flight (no foot on the ground): the pelvis goes where a thrown body would be, on the
    #: ballistic arc from the keyframe before the flight to the one after it
    #: (:func:`ballistic_flights`); ``advance`` and ``lift`` only place it until then
    flight: bool = False

    def get(self, name: str) -> float:
        return float(self.angles.get(name, 0.0))


def ballistic_flights(postures: Sequence[Posture], intervals_s: Sequence[float],
                      poses: list[Pose], start: Pose) -> None:
    """Put the pelvis of every run of ``flight`` keyframes on the arc a thrown body takes from
    the keyframe before the run (the take-off; ``start`` before the first keyframe) to the one
    after it (the landing): constant horizontal velocity and :data:`GRAVITY` (m/s²) downward
    over the keyframes' times (s). In place. A flight the clip ends in is left as built.

    The smooth interpolation's root is that arc between take-off and landing plus a
    correction through the airborne keyframes; on the arc, the correction is zero and the
    pelvis does not brake in mid-air (the run's apex below its push-off read jitter 301, 254
    on the arc: bench/results/2026-12-24-ballistic-run.md)."""
    times = np.concatenate([[0.0], np.cumsum(intervals_s)])  # times[k + 1]: keyframe k
    chain = [start, *poses]
    k, n = 0, len(postures)
    while k < n:
        if not postures[k].flight:
            k += 1
            continue
        end = k
        while end < n and postures[end].flight:
            end += 1
        if end < n:  # keyframe ``end`` lands
            p0, p1 = chain[k].root_pos, chain[end + 1].root_pos
            t0, span = times[k], times[end + 1] - times[k]
            for m in range(k, end):
                u = times[m + 1] - t0
                arc = p0 + (p1 - p0) * (u / span)
                arc[2] += 0.5 * GRAVITY * u * (span - u)
                poses[m].root_pos = arc
        k = end


def takeoff_velocity(km: KinematicModel, before: Pose, takeoff: Pose,
                     interval_s: float) -> np.ndarray:
    """(2,) horizontal velocity (m/s, MuJoCo world x, y) of the centre of mass from ``before``
    to the take-off keyframe ``takeoff``, ``interval_s`` later: what a body keeps through its
    flight. No force acts along the ground in the air, so the planner carries it through a
    flight's keyframes and into the landing (:meth:`PostureBuilder.carry`; a run's slowing
    steps used to lose half their speed at take-off, and the tracked body, which cannot, flew
    on past the reference). The centre of mass, not the pelvis: a crouch's pelvis sits back
    behind the feet and comes forward over them as the legs extend, the body's mass does not."""
    return (km.center_of_mass(takeoff)[:2] - km.center_of_mass(before)[:2]) / interval_s


def _axis_rot(axis_agent: np.ndarray, deg: float) -> np.ndarray:
    """World rotation (MuJoCo frame) by ``deg`` about an agent-frame axis."""
    return Rotation.from_rotvec(np.radians(deg) * agent_to_mj(axis_agent)).as_matrix()


class PostureBuilder:
    """Turns postures into poses (one :class:`KinematicModel` reused)."""

    def __init__(self, km: KinematicModel | None = None):
        self.km = km or KinematicModel()
        self.ik = PositionIK(self.km)
        #: each body point's offset in its joint's body frame (m), read from the model once
        self._offsets = {name: (self.km.capsule_end(j) if which == "tip" else self.km.sphere(j))[0]
                         for name, (j, which) in BODY_POINTS.items()}

    def _set_world(self, pose: Pose, joint: str, world: np.ndarray) -> None:
        rots = self.km.body_rotations(pose)
        parent = SKELETON.index[SKELETON.joint(joint).parent]  # type: ignore[index]
        local = rots[parent].T @ world
        row = SKELETON.index[joint] - 1
        order = SKELETON.joint(joint).hinge_order
        angles = Rotation.from_matrix(local).as_euler(order.upper())
        pose.angles[row] = np.clip(angles, HINGE_LO[row], HINGE_HI[row])

    def _rotate(self, pose: Pose, joint: str, axis_agent: np.ndarray, deg: float) -> None:
        if abs(deg) < 1e-9:
            return
        world = self.km.body_rotations(pose)[SKELETON.index[joint]]
        self._set_world(pose, joint, _axis_rot(axis_agent, deg) @ world)

    def build(self, posture: Posture, prev: Pose, heading_deg: float) -> Pose:
        """The pose of ``posture`` following ``prev`` (whose heading is ``heading_deg``, deg
        to the left of +Z); the new heading is ``heading_deg + posture.yaw``."""
        a = posture.get
        heading = heading_deg + posture.yaw
        yaw_r = Rotation.from_rotvec(np.radians(heading) * np.array([0.0, 1.0, 0.0]))
        lateral = yaw_r.apply([1.0, 0.0, 0.0])  # the body's left
        forward = yaw_r.apply([0.0, 0.0, 1.0])
        up = np.array([0.0, 1.0, 0.0])
        pose = Pose.standing()
        root_agent = (Rotation.from_rotvec(np.radians(posture.pitch) * lateral) * yaw_r)
        root_mj = rotmat_agent_to_mj(root_agent.as_matrix())
        pose.root_quat = quat_xyzw_to_wxyz(Rotation.from_matrix(root_mj).as_quat())
        if posture.pitch:
            pitch_r = Rotation.from_rotvec(np.radians(posture.pitch) * lateral)
            lateral, forward, up = (pitch_r.apply(v) for v in (lateral, forward, up))
        self._rotate(pose, "spine", up, a("spine_twist"))
        self._rotate(pose, "spine", forward, -a("spine_side"))
        self._rotate(pose, "spine", lateral, a("spine"))
        self._rotate(pose, "chest", lateral, a("chest"))
        self._rotate(pose, "neck", up, a("neck_turn"))
        self._rotate(pose, "neck", forward, -a("neck_side"))
        self._rotate(pose, "neck", lateral, a("neck"))
        for s, sign in (("l", 1.0), ("r", -1.0)):
            side = "left" if s == "l" else "right"
            self._rotate(pose, f"{side}_hip", forward, sign * a(f"hip_out_{s}"))
            self._rotate(pose, f"{side}_hip", lateral, -a(f"hip_{s}"))
            self._rotate(pose, f"{side}_knee", lateral, a(f"knee_{s}"))
            if not posture.feet_follow:
                level = rotmat_agent_to_mj(yaw_r.as_matrix())
                self._set_world(pose, f"{side}_ankle", _axis_rot(lateral, -a(f"ankle_{s}")) @ level)
            self._rotate(pose, f"{side}_shoulder", forward, sign * a(f"sh_out_{s}"))
            self._rotate(pose, f"{side}_shoulder", lateral, -a(f"sh_{s}"))
            self._bend_elbow(pose, side, a(f"elb_{s}"), forward, up)
        self._place(pose, posture, prev, forward, lateral)
        if posture.place:
            self._place_absolute(pose, posture, rotmat_agent_to_mj(yaw_r.as_matrix()), lateral)
        return pose

    def carry(self, pose: Pose, prev: Pose, velocity: np.ndarray, interval_s: float) -> None:
        """Move ``pose`` along the ground so that its centre of mass is ``velocity`` (m/s,
        world x, y) times ``interval_s`` (s) past ``prev``'s: a body in flight. In place."""
        want = self.km.center_of_mass(prev)[:2] + velocity * interval_s
        pose.root_pos[:2] += want - self.km.center_of_mass(pose)[:2]

    def _place_absolute(self, pose: Pose, posture: Posture, level: np.ndarray,
                        lateral: np.ndarray) -> None:
        targets = {j: np.asarray(p, dtype=float) for j, p in posture.place}
        root = next((j for j in ROOT_PLACED if j in targets), None)
        if root is not None:
            body, offset = self._point(root)
            have = mj_to_agent(self.km.body_point(body, np.zeros(3) if offset is None
                                                  else offset, pose))
            delta = targets[root] - have
            pose.root_pos += agent_to_mj(np.where(np.isnan(delta), 0.0, delta))  # NaN: keep
        for joint, chain in LIMB_PLACED.items():
            if joint not in targets:
                continue
            body, offset = self._point(joint)
            result = self.ik.solve(pose, [Target(body, agent_to_mj(targets[joint]), offset)],
                                   hinges_of(chain))
            pose.angles[:] = result.pose.angles
            if joint.endswith("_ankle") and not posture.feet_follow:
                side = joint.split("_")[0]
                self._set_world(pose, joint, _axis_rot(lateral, -posture.get(
                    f"ankle_{side[0]}")) @ level)

    def _point(self, name: str) -> tuple[str, np.ndarray | None]:
        """The joint whose body carries placed point ``name`` and the point in that body's
        frame (m; None: the joint's origin)."""
        if name not in BODY_POINTS:
            return name, None
        return BODY_POINTS[name][0], self._offsets[name]

    def _bend_elbow(self, pose: Pose, side: str, deg: float, forward: np.ndarray,
                    up: np.ndarray) -> None:
        if abs(deg) < 1e-9:
            return
        pos = self.km.joint_positions_agent(pose)
        upper = pos[SKELETON.index[f"{side}_elbow"]] - pos[SKELETON.index[f"{side}_shoulder"]]
        upper /= np.linalg.norm(upper)
        along = float(upper @ forward)
        # Bend toward the front of the upper arm; an arm raised far forward or swung far back
        # bends toward up or down instead, with the sign that keeps the same bending side (an
        # unsigned "up" bent a far-back arm's elbow backwards, into its range limit: straight).
        toward = forward if abs(along) < 0.7 else np.sign(along) * up
        axis = np.cross(upper, toward)
        axis /= np.linalg.norm(axis)
        self._rotate(pose, f"{side}_elbow", axis, deg)

    def _place(self, pose: Pose, posture: Posture, prev: Pose, forward: np.ndarray,
               lateral: np.ndarray) -> None:
        km = self.km
        if posture.anchor is not None:
            j = SKELETON.index[f"{posture.anchor}_ankle"]
            want = km.joint_positions(prev)[j]
            have = km.joint_positions(pose)[j]
            pose.root_pos[:2] += (want - have)[:2]
        else:
            flat_fwd = agent_to_mj(forward)
            flat_left = agent_to_mj(lateral)
            pose.root_pos[:2] = (prev.root_pos[:2] + posture.advance * flat_fwd[:2]
                                 + posture.side * flat_left[:2])
        pose.root_pos[2] -= km.lowest_point(pose) - posture.lift
