"""Feed-forward PD target offsets from the reference's inverse dynamics.

A PD actuator makes ``τ = kp (target − q) − kv q̇``. For the character to follow the reference
``q_ref(t)`` it needs the joint torques ``τ_ref`` of the reference motion; with the target set to

    target = q_ref + (τ_ref + kv q̇_ref) / kp

the PD produces exactly ``τ_ref`` while on the reference. Without the offset, the PD only pushes
once the body has already sagged away from the reference (gravity pulls the arms down, the stance
knee buckles, the trunk lags), and the error is what drives it.

``τ_ref`` comes from ``mujoco.mj_inverse`` with constraints disabled on the reference's
finite-difference velocities and accelerations (clip frame rate, central differences): that gives
the generalised forces of the free-floating body, including a wrench on the root (6 DoF) that
only the ground can supply. When a foot of the reference is on the ground (its lowest geometry
within :data:`CONTACT_HEIGHT` of the ground and its ankle slower than :data:`CONTACT_SPEED`), the
root wrench is distributed over 6-D wrenches (force and moment) at the contact feet's ankle bodies
(least-norm solution of ``J_cᵀ λ = f_root`` on the root rows) and the leg joints get the torques
that carry them: ``τ = f_hinge − J_c,hingeᵀ λ``. (Point forces at the four sole corners instead of
ankle wrenches were tried: no better on the CMU clips.) In the air the root
wrench is simply left out (a physical reference has none there). Offsets are clipped to
:data:`MAX_OFFSET` (rad) and the torques to each actuator's force range.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from freemotion.body.kinematics import lowest_geom_point
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.physics.heightmap import HeightSource
from freemotion.physics.sim import Simulation, clip_qvel

if TYPE_CHECKING:
    from freemotion.tracking.reference import Reference

#: A reference foot is in contact when its lowest point is within this height of the ground (m)
#: and its ankle moves slower than CONTACT_SPEED (m/s; a planted foot is still, a swing foot
#: near the ground is fast).
CONTACT_HEIGHT = 0.07
CONTACT_SPEED = 0.5
#: Largest feed-forward target offset (rad).
MAX_OFFSET = 0.5
#: Bodies of each foot (the contact wrench acts on the first one).
FOOT_BODIES = (("left_ankle", "left_toes"), ("right_ankle", "right_toes"))


def pd_gains(sim: Simulation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(23, 3) kp (N m/rad), kv (N m s/rad) and force limit (N m) of the hinge actuators."""
    m = sim.model
    idx = sim.actuators.ctrl_index
    kp = -m.actuator_biasprm[idx, 1]
    kv = -m.actuator_biasprm[idx, 2]
    fmax = np.where(m.actuator_forcelimited[idx] > 0,
                    np.max(np.abs(m.actuator_forcerange[idx]), axis=-1), np.inf)
    return kp, kv, fmax


def _frame_qpos(sim: Simulation, clip: Clip) -> np.ndarray:
    return np.stack([sim.qpos_of(p) for p in clip.poses()])


