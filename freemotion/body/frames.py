"""Every change of axes in FreeMotion lives here.

Three frames are used:

* **MuJoCo world** (``mj``): +Z up, the humanoid starts at the origin facing +X, its left on +Y.
  Simulation, kinematics and rendering work here.
* **Agent frame** (``agent``): the paper's frame shown to the MLLM: +Y up, +Z the humanoid's
  initial forward (red arrow), +X its initial left (green arrow). It is also SMPL's own frame and
  the Y-up frame of the BVH, glTF, HumanML3D and SMPL (Y-up) exports.
* **AMASS world** (``amass``): the Z-up world of AMASS SMPL-H files: +Z up, the humanoid's
  initial forward +Y, its initial left -X (see :data:`AMASS_FROM_AGENT`).

The two are a cyclic permutation of axes (a proper rotation): agent (x, y, z) = mj (y, z, x).
Both share the origin: the ground point under the initial pelvis.
"""

from __future__ import annotations

import numpy as np

#: ``p_mj = MJ_FROM_AGENT @ p_agent``.
MJ_FROM_AGENT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
AGENT_FROM_MJ = MJ_FROM_AGENT.T

#: Names of the arrows drawn in the pictures, in the MuJoCo frame.
GREEN_ARROW_MJ = MJ_FROM_AGENT @ np.array([1.0, 0.0, 0.0])  # agent +X (the humanoid's left)
RED_ARROW_MJ = MJ_FROM_AGENT @ np.array([0.0, 0.0, 1.0])  # agent +Z (its initial forward)
UP_MJ = np.array([0.0, 0.0, 1.0])
#: Gravity (m/s²), along -UP_MJ: MuJoCo's default, which the simulation keeps.
GRAVITY = 9.81


def agent_to_mj(p: np.ndarray) -> np.ndarray:
    """Points or vectors (..., 3) from the agent frame to the MuJoCo frame."""
    return np.asarray(p, dtype=float) @ AGENT_FROM_MJ


def mj_to_agent(p: np.ndarray) -> np.ndarray:
    """Points or vectors (..., 3) from the MuJoCo frame to the agent frame."""
    return np.asarray(p, dtype=float) @ MJ_FROM_AGENT


def rotmat_agent_to_mj(r: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) expressed in the agent frame -> MuJoCo frame."""
    return MJ_FROM_AGENT @ np.asarray(r, dtype=float) @ AGENT_FROM_MJ


def rotmat_mj_to_agent(r: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) expressed in the MuJoCo frame -> agent frame."""
    return AGENT_FROM_MJ @ np.asarray(r, dtype=float) @ MJ_FROM_AGENT


def quat_wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """MuJoCo (w, x, y, z) to scipy (x, y, z, w)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def quat_xyzw_to_wxyz(q: np.ndarray) -> np.ndarray:
    """scipy (x, y, z, w) to MuJoCo (w, x, y, z)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


#: ``p_yup = YUP_FROM_ZUP @ p_zup`` for Z-up files (BVH from Z-up tools): a -90° turn about X,
#: so +Z becomes +Y and +Y becomes -Z. The heading is fixed afterwards by the importer.
YUP_FROM_ZUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def zup_to_yup(p: np.ndarray) -> np.ndarray:
    """Points or vectors (..., 3) from a Z-up file frame to a Y-up one (see YUP_FROM_ZUP)."""
    return np.asarray(p, dtype=float) @ YUP_FROM_ZUP.T


def rotmat_zup_to_yup(r: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) expressed in a Z-up frame -> the Y-up frame."""
    return YUP_FROM_ZUP @ np.asarray(r, dtype=float) @ YUP_FROM_ZUP.T


#: ``p_amass = AMASS_FROM_AGENT @ p_agent``: agent frame -> the Z-up AMASS world. It is the
#: inverse of what HumanML3D does to AMASS joints (swap y and z, then negate x), so an AMASS file
#: we write comes out of HumanML3D's preprocessing in our agent frame, facing +Z. A proper
#: rotation (180° about (0, 1, 1)/√2), its own inverse: +Y up becomes +Z, +Z forward becomes +Y,
#: +X left becomes -X.
AMASS_FROM_AGENT = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
AGENT_FROM_AMASS = AMASS_FROM_AGENT.T


def agent_to_amass(p: np.ndarray) -> np.ndarray:
    """Points or vectors (..., 3) from the agent frame to the Z-up AMASS world."""
    return np.asarray(p, dtype=float) @ AMASS_FROM_AGENT.T


def amass_to_agent(p: np.ndarray) -> np.ndarray:
    """Points or vectors (..., 3) from the Z-up AMASS world to the agent frame."""
    return np.asarray(p, dtype=float) @ AGENT_FROM_AMASS.T


def orientation_agent_to_amass(r: np.ndarray) -> np.ndarray:
    """Global orientations (..., 3, 3) that take SMPL's template (whose axes are the agent
    frame's) into the agent world -> the ones that take it into the AMASS world. Only the world
    side changes (a left product), not the template's axes, unlike :func:`rotmat_mj_to_agent`."""
    return AMASS_FROM_AGENT @ np.asarray(r, dtype=float)
