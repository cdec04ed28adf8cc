"""`Simulation`: the humanoid in a scene under PD control, its state, and divergence checks.

Frames: positions and velocities are in the MuJoCo world frame (+Z up) unless a
:class:`BodyState` says otherwise; quaternions are (w, x, y, z); angular velocities rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import mujoco
import numpy as np

from freemotion.body.kinematics import QposLayout
from freemotion.body.mjcf import ModelParts
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.errors import RunError
from freemotion.physics.character import (
    COM_SENSOR,
    COM_VEL_SENSOR,
    CONTROL_HZ,
    SIM_TIMESTEP,
    ActuatorLayout,
    build_model,
    substeps,
)

if TYPE_CHECKING:  # physics knows nothing of motion: a clip only passes through set_from_clip
    from freemotion.motion.clip import Clip
    from freemotion.physics.scene import Scene

#: Any |qvel| above this (m/s or rad/s) is treated as an exploded simulation.
MAX_ABS_QVEL = 200.0
#: A start pose that penetrates the support is lifted to this clearance above it (m).
START_CLEARANCE = 0.002
_LIFT_ITERATIONS = 8
_SUPPORT_NORMAL_Z = 0.5  # cos 60°
#: MuJoCo warnings that mean the state can no longer be trusted.
_FATAL_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                   mujoco.mjtWarning.mjWARN_BADQVEL)


class SimulationDiverged(RunError):
    """The simulation produced a non-finite or absurd state. ``time`` is the simulated time (s)
    and ``frame`` the control step at which it was detected; ``reason`` says what was wrong."""

    def __init__(self, reason: str, *, time: float, frame: int):
        super().__init__(f"simulation diverged at t={time:.3f} s (control step {frame}): {reason}")
        self.reason = reason
        self.time = time
        self.frame = frame


Frame = Literal["world", "heading", "root"]


@dataclass(frozen=True)
class BodyState:
    """Per-body state of the 24 joints' bodies (skeleton order).

    ``pos`` (24, 3) m, ``quat`` (24, 4) w-first, ``lin_vel`` (24, 3) m/s and ``ang_vel`` (24, 3)
    rad/s of each body frame (the frame sits on the joint), all expressed in ``frame``: the world,
    the root's heading frame (origin at the pelvis, z up, x the pelvis' forward axis projected on
    the ground) or the root's full frame (origin and axes of the pelvis body)."""

    pos: np.ndarray
    quat: np.ndarray
    lin_vel: np.ndarray
    ang_vel: np.ndarray
    frame: Frame = "world"

    @property
    def root_height(self) -> float:
        return float(self.pos[0, 2])

    def in_root_frame(self, heading_only: bool = True) -> BodyState:
        """This (world) state expressed in the root's heading frame (``heading_only``) or its
        full frame: positions relative to the pelvis, velocities rotated (not made relative)."""
        if self.frame != "world":
            raise ValueError(f"in_root_frame needs a world-frame state, this one is {self.frame!r}")
        flat = np.empty(9)
        mujoco.mju_quat2Mat(flat, self.quat[0])
        r_root = flat.reshape(3, 3)
        if heading_only:
            fwd = r_root[:, 0]
            yaw = float(np.arctan2(fwd[1], fwd[0]))
            c, s = np.cos(yaw), np.sin(yaw)
            r_root = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        inv = r_root.T
        q_inv = np.empty(4)
        q_frame = np.empty(4)
        mujoco.mju_mat2Quat(q_frame, r_root.ravel())
        mujoco.mju_negQuat(q_inv, q_frame)
        quat = np.empty_like(self.quat)
        for i, q in enumerate(self.quat):
            mujoco.mju_mulQuat(quat[i], q_inv, q)
        return BodyState(pos=(self.pos - self.pos[0]) @ inv.T, quat=quat,
                         lin_vel=self.lin_vel @ inv.T, ang_vel=self.ang_vel @ inv.T,
                         frame="heading" if heading_only else "root")


