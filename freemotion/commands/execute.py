"""Execute pose commands on the humanoid and report what happened.

:class:`Poser` holds the current pose and the camera's orbit angle; :meth:`Poser.execute` runs
one command on a copy of the pose, commits it only when the command succeeds, and returns a
:class:`CommandReport` (requested vs reached targets in the agent frame, residual, joints that
moved, hinges that hit a range limit, and where the pose meets the ground and the scene: a
:class:`~freemotion.commands.grounding.GroundReport`) whose :meth:`~CommandReport.to_text` is
fed back to the animator.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.frames import (
    agent_to_mj,
    mj_to_agent,
    quat_wxyz_to_xyzw,
    quat_xyzw_to_wxyz,
)
from freemotion.body.ik import PositionIK, Target, hinges_of
from freemotion.body.kinematics import KinematicModel
from freemotion.body.mjcf import ModelParts
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON
from freemotion.commands import catalog
from freemotion.commands.errors import CommandError
from freemotion.commands.grounding import Grounder, GroundReport
from freemotion.commands.types import (
    CameraRotation,
    Command,
    CommandKind,
    EndEffectorMovement,
    JointMovement,
    JointRoll,
    PelvisWithoutSupport,
    PelvisWithSupport,
)

#: A target is "reached" when the residual is at most this (metres).
REACHED_TOLERANCE_M = 1e-3


@dataclass
class CommandReport:
    """What a command did. Positions are agent-frame metres; angles degrees."""

    kind: CommandKind
    requested: dict[str, list[float]] = field(default_factory=dict)
    reached: dict[str, list[float]] = field(default_factory=dict)
    residual_m: float = 0.0
    reachable: bool = True
    moved_joints: list[str] = field(default_factory=list)
    limits_hit: list[str] = field(default_factory=list)
    roll_requested_deg: float | None = None
    roll_achieved_deg: float | None = None
    camera_yaw_deg: float | None = None
    iterations: int = 0
    ground: GroundReport | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    def to_text(self, grounded: bool = True) -> str:
        """A short feedback paragraph for the MLLM; ``grounded`` adds what :attr:`ground`
        says (without it the text is the feedback of runs recorded before grounding)."""
        text = self._plain_text()
        extra = self.ground.to_text() if grounded and self.ground is not None else ""
        return f"{text} {extra}" if extra else text

    def _plain_text(self) -> str:
        name = catalog.NAMES[self.kind]
        lines = [f"{name} executed."]
        for j, target in self.requested.items():
            got = self.reached[j]
            lines.append(f"{j}: target [{', '.join(f'{v:.3f}' for v in target)}], reached "
                         f"[{', '.join(f'{v:.3f}' for v in got)}].")
        if self.requested and not self.reachable:
            lines.append(f"The target could not be reached exactly: the closest reachable point is "
                         f"{self.residual_m:.3f} m away.")
        if self.roll_requested_deg is not None:
            lines.append(f"Rolled {self.roll_achieved_deg:.1f} of {self.roll_requested_deg:.1f} "
                         "degrees.")
        if self.camera_yaw_deg is not None:
            lines.append(f"The camera is now rotated {self.camera_yaw_deg:.0f} degrees clockwise "
                         "from its starting view.")
        if self.limits_hit:
            lines.append("These joints reached the end of their range: "
                         + ", ".join(sorted({h.split('.')[0] for h in self.limits_hit})) + ".")
        if self.kind != "camera_rotation" and not self.moved_joints:
            lines.append("No joint moved.")
        return " ".join(lines)


def _twist_deg(delta: np.ndarray, axis: np.ndarray) -> float:
    """Twist angle (degrees) of a rotation matrix about a unit axis (swing-twist split)."""
    x, y, z, w = Rotation.from_matrix(delta).as_quat()
    return float(np.degrees(2.0 * np.arctan2(np.dot([x, y, z], axis), w)))


class Poser:
    """The humanoid being posed: current pose, camera orbit angle and the command executor."""

    def __init__(self, pose: Pose | None = None, km: KinematicModel | None = None, *,
                 scene: ModelParts | None = None, grounding: bool = True,
                 range_scaled_ik: bool = True):
        self.km = km or KinematicModel()
        # Off: the IK of sessions recorded before it was range-scaled (they replay exactly).
        self.ik = PositionIK(self.km, range_scaled=range_scaled_ik)
        self.pose = (pose or Pose.standing()).copy()
        #: Accumulated camera orbit, degrees clockwise seen from above.
        self.camera_yaw_deg = 0.0
        self._scene = scene
        self._grounding = grounding
        self._grounder: Grounder | None = None

    def ground_report(self, after: Pose, before: Pose | None = None,
                      support: tuple[str, ...] = ()) -> GroundReport:
        """Where ``after`` meets the ground and the scene (see
        :meth:`~freemotion.commands.grounding.Grounder.report`)."""
        if self._grounder is None:
            self._grounder = Grounder(self._scene)
        return self._grounder.report(after, before, support)

    # --- helpers ------------------------------------------------------------------------
    def joint_positions_agent(self) -> np.ndarray:
        return self.km.joint_positions_agent(self.pose)

    def _positions(self, pose: Pose) -> np.ndarray:
        return self.km.joint_positions(pose)

    def _moved(self, before: Pose, after: Pose) -> list[str]:
        out = []
        if np.linalg.norm(after.root_pos - before.root_pos) > 1e-9 or abs(
                abs(np.dot(after.root_quat, before.root_quat)) - 1) > 1e-12:
            out.append("pelvis")
        diff = np.abs(after.angles - before.angles).max(axis=1) > 1e-9
        out.extend(SKELETON.joints[i + 1].name for i in np.flatnonzero(diff))
        return out

    def _target_report(self, kind: CommandKind, targets: list[Target], result_pose: Pose,
                       iterations: int, limited: list[str], before: Pose) -> CommandReport:
        pos = self._positions(result_pose)
        requested = {t.joint: mj_to_agent(t.position).round(6).tolist() for t in targets}
        reached = {t.joint: mj_to_agent(pos[SKELETON.index[t.joint]]).round(6).tolist()
                   for t in targets}
        residual = max(float(np.linalg.norm(pos[SKELETON.index[t.joint]] - t.position))
                       for t in targets)
        return CommandReport(kind, requested, reached, residual, residual <= REACHED_TOLERANCE_M,
                             self._moved(before, result_pose), limited, iterations=iterations)

    # --- execution ----------------------------------------------------------------------
    def execute(self, command: Command) -> CommandReport:
        """Run ``command``; the pose changes only if it succeeds."""
        before = self.pose.copy()
        if isinstance(command, CameraRotation):
            self.camera_yaw_deg = float((self.camera_yaw_deg + command.degrees) % 360.0)
            return CommandReport("camera_rotation", camera_yaw_deg=self.camera_yaw_deg)
        if isinstance(command, (JointMovement, EndEffectorMovement)):
            report, pose = self._move(command, before)
        elif isinstance(command, (PelvisWithSupport, PelvisWithoutSupport)):
            report, pose = self._pelvis(command, before)
        elif isinstance(command, JointRoll):
            report, pose = self._roll(command, before)
        else:  # pragma: no cover - the union is closed
            raise CommandError(f"unknown command {command!r}")
        if pose.limit_violations(tol=1e-7):
            raise CommandError("internal error: the command would leave the joint ranges")
        if self._grounding:
            support = command.support if isinstance(command, PelvisWithSupport) else ()
            report.ground = self.ground_report(pose, before, support)
        self.pose = pose
        return report

    def _move(self, command: JointMovement | EndEffectorMovement,
              before: Pose) -> tuple[CommandReport, Pose]:
        if isinstance(command, JointMovement):
            joint = command.joint
            parent = SKELETON.joint(joint).parent
            if parent is None or parent == "pelvis":
                raise CommandError(f"{joint} cannot be moved by rotating its parent")
            chain: tuple[str, ...] = (parent,)
        else:
            joint = command.effector
            root = catalog.EFFECTOR_CHAIN_ROOT.get(joint)
            if root is None:
                raise CommandError(f"{joint!r} is not an end effector; end effectors are: "
                                   f"{', '.join(catalog.EFFECTOR_CHAIN_ROOT)}")
            chain = SKELETON.chain(root, joint)[:-1]
        start = self._positions(before)[SKELETON.index[joint]]
        target = Target(joint, start + agent_to_mj(np.asarray(command.movement)))
        res = self.ik.solve(before, [target], hinges_of(chain))
        return self._target_report(command.kind, [target], res.pose, res.iterations, res.limited,
                                   before), res.pose

    def _pelvis(self, command: PelvisWithSupport | PelvisWithoutSupport,
                before: Pose) -> tuple[CommandReport, Pose]:
        pos0 = self._positions(before)
        rot0 = self.km.body_rotations(before)
        pose = before.copy()
        delta = Rotation.from_rotvec(agent_to_mj(np.radians(command.rotation)))
        root = Rotation.from_quat(quat_wxyz_to_xyzw(pose.root_quat))
        pose.root_quat = quat_xyzw_to_wxyz((delta * root).as_quat())
        pose.root_pos = pose.root_pos + agent_to_mj(np.asarray(command.movement))
        if isinstance(command, PelvisWithoutSupport):
            rep = CommandReport(command.kind, moved_joints=self._moved(before, pose))
            p = mj_to_agent(pose.root_pos).round(6).tolist()
            rep.requested = {"pelvis": p}
            rep.reached = {"pelvis": p}
            return rep, pose
        targets = [Target(s, pos0[SKELETON.index[s]].copy()) for s in command.support]
        hinges: list[tuple[int, int]] = []
        for s in command.support:
            hinges += hinges_of(SKELETON.chain(catalog.SUPPORT_CHAIN_ROOT[s], s)[:-1])
        # Several support points of one limb share its hinges (ankle + toes: a flat foot).
        res = self.ik.solve(pose, targets, list(dict.fromkeys(hinges)))
        pose = res.pose
        limited = list(res.limited)
        # Keep each supporting foot's (or toe's) orientation: a planted foot stays flat.
        for s in command.support:
            if s.endswith(("_ankle", "_toes")):
                limited += self._restore_world_rotation(pose, s, rot0[SKELETON.index[s]])
        return self._target_report(command.kind, targets, pose, res.iterations, limited,
                                   before), pose

    def _restore_world_rotation(self, pose: Pose, joint: str, world: np.ndarray) -> list[str]:
        """Set ``joint``'s hinges so its body has world rotation ``world`` (clamped)."""
        rots = self.km.body_rotations(pose)
        parent = SKELETON.parent_index(joint)
        local = rots[parent].T @ world
        return self._set_local(pose, joint, local)

    def _set_local(self, pose: Pose, joint: str, local: np.ndarray) -> list[str]:
        row = SKELETON.index[joint] - 1
        order = SKELETON.joint(joint).hinge_order
        angles = Rotation.from_matrix(local).as_euler(order.upper())
        clipped = np.clip(angles, HINGE_LO[row], HINGE_HI[row])
        pose.angles[row] = clipped
        return [f"{joint}.{order[k]}" for k in np.flatnonzero(np.abs(clipped - angles) > 1e-9)]

    def _roll(self, command: JointRoll, before: Pose) -> tuple[CommandReport, Pose]:
        joint = command.joint
        i = SKELETON.index[joint]
        km = self.km
        km.set_pose(before)
        rots = km.body_rotations()
        start = km.data.xpos[km.layout.body_ids[i]].copy()
        end_name = SKELETON.bone_end(joint)
        end = (km.data.xpos[km.layout.body_ids[SKELETON.index[end_name]]]
               if end_name in SKELETON.index else km.site_position(end_name))
        axis = (end - start) / np.linalg.norm(end - start)
        spin = Rotation.from_rotvec(np.radians(command.degrees) * axis).as_matrix()
        pose = before.copy()
        parent = SKELETON.parent_index(joint)
        limited = self._set_local(pose, joint, rots[parent].T @ spin @ rots[i])
        achieved = _twist_deg(km.body_rotations(pose)[i] @ rots[i].T, axis)
        rep = CommandReport(command.kind, moved_joints=self._moved(before, pose),
                            limits_hit=limited, roll_requested_deg=command.degrees,
                            roll_achieved_deg=achieved)
        rep.reachable = abs(achieved - command.degrees) < 0.5
        return rep, pose
