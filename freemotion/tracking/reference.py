"""A reference clip resampled at the simulation rate, and the tracking loop trackers share.

:class:`Reference` holds, for every simulation step ``s`` (time ``s * timestep``), the
reference ``qpos``/``qvel``, the 24 body positions, the centre of mass (position and velocity)
and which bodies touch a scene object (a chair, a bed, a box), so costs compare like with like. The
control window ``w`` covers steps ``w * n .. (w + 1) * n`` (``n`` = substeps per control step);
its nominal PD targets are the reference hinge angles at the window's end.

:func:`run_tracking` runs any per-window policy in the scene from the reference's first frame,
records the simulated pose at every reference frame time and stops at a failure (PHC's 0.5 m
mean body error, falling out of the scene, or a diverged simulation).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import cached_property

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from freemotion.body.frames import quat_wxyz_to_xyzw, quat_xyzw_to_wxyz
from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.physics.sim import Simulation, SimulationDiverged, clip_qvel, divergence_reason
from freemotion.tracking.base import Progress, TrackResult
from freemotion.tracking.metrics import FAIL_DISTANCE

#: A reference body within this distance (m) of a scene object touches it
#: (:attr:`Reference.object_contact`): a hand on a box, the pelvis on a seat, the back on a bed.
OBJECT_CONTACT_M = 0.02


def resample(clip: Clip, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Root positions (N, 3), root quaternions (N, 4, wxyz) and hinge angles (N, 23, 3) of ``clip``
    at ``times`` (s, clamped to the clip): linear for positions and angles, slerp for rotations."""
    ft = np.arange(clip.num_frames) / clip.fps
    t = np.clip(times, 0.0, ft[-1])
    if clip.num_frames == 1:
        n = len(t)
        return (np.repeat(clip.root_pos, n, 0), np.repeat(clip.root_quat, n, 0),
                np.repeat(clip.angles, n, 0))
    pos = np.stack([np.interp(t, ft, clip.root_pos[:, k]) for k in range(3)], axis=1)
    flat = clip.angles.reshape(clip.num_frames, -1)
    ang = np.stack([np.interp(t, ft, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    rot = Slerp(ft, Rotation.from_quat(quat_wxyz_to_xyzw(clip.root_quat)))(t)
    return pos, quat_xyzw_to_wxyz(rot.as_quat()), ang.reshape(len(t), *clip.angles.shape[1:])


class Reference:
    """``clip`` in ``scene`` at the simulation rate (see the module docstring)."""

    def __init__(self, clip: Clip, scene: Scene | None = None, sim: Simulation | None = None):
        self.clip = clip
        self.scene = scene if scene is not None else Scene.flat()
        self.sim = sim or Simulation(self.scene)
        m = self.sim.model
        self.dt = float(m.opt.timestep)
        self.n_sub = self.sim.n_substeps
        self.n_steps = max(1, int(round(clip.duration / self.dt)))
        self.n_windows = int(np.ceil(self.n_steps / self.n_sub))
        total = self.n_windows * self.n_sub
        times = np.arange(total + 1) * self.dt
        pos, quat, ang = resample(clip, times)
        lay = self.sim.layout
        self.qpos = np.tile(m.qpos0, (total + 1, 1))
        self.qpos[:, lay.root_qpos:lay.root_qpos + 3] = pos
        self.qpos[:, lay.root_qpos + 3:lay.root_qpos + 7] = quat
        self.qpos[:, lay.hinge_qpos] = ang
        self.angles = ang
        self.qvel = np.zeros((total + 1, m.nv))
        for s in range(total):
            self.qvel[s] = clip_qvel(m, self.qpos[s], self.qpos[s + 1], self.dt)
        self.qvel[total] = self.qvel[total - 1] if total else 0.0
        # Past the clip's end the reference holds still.
        self.qvel[min(self.n_steps, total):] = 0.0 if self.n_steps < total else self.qvel[total]
        data = mujoco.MjData(m)
        self.body_pos = np.empty((total + 1, len(lay.body_ids), 3))
        self.com = np.empty((total + 1, 3))
        root = int(lay.body_ids[0])
        for s in range(total + 1):
            data.qpos[:] = self.qpos[s]
            mujoco.mj_kinematics(m, data)
            mujoco.mj_comPos(m, data)
            self.body_pos[s] = data.xpos[lay.body_ids]
            self.com[s] = data.subtree_com[root]
        self.com_vel = np.gradient(self.com, self.dt, axis=0) if total else np.zeros_like(self.com)
        # Sim step of each reference frame.
        self.frame_steps = np.minimum(np.round(np.arange(clip.num_frames) / clip.fps / self.dt)
                                      .astype(int), total)

    @cached_property
    def object_contact(self) -> np.ndarray:
        """(steps + 1, 24) whether each body's geometry is within :data:`OBJECT_CONTACT_M` of a
        scene object's (:attr:`Scene.object_geoms`) in the reference, per simulation step
        (measured at the clip's frames, each frame's answer held to the next). Computed on
        first use: only the tracker's optional objects cost reads it."""
        m, lay = self.sim.model, self.sim.layout
        data = mujoco.MjData(m)
        out = np.zeros((len(self.qpos), len(lay.body_ids)), dtype=bool)
        objects = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n)
                   for n in self.scene.object_geoms]
        if not objects:
            return out
        body_of = {int(b): i for i, b in enumerate(lay.body_ids)}
        pairs = [(body_of[int(m.geom_bodyid[g])], g) for g in self.sim.body_geoms
                 if int(m.geom_bodyid[g]) in body_of]
        fromto = np.zeros(6)
        at_frame = np.zeros((len(self.frame_steps), len(lay.body_ids)), dtype=bool)
        for f, s in enumerate(self.frame_steps):
            data.qpos[:] = self.qpos[s]
            mujoco.mj_kinematics(m, data)
            for i, g in pairs:
                if not at_frame[f, i]:  # one geom of the body within reach is enough
                    at_frame[f, i] = any(
                        mujoco.mj_geomDistance(m, data, g, o, OBJECT_CONTACT_M, fromto)
                        < OBJECT_CONTACT_M for o in objects)
        frame_of_step = np.searchsorted(self.frame_steps, np.arange(len(self.qpos)),
                                        side="right") - 1
        return at_frame[np.clip(frame_of_step, 0, len(at_frame) - 1)]

    def window_targets(self, window: int, count: int) -> np.ndarray:
        """(count, 23, 3) nominal PD targets of windows ``window …``: the reference hinge angles
        at each window's end (held at the last frame past the clip)."""
        ends = np.minimum((window + 1 + np.arange(count)) * self.n_sub, len(self.angles) - 1)
        return self.angles[ends]

    def start_state(self) -> tuple[np.ndarray, np.ndarray]:
        """qpos, qvel of the first frame, lifted out of the ground if it penetrates."""
        m, d = self.sim.model, self.sim.data
        q = self.qpos[0].copy()
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        q[self.sim.layout.root_qpos + 2] += self.sim.ground_lift()
        return q, self.qvel[0].copy()


Policy = Callable[[Simulation, int], np.ndarray]
#: ``progress(windows_done, windows_total)``, called after every control window.
#: ``rewind(sim, window, error) -> window to go back to, or None``: asked after every window with
#: the mean body error (m) at its end; the simulation is then restored to that window's start.
Rewind = Callable[[Simulation, int, float], "int | None"]


def run_tracking(ref: Reference, policy: Policy, *, stop_on_failure: bool = True,
                 name: str = "", info: dict | None = None, progress: Progress | None = None,
                 rewind: Rewind | None = None) -> TrackResult:
    """Run ``policy(sim, window) -> (23, 3) targets`` (held for the window) or ``(n_sub, 23, 3)``
    (one per simulation step) over the reference; return a
    :class:`~freemotion.tracking.base.TrackResult`. ``progress`` is told after each window.

    With ``rewind`` (SAMCON-style backtracking), a window it answers with an earlier window ``b``
    is undone: the integration state (physics, controls, solver warm start) saved at the start
    of window ``b`` is restored and tracking
    goes on from there (what was recorded after it is overwritten); ``info["rewinds"]`` counts
    them."""
    sim = ref.sim
    m, d = sim.model, sim.data
    mujoco.mj_resetData(m, d)
    q0, v0 = ref.start_state()
    d.qpos[:] = q0
    d.qvel[:] = v0
    sim.actuators.targets_to_ctrl(ref.angles[0], d.ctrl)
    mujoco.mj_forward(m, d)
    sim.control_step = 0
    total = ref.n_windows * ref.n_sub
    qpos = np.empty((total + 1, m.nq))
    qpos[0] = d.qpos
    done_step = total
    failed_step: int | None = None
    reason = ""
    ids = sim.layout.body_ids
    spec = mujoco.mjtState.mjSTATE_INTEGRATION  # with the solver's warm start: exact replays
    saved = np.empty((ref.n_windows, mujoco.mj_stateSize(m, spec))) if rewind else None
    rewinds = 0
    t0, cpu0 = time.perf_counter(), time.process_time()
    w = 0
    while w < ref.n_windows:
        if saved is not None:
            mujoco.mj_getState(m, d, saved[w], spec)
        try:
            targets = np.asarray(policy(sim, w))
            if not np.all(np.isfinite(targets)):
                raise SimulationDiverged("non-finite PD targets", time=d.time, frame=w)
            per_step = targets.ndim == 3
            if not per_step:
                sim.actuators.targets_to_ctrl(targets, d.ctrl)
            for k in range(ref.n_sub):
                if per_step:
                    sim.actuators.targets_to_ctrl(targets[k], d.ctrl)
                mujoco.mj_step(m, d)
                qpos[w * ref.n_sub + k + 1] = d.qpos
            why = divergence_reason(d)
            if why is not None:
                raise SimulationDiverged(why, time=float(d.time), frame=w)
        except SimulationDiverged as e:
            failed_step, reason = (w + 1) * ref.n_sub, str(e)
            done_step = w * ref.n_sub
            break
        s = (w + 1) * ref.n_sub
        err = float(np.linalg.norm(d.xpos[ids] - ref.body_pos[s], axis=1).mean())
        back = rewind(sim, w, err) if rewind is not None and failed_step is None else None
        if back is not None and saved is not None and 0 <= back <= w:
            mujoco.mj_setState(m, d, saved[back], spec)
            mujoco.mj_forward(m, d)
            sim.control_step = back
            rewinds += 1
            w = back
            continue
        if failed_step is None and err > FAIL_DISTANCE:
            failed_step, reason = s, f"mean body error {err:.2f} m > {FAIL_DISTANCE} m"
        elif failed_step is None and ref.scene.fell_off(d.xpos[ids]):
            failed_step, reason = s, "fell out of the scene"
        if failed_step is not None and stop_on_failure:
            done_step = s
            break
        sim.control_step += 1
        if progress is not None:
            progress(w + 1, ref.n_windows)
        w += 1
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    frames = np.flatnonzero(ref.frame_steps <= done_step)
    lay = sim.layout
    qs = qpos[ref.frame_steps[frames]]
    clip = Clip(ref.clip.fps, qs[:, lay.root_qpos:lay.root_qpos + 3],
                qs[:, lay.root_qpos + 3:lay.root_qpos + 7], qs[:, lay.hinge_qpos],
                {**ref.clip.meta, "tracker": name, "source_clip": ref.clip.meta.get("name", "")})
    failed_frame = None
    if failed_step is not None:
        failed_frame = min(int(np.searchsorted(ref.frame_steps, failed_step)),
                           ref.clip.num_frames - 1)
    return TrackResult(clip=clip, success=failed_step is None, failed_frame=failed_frame,
                       reason=reason, wall_s=wall, motion_s=done_step * ref.dt, cpu_s=cpu,
                       info={**(info or {}), **({"rewinds": rewinds} if rewind else {})})