def body_state(model: mujoco.MjModel, data: mujoco.MjData, body_ids: np.ndarray) -> BodyState:
    """World-frame :class:`BodyState` of the given bodies (needs ``mj_forward``'d data)."""
    vel = np.empty((len(body_ids), 6))
    for k, b in enumerate(body_ids):
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, int(b), vel[k], 0)
    return BodyState(pos=data.xpos[body_ids].copy(), quat=data.xquat[body_ids].copy(),
                     lin_vel=vel[:, 3:].copy(), ang_vel=vel[:, :3].copy())


def clip_qvel(model: mujoco.MjModel, qpos_a: np.ndarray, qpos_b: np.ndarray,
              dt: float) -> np.ndarray:
    """Generalised velocity taking ``qpos_a`` to ``qpos_b`` in ``dt`` seconds
    (``mj_differentiatePos``: root linear and angular velocity, hinge rates)."""
    qvel = np.zeros(model.nv)
    mujoco.mj_differentiatePos(model, qvel, dt, qpos_a, qpos_b)
    return qvel


class Simulation:
    """The humanoid in a scene: MuJoCo model and data, PD control at ``control_hz``.

    ``scene`` is anything with a ``parts()`` method returning :class:`ModelParts` (a
    :class:`~freemotion.physics.scene.Scene`), the parts themselves, or ``None`` (a flat floor).
    """

    def __init__(self, scene: Scene | ModelParts | None = None, *,
                 timestep: float = SIM_TIMESTEP, control_hz: float = CONTROL_HZ):
        if scene is None:
            from freemotion.physics.scene import Scene

            scene = Scene.flat()
        parts = scene if isinstance(scene, ModelParts) else scene.parts()
        self.scene: Scene | None = None if isinstance(scene, ModelParts) else scene
        self.model = build_model(parts, timestep=timestep)
        self.data = mujoco.MjData(self.model)
        self.layout = QposLayout(self.model)
        self.actuators = ActuatorLayout(self.model)
        self.n_substeps = substeps(timestep, control_hz)
        self.control_dt = 1.0 / control_hz
        self.control_step = 0
        self.sensor_pos = np.array([self.model.sensor(f"pos_{n}").adr[0] for n in SKELETON.names])
        self.sensor_com = int(self.model.sensor(COM_SENSOR).adr[0])
        self.sensor_com_vel = int(self.model.sensor(COM_VEL_SENSOR).adr[0])
        # The character's geoms: those of its skeleton bodies (the scene's are on other bodies).
        own = np.isin(self.model.geom_bodyid, self.layout.body_ids)
        #: ids of the character's geoms
        self.body_geoms: tuple[int, ...] = tuple(int(g) for g in np.flatnonzero(own))
        self._body_geom_set = set(self.body_geoms)

    # --- state in ------------------------------------------------------------------------
    def reset(self, pose: Pose | None = None) -> None:
        """Rest the data, put the humanoid in ``pose`` (default standing) at zero velocity and
        set the PD targets to its hinge angles."""
        mujoco.mj_resetData(self.model, self.data)
        self.control_step = 0
        self.set_pose(pose or Pose.standing())

    def set_pose(self, pose: Pose, qvel: np.ndarray | None = None) -> None:
        self.layout.pose_to_qpos(pose, self.data.qpos)
        self.data.qvel[:] = 0.0 if qvel is None else qvel
        self.actuators.targets_to_ctrl(pose.angles, self.data.ctrl)
        mujoco.mj_forward(self.model, self.data)

    def set_from_clip(self, clip: Clip, frame: int) -> None:
        """Pose of ``clip`` at ``frame`` with velocities by finite differences to the next frame
        (the previous one for the last frame); PD targets at the pose."""
        qa = self.qpos_of(clip.pose(frame))
        j = frame + 1 if frame + 1 < clip.num_frames else frame - 1
        if j < 0:
            qvel = np.zeros(self.model.nv)
        else:
            qb = self.qpos_of(clip.pose(j))
            qvel = clip_qvel(self.model, qa, qb, 1.0 / clip.fps) * (1 if j > frame else -1)
        self.set_pose(clip.pose(frame), qvel)

    def ground_lift(self, clearance: float = START_CLEARANCE) -> float:
        """How far (m) the character must rise so that each of its geoms is at least
        ``clearance`` above any support of the scene under it (floor, terrain, stones, a seat: a
        seated pose over a chair is measured against the seat, its feet against the floor); 0
        when it already is. Found with MuJoCo's own collision detection at the current ``qpos``,
        which it leaves as it is."""
        m, d = self.model, self.data
        z = self.layout.root_qpos + 2
        z0 = float(d.qpos[z])
        # Sink the body by the clearance and raise it until nothing penetrates: it then touches
        # its support, and the clearance goes on top (a body already clear needs no lift).
        offset = -clearance
        for _ in range(_LIFT_ITERATIONS):  # a rise can meet an overhang: look again
            d.qpos[z] = z0 + offset
            mujoco.mj_fwdPosition(m, d)
            # Only support from below counts (a contact normal within 60° of vertical): a side
            # overlap, an arm in a chair's backrest, is not undone by rising.
            rise = max((-float(c.dist) / abs(float(c.frame[2])) for c in d.contact[:d.ncon]
                        if c.dist < 0.0 and abs(float(c.frame[2])) >= _SUPPORT_NORMAL_Z
                        and (c.geom1 in self._body_geom_set) != (c.geom2 in self._body_geom_set)),
                       default=0.0)
            if rise <= 0.0:
                break
            offset += rise
        d.qpos[z] = z0
        mujoco.mj_fwdPosition(m, d)
        return max(0.0, offset + clearance)

    def qpos_of(self, pose: Pose) -> np.ndarray:
        q = self.model.qpos0.copy()
        self.layout.pose_to_qpos(pose, q)
        return q

    # --- control -------------------------------------------------------------------------
    def step(self, targets: np.ndarray | None = None) -> None:
        """One control step: set the (23, 3) PD targets (radians; None keeps the current ones)
        and advance ``n_substeps`` simulation steps. Raises :class:`SimulationDiverged`."""
        if targets is not None:
            if not np.all(np.isfinite(targets)):
                raise SimulationDiverged("non-finite PD targets", time=self.data.time,
                                         frame=self.control_step)
            self.actuators.targets_to_ctrl(targets, self.data.ctrl)
        mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
        self.check()
        self.control_step += 1

    def check(self) -> None:
        """Raise :class:`SimulationDiverged` if the state is non-finite, absurdly fast, or MuJoCo
        raised a bad-state warning."""
        d = self.data
        reason = divergence_reason(d)
        if reason is not None:
            raise SimulationDiverged(reason, time=float(d.time), frame=self.control_step)

    # --- state out -----------------------------------------------------------------------
    def pose(self) -> Pose:
        return self.layout.qpos_to_pose(self.data.qpos)

    def state(self) -> BodyState:
        return body_state(self.model, self.data, self.layout.body_ids)

    def joint_positions(self) -> np.ndarray:
        """(24, 3) joint positions, world frame (m)."""
        return self.data.xpos[self.layout.body_ids].copy()

    def physics_state(self) -> np.ndarray:
        """Full physics state vector (``mjSTATE_FULLPHYSICS``), for rollouts."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        out = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, out, spec)
        return out


def divergence_reason(data: mujoco.MjData) -> str | None:
    """Why ``data`` is not a trustworthy state, or None when it is."""
    if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
        return "non-finite qpos/qvel"
    vmax = float(np.max(np.abs(data.qvel))) if data.qvel.size else 0.0
    if vmax > MAX_ABS_QVEL:
        return f"|qvel| = {vmax:.1f} exceeds {MAX_ABS_QVEL}"
    for w in _FATAL_WARNINGS:
        if data.warning[w].number > 0:
            return (f"MuJoCo warning {mujoco.mjtWarning(w).name} (non-finite or huge values; "
                    "MuJoCo has reset the state)")
    return None
