"""Forward kinematics of a :class:`~freemotion.body.pose.Pose`, computed by MuJoCo.

:class:`KinematicModel` owns one ``MjModel``/``MjData`` of the humanoid (no actuators, no scene)
and the index maps between poses and ``qpos``. It is the single place where a pose becomes joint
positions; IK, rendering, exports and metrics all call it.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from freemotion.body.frames import mj_to_agent  # noqa: E402
from freemotion.body.mjcf import ROOT_JOINT, humanoid_xml  # noqa: E402
from freemotion.body.pose import Pose  # noqa: E402
from freemotion.body.skeleton import SKELETON, Skeleton  # noqa: E402


class QposLayout:
    """Maps between :class:`Pose` and a model's ``qpos``/``qvel`` for the humanoid's joints.

    Works for any model that contains the humanoid (a scene may add other joints)."""

    def __init__(self, model: mujoco.MjModel, skeleton: Skeleton = SKELETON):
        self.skeleton = skeleton
        root = model.joint(ROOT_JOINT)
        self.root_qpos = int(root.qposadr[0])
        self.root_dof = int(root.dofadr[0])
        adr = np.zeros((len(skeleton.joints) - 1, 3), dtype=int)
        dof = np.zeros_like(adr)
        for i, j in enumerate(skeleton.joints[1:]):
            for k, axis in enumerate(j.hinge_order):
                jid = model.joint(f"{j.name}_{axis}")
                adr[i, k] = int(jid.qposadr[0])
                dof[i, k] = int(jid.dofadr[0])
        self.hinge_qpos = adr
        self.hinge_dof = dof
        self.body_ids = np.array([model.body(n).id for n in skeleton.names])

    def pose_to_qpos(self, pose: Pose, qpos: np.ndarray) -> None:
        """Write ``pose`` into ``qpos`` in place."""
        qpos[self.root_qpos:self.root_qpos + 3] = pose.root_pos
        qpos[self.root_qpos + 3:self.root_qpos + 7] = pose.root_quat
        qpos[self.hinge_qpos] = pose.angles

    def qpos_to_pose(self, qpos: np.ndarray) -> Pose:
        return Pose(qpos[self.root_qpos:self.root_qpos + 3].copy(),
                    qpos[self.root_qpos + 3:self.root_qpos + 7].copy(),
                    qpos[self.hinge_qpos].copy())


class KinematicModel:
    """The humanoid alone, for forward kinematics and Jacobians (MuJoCo frame, metres)."""

    def __init__(self, skeleton: Skeleton = SKELETON):
        self.skeleton = skeleton
        self.model = mujoco.MjModel.from_xml_string(
            humanoid_xml(actuators=False, skeleton=skeleton))
        self.data = mujoco.MjData(self.model)
        self.layout = QposLayout(self.model, skeleton)
        self._pose: Pose | None = None

    def set_pose(self, pose: Pose) -> None:
        """Load a pose and run forward kinematics."""
        self.layout.pose_to_qpos(pose, self.data.qpos)
        mujoco.mj_kinematics(self.model, self.data)
        self._pose = pose

    def joint_positions(self, pose: Pose | None = None) -> np.ndarray:
        """(24, 3) joint positions in the MuJoCo world frame for ``pose`` (or the loaded one)."""
        if pose is not None:
            self.set_pose(pose)
        return self.data.xpos[self.layout.body_ids].copy()

    def joint_positions_agent(self, pose: Pose | None = None) -> np.ndarray:
        """(24, 3) joint positions in the agent frame (+Y up, +Z initial forward, +X left)."""
        return mj_to_agent(self.joint_positions(pose))

    def body_rotations(self, pose: Pose | None = None) -> np.ndarray:
        """(24, 3, 3) world rotation of each joint's body, MuJoCo frame."""
        if pose is not None:
            self.set_pose(pose)
        return self.data.xmat[self.layout.body_ids].reshape(-1, 3, 3).copy()

    def center_of_mass(self, pose: Pose | None = None) -> np.ndarray:
        """(3,) the whole body's centre of mass in the MuJoCo world frame (m)."""
        if pose is not None:
            self.set_pose(pose)
        mujoco.mj_comPos(self.model, self.data)
        return self.data.subtree_com[self.layout.body_ids[0]].copy()

    def site_position(self, name: str) -> np.ndarray:
        """World position of a site (a joint or an end site such as ``left_toes_tip``)."""
        return self.data.site(name).xpos.copy()

    def _geom_on(self, joint: str, kind: mujoco.mjtGeom) -> int:
        """The first colliding geom of type ``kind`` on ``joint``'s body."""
        m = self.model
        body = self.layout.body_ids[self.skeleton.index[joint]]
        geoms = colliding_geoms(m)
        found = [int(g) for g in geoms[m.geom_bodyid[geoms] == body] if m.geom_type[g] == kind]
        if not found:
            raise ValueError(f"the body of joint {joint!r} has no {kind.name[7:].lower()}")
        return found[0]

    def capsule_end(self, joint: str) -> tuple[np.ndarray, float]:
        """The far end of the capsule on ``joint``'s body (the end away from the joint: a
        fingertip): its end sphere's centre in the body's own frame (m) and its radius (m).
        The skin there is one radius beyond the centre."""
        m = self.model
        g = self._geom_on(joint, mujoco.mjtGeom.mjGEOM_CAPSULE)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.geom_quat[g])
        axis = rot.reshape(3, 3)[:, 2] * m.geom_size[g, 1]
        ends = (m.geom_pos[g] + axis, m.geom_pos[g] - axis)
        return max(ends, key=lambda e: float(np.linalg.norm(e))).copy(), float(m.geom_size[g, 0])

    def sphere(self, joint: str) -> tuple[np.ndarray, float]:
        """The sphere on ``joint``'s body (the head's): its centre in the body's own frame (m)
        and its radius (m)."""
        g = self._geom_on(joint, mujoco.mjtGeom.mjGEOM_SPHERE)
        return self.model.geom_pos[g].copy(), float(self.model.geom_size[g, 0])

    def body_point(self, joint: str, offset: np.ndarray, pose: Pose | None = None) -> np.ndarray:
        """World position (m) of the point ``offset`` (m, in ``joint``'s body frame) for
        ``pose`` (or the loaded one)."""
        if pose is not None:
            self.set_pose(pose)
        body = self.layout.body_ids[self.skeleton.index[joint]]
        return self.data.xpos[body] + self.data.xmat[body].reshape(3, 3) @ np.asarray(offset)

    def lowest_point(self, pose: Pose | None = None) -> float:
        """Lowest world z (metres) over all of the humanoid's geometry, exact for its
        capsules, spheres and boxes."""
        if pose is not None:
            self.set_pose(pose)
        return float(lowest_geom_point(self.model, self.data))

    def skin_distance(self, joint: str, point: np.ndarray, pose: Pose | None = None) -> float:
        """Distance (m, 0 when inside) from a world ``point`` to the skin of ``joint``'s
        body: the nearest of its colliding geoms (markers without contact are not skin)."""
        if pose is not None:
            self.set_pose(pose)
        m, d = self.model, self.data
        body = self.layout.body_ids[self.skeleton.index[joint]]
        geoms = colliding_geoms(m)
        geoms = geoms[m.geom_bodyid[geoms] == body]
        if len(geoms) == 0:
            raise ValueError(f"the body of joint {joint!r} has no colliding geom")
        p = np.asarray(point, dtype=float)
        return max(0.0, min(point_geom_distance(p, int(m.geom_type[g]), m.geom_size[g],
                                                d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3))
                            for g in geoms))

    def positions_batch(self, poses: list[Pose]) -> np.ndarray:
        """(T, 24, 3) joint positions for many poses, MuJoCo frame."""
        return np.stack([self.joint_positions(p) for p in poses])


