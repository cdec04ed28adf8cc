"""Character state, observations and world-model integration as differentiable torch functions.

**State** ``s`` is a ``(…, 24, 13)`` tensor, one row per body of the skeleton (SMPL order), in
the MuJoCo world frame (+Z up): position (m) ``[0:3]``, quaternion w-first ``[3:7]``, linear
velocity of the body frame origin (m/s) ``[7:10]``, angular velocity (rad/s) ``[10:13]`` — the
numbers of :class:`~freemotion.physics.sim.BodyState` packed together (:func:`pack_state`).

**Observation** (ControlVAE's, :func:`observe`), all in the root's *heading frame* (origin at the
pelvis, z up, x the pelvis' forward axis projected on the ground):

=========  =====  ================================================================
part       size   meaning
=========  =====  ================================================================
``pos``    72     body positions relative to the pelvis (m)
``rot``    144    body rotations, 6D (first two columns of the rotation matrix)
``vel``    72     body linear velocities (m/s)
``avel``   72     body angular velocities (rad/s)
``height`` 24     body heights above the ground under the pelvis (m)
``up``     3      world up vector in the pelvis' full frame
=========  =====  ================================================================

ControlVAE uses *world* heights; on terrain the height above the ground under the pelvis (read
from the height map's centre) is the quantity that transfers between scenes, so that is used
here (on flat ground at z = 0 the two are the same).

**Height map** ``o_t``: :class:`~freemotion.physics.heightmap.HeightMap` values (121, terrain
height minus pelvis height) around the pelvis, heading aligned; computed outside torch (it
depends on the scene, not differentiably on the state) by :func:`height_maps`.

**Integration** (:func:`integrate`): the world model predicts per-body Δv, Δω in the heading
frame; ``v' = v + R_h Δv``, ``ω' = ω + R_h Δω``, ``p' = p + v' dt``, ``q' = exp(ω' dt) ⊗ q``
(semi-implicit Euler at the control period ``dt`` = 1/20 s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch

from freemotion.physics.heightmap import HeightMap, HeightSource

if TYPE_CHECKING:
    from freemotion.physics.sim import BodyState

N_BODIES = 24
STATE_DIM = 13
#: Observation parts and their sizes (see the module docstring), in concatenation order.
OBS_PARTS: tuple[tuple[str, int], ...] = (("pos", 72), ("rot", 144), ("vel", 72), ("avel", 72),
                                          ("height", 24), ("up", 3))
OBS_DIM = sum(n for _, n in OBS_PARTS)
#: The height-map grid every policy uses (11 × 11 at 0.1 m).
HEIGHT_MAP = HeightMap()
HM_DIM = HEIGHT_MAP.size
HM_CENTRE = (HEIGHT_MAP.rows // 2) * HEIGHT_MAP.cols + HEIGHT_MAP.cols // 2
#: Extra target features for the posterior: target pelvis offset in the current heading frame
#: (3) and target heading relative to the current one (cos, sin).
TARGET_EXTRA = 5
_EPS = 1e-8


def pack_state(body_state: BodyState) -> np.ndarray:
    """(24, 13) float32 array of a world :class:`~freemotion.physics.sim.BodyState`."""
    return np.concatenate([body_state.pos, body_state.quat, body_state.lin_vel,
                           body_state.ang_vel], axis=1).astype(np.float32)


# --- quaternion / rotation helpers (w-first) ------------------------------------------------
def quat_to_mat(q: torch.Tensor) -> torch.Tensor:
    """(…, 4) w-first quaternions (need not be unit) → (…, 3, 3) rotation matrices."""
    q = q / (q.norm(dim=-1, keepdim=True) + _EPS)
    w, x, y, z = q.unbind(-1)
    return torch.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], dim=-1
    ).reshape(*q.shape[:-1], 3, 3)


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product of (…, 4) w-first quaternions."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz,
                        aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx,
                        aw * bz + ax * by - ay * bx + az * bw], dim=-1)


def quat_exp(rotvec: torch.Tensor) -> torch.Tensor:
    """(…, 3) rotation vectors (rad) → (…, 4) unit quaternions (smooth at zero)."""
    angle = rotvec.norm(dim=-1, keepdim=True)
    half = 0.5 * angle
    # sin(half)/angle with its Taylor expansion near 0.
    k = torch.where(angle < 1e-4, 0.5 - angle * angle / 48.0,
                    torch.sin(half) / angle.clamp_min(1e-4))
    return torch.cat([torch.cos(half), rotvec * k], dim=-1)


@dataclass(frozen=True)
class Heading:
    """cos and sin (…,) of the pelvis heading yaw."""

    c: torch.Tensor
    s: torch.Tensor

    def to_local(self, v: torch.Tensor) -> torch.Tensor:
        """(…, N, 3) world vectors → heading frame (R_hᵀ v)."""
        c, s = self.c[..., None], self.s[..., None]
        x, y, z = v.unbind(-1)
        return torch.stack([c * x + s * y, -s * x + c * y, z], dim=-1)

    def to_world(self, v: torch.Tensor) -> torch.Tensor:
        """(…, N, 3) heading-frame vectors → world (R_h v)."""
        c, s = self.c[..., None], self.s[..., None]
        x, y, z = v.unbind(-1)
        return torch.stack([c * x - s * y, s * x + c * y, z], dim=-1)


def heading(state: torch.Tensor) -> Heading:
    """Heading of the pelvis of (…, 24, 13) states (x axis of the pelvis on the ground)."""
    r = quat_to_mat(state[..., 0, 3:7])
    fx, fy = r[..., 0, 0], r[..., 1, 0]
    n = torch.sqrt(fx * fx + fy * fy + _EPS)
    return Heading(fx / n, fy / n)


def observe(state: torch.Tensor, hm: torch.Tensor) -> dict[str, torch.Tensor]:
    """Observation parts (see the module docstring) of (…, 24, 13) states with their (…, 121)
    height maps; each part flattened to (…, size)."""
    h = heading(state)
    pos, quat, vel, avel = state[..., 0:3], state[..., 3:7], state[..., 7:10], state[..., 10:13]
    rel = h.to_local(pos - pos[..., :1, :])
    mats = quat_to_mat(quat)  # …, 24, 3, 3
    cols = mats[..., :, :2].transpose(-1, -2)  # …, 24, 2, 3 : first two columns as vectors
    cols = h.to_local(cols.reshape(*cols.shape[:-3], -1, 3))
    up = mats[..., 0, 2, :]  # third row of R_root = R_rootᵀ e_z
    heights = pos[..., 2] - pos[..., :1, 2] - hm[..., HM_CENTRE:HM_CENTRE + 1]
    lead = state.shape[:-2]
    return {"pos": rel.reshape(*lead, -1), "rot": cols.reshape(*lead, -1),
            "vel": h.to_local(vel).reshape(*lead, -1), "avel": h.to_local(avel).reshape(*lead, -1),
            "height": heights, "up": up}


def flat_obs(parts: dict[str, torch.Tensor]) -> torch.Tensor:
    return torch.cat([parts[k] for k, _ in OBS_PARTS], dim=-1)


def target_extra(state: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """(…, 5): the target pelvis position in the current heading frame and the target heading
    relative to the current one (cos, sin)."""
    h, ht = heading(state), heading(target)
    off = h.to_local((target[..., 0, 0:3] - state[..., 0, 0:3])[..., None, :])[..., 0, :]
    return torch.cat([off, (h.c * ht.c + h.s * ht.s)[..., None],
                      (h.c * ht.s - h.s * ht.c)[..., None]], dim=-1)


def integrate(state: torch.Tensor, delta_local: torch.Tensor, dt: float) -> torch.Tensor:
    """Next (…, 24, 13) state from per-body (…, 24, 6) Δv, Δω in the heading frame
    (semi-implicit Euler, see the module docstring)."""
    h = heading(state)
    vel = state[..., 7:10] + h.to_world(delta_local[..., 0:3])
    avel = state[..., 10:13] + h.to_world(delta_local[..., 3:6])
    pos = state[..., 0:3] + vel * dt
    quat = quat_mul(quat_exp(avel * dt), state[..., 3:7])
    quat = quat / (quat.norm(dim=-1, keepdim=True) + _EPS)
    return torch.cat([pos, quat, vel, avel], dim=-1)


def delta_local(state: torch.Tensor, next_state: torch.Tensor) -> torch.Tensor:
    """The (…, 24, 6) Δv, Δω in ``state``'s heading frame that :func:`integrate` turns into
    ``next_state``'s velocities (the world model's regression target, for its statistics)."""
    h = heading(state)
    return torch.cat([h.to_local(next_state[..., 7:10] - state[..., 7:10]),
                      h.to_local(next_state[..., 10:13] - state[..., 10:13])], dim=-1)


# --- height maps (numpy; scene dependent) ---------------------------------------------------
def height_maps(scene: HeightSource, pelvis: np.ndarray, cos_sin: np.ndarray) -> np.ndarray:
    """(N, 121) height maps for N pelvis positions (N, 3) and headings given as (N, 2) cos, sin."""
    g = HEIGHT_MAP.local_grid()  # 121, 2
    c, s = cos_sin[:, :1], cos_sin[:, 1:2]
    x = pelvis[:, :1] + c * g[None, :, 0] - s * g[None, :, 1]
    y = pelvis[:, 1:2] + s * g[None, :, 0] + c * g[None, :, 1]
    xy = np.stack([x, y], axis=-1).reshape(-1, 2)
    h = scene.height(xy).reshape(len(pelvis), -1)
    return (h - pelvis[:, 2:3]).astype(np.float32)


def state_height_maps(scene: HeightSource, states: np.ndarray) -> np.ndarray:
    """(N, 121) height maps of (N, 24, 13) numpy states."""
    st = torch.as_tensor(np.asarray(states, dtype=np.float32))
    h = heading(st)
    cs = torch.stack([h.c, h.s], dim=-1).numpy().astype(np.float64)
    return height_maps(scene, np.asarray(states[:, 0, 0:3], dtype=np.float64), cs)