def reference_torques(sim: Simulation, clip: Clip, scene: HeightSource | None = None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hinge torques (T, 23, 3) N m, hinge velocities (T, 23, 3) rad/s and foot contacts (T, 2)
    of ``clip`` at its frames (see the module docstring)."""
    m = sim.model
    lay = sim.layout
    T = clip.num_frames
    dt = 1.0 / clip.fps
    qpos = _frame_qpos(sim, clip)
    qvel = np.zeros((T, m.nv))
    if T >= 2:
        fwd = np.stack([clip_qvel(m, qpos[i], qpos[i + 1], dt) for i in range(T - 1)])
        qvel[1:-1] = 0.5 * (fwd[1:] + fwd[:-1])
        qvel[0], qvel[-1] = fwd[0], fwd[-1]
        qacc = np.zeros_like(qvel)
        qacc[1:-1] = (fwd[1:] - fwd[:-1]) / dt
    else:
        qacc = np.zeros_like(qvel)
    d = mujoco.MjData(m)
    foot_ids = [[m.body(n).id for n in side] for side in FOOT_BODIES]
    foot_geoms = [np.array([g for g in np.flatnonzero(np.isin(m.geom_bodyid, ids))
                            if m.geom_group[g] == 0]) for ids in foot_ids]
    root = slice(lay.root_dof, lay.root_dof + 6)
    hinge = lay.hinge_dof.ravel()
    tau = np.zeros((T, hinge.size))
    contacts = np.zeros((T, 2), dtype=bool)
    ankles = clip.joint_positions()[:, [SKELETON.index[s[0]] for s in FOOT_BODIES]]  # T, 2, 3
    speed = np.zeros((T, 2))
    if T >= 2:
        step = np.linalg.norm(np.diff(ankles, axis=0), axis=-1) / dt
        speed[1:-1] = np.minimum(step[1:], step[:-1])
        speed[0], speed[-1] = step[0], step[-1]
    saved = m.opt.disableflags
    m.opt.disableflags = saved | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    try:
        jacp = np.zeros((3, m.nv))
        jacr = np.zeros((3, m.nv))
        for i in range(T):
            d.qpos[:], d.qvel[:], d.qacc[:] = qpos[i], qvel[i], qacc[i]
            mujoco.mj_inverse(m, d)
            f = d.qfrc_inverse.copy()
            jac = []
            for k, geoms in enumerate(foot_geoms):
                ground = float(scene.height(d.xpos[foot_ids[k][0]][None, :2])[0]) if scene else 0.0
                if (lowest_geom_point(m, d, geoms) - ground < CONTACT_HEIGHT
                        and speed[i, k] < CONTACT_SPEED):
                    contacts[i, k] = True
                    mujoco.mj_jacBody(m, d, jacp, jacr, foot_ids[k][0])
                    jac.append(np.vstack([jacp, jacr]))
            if jac:
                J = np.vstack(jac)  # 6 contacts x nv
                lam = np.linalg.lstsq(J[:, root].T, f[root], rcond=None)[0]
                f = f - J.T @ lam
            tau[i] = f[hinge]
    finally:
        m.opt.disableflags = saved
    return tau.reshape(T, 23, 3), qvel[:, hinge].reshape(T, 23, 3), contacts


def feedforward_offsets(sim: Simulation, clip: Clip,
                        scene: HeightSource | None = None) -> np.ndarray:
    """(T, 23, 3) PD target offsets (rad) at ``clip``'s frames: ``(τ_ref + kv q̇_ref) / kp``,
    ``τ_ref`` clipped to the force ranges, offsets to ±:data:`MAX_OFFSET`."""
    tau, qd, _ = reference_torques(sim, clip, scene)
    kp, kv, fmax = pd_gains(sim)
    force = np.clip(tau, -fmax, fmax) + kv * qd
    return np.clip(force / kp, -MAX_OFFSET, MAX_OFFSET)


def feedforward_at_steps(ref: Reference) -> np.ndarray:
    """(steps + 1, 23, 3) :func:`feedforward_offsets` of a
    :class:`~freemotion.tracking.reference.Reference`'s clip at every simulation step (linear
    between frames, held past the clip's end)."""
    clip = ref.clip
    off = feedforward_offsets(ref.sim, clip, ref.scene).reshape(clip.num_frames, -1)
    times = np.arange(len(ref.qpos)) * ref.dt
    ft = np.arange(clip.num_frames) / clip.fps
    out = np.stack([np.interp(times, ft, off[:, k]) for k in range(off.shape[1])], axis=1)
    return out.reshape(len(times), 23, 3)


def flight_steps(ref: Reference, min_duration: float = 0.0) -> np.ndarray:
    """(steps + 1,) bool: whether neither foot of the reference is on the ground at each
    simulation step (nearest frame), keeping only flight phases of at least ``min_duration`` s
    (a jump's, not a running stride's; :func:`long_phases`)."""
    _, _, contacts = reference_torques(ref.sim, ref.clip, ref.scene)
    frame = np.minimum(np.round(np.arange(len(ref.qpos)) * ref.dt * ref.clip.fps).astype(int),
                       ref.clip.num_frames - 1)
    return long_phases(~contacts[frame].any(axis=1), min_duration, ref.dt)


def long_phases(flags: np.ndarray, min_duration: float, dt: float) -> np.ndarray:
    """``flags`` (per step of ``dt`` s) with the runs of True shorter than ``min_duration`` s
    cleared."""
    out = np.zeros_like(flags)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flags.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        if (b - a) * dt >= min_duration:
            out[a:b] = True
    return out