def colliding_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the geoms that collide (``contype`` or ``conaffinity`` set) on bodies other than
    the world."""
    collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    return np.flatnonzero((model.geom_bodyid > 0) & collides)


def geom_lowest_z(model: mujoco.MjModel, data: mujoco.MjData,
                  geom_ids: np.ndarray) -> np.ndarray:
    """(G,) lowest world z (m) of each geom at ``data``'s kinematics: exact for spheres,
    capsules and boxes, an ellipsoid's bounding box, other types' bounding sphere."""
    z = np.empty(len(geom_ids))
    for i, g in enumerate(geom_ids):
        t = int(model.geom_type[g])
        size = model.geom_size[g]
        pos = data.geom_xpos[g]
        mat = data.geom_xmat[g].reshape(3, 3)
        if t == int(mujoco.mjtGeom.mjGEOM_SPHERE):
            z[i] = pos[2] - size[0]
        elif t == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
            z[i] = pos[2] - abs(mat[2, 2]) * size[1] - size[0]
        elif t in (int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)):
            z[i] = pos[2] - float(np.abs(mat[2, :]) @ size[:3])
        else:
            z[i] = pos[2] - model.geom_rbound[g]
    return z


def lowest_geom_point(model: mujoco.MjModel, data: mujoco.MjData,
                      geom_ids: np.ndarray | None = None) -> float:
    """Lowest world z (m) over the given geoms (default: :func:`colliding_geoms`), as
    :func:`geom_lowest_z` gives it per geom."""
    ids = colliding_geoms(model) if geom_ids is None else geom_ids
    return float(geom_lowest_z(model, data, ids).min(initial=np.inf))


def point_geom_distance(point: np.ndarray, geom_type: int, size: np.ndarray, pos: np.ndarray,
                        mat: np.ndarray) -> float:
    """Signed distance (m, negative inside) from a world ``point`` to a sphere, capsule, box
    or cylinder geom with MuJoCo ``size`` at world ``pos`` turned by ``mat`` (3 × 3; a capsule
    or cylinder lies along its local z)."""
    local = mat.T @ (np.asarray(point, dtype=float) - pos)
    if geom_type == int(mujoco.mjtGeom.mjGEOM_SPHERE):
        return float(np.linalg.norm(local) - size[0])
    if geom_type == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
        axial = float(np.clip(local[2], -size[1], size[1]))
        return float(np.linalg.norm(local - np.array([0.0, 0.0, axial])) - size[0])
    if geom_type == int(mujoco.mjtGeom.mjGEOM_BOX):
        q = np.abs(local) - size[:3]
        return float(np.linalg.norm(np.maximum(q, 0.0)) + min(float(q.max()), 0.0))
    if geom_type == int(mujoco.mjtGeom.mjGEOM_CYLINDER):
        q = np.array([float(np.hypot(local[0], local[1])) - size[0], abs(local[2]) - size[1]])
        return float(np.linalg.norm(np.maximum(q, 0.0)) + min(float(q.max()), 0.0))
    raise ValueError(f"no point distance for MuJoCo geom type {geom_type} (sphere, capsule, "
                     "box and cylinder have one)")
