"""Rotation matrices to hinge angles with a continuous, in-range Euler branch.

Every 3-hinge joint stores Tait-Bryan angles ``(a, b, c)`` in its ``hinge_order``. A rotation
has two such triples, ``(a, b, c)`` and ``(a + π, π - b, c + π)``, each up to 2π per angle.
scipy returns the one with ``|b| <= π/2`` and ``a, c`` in ``[-π, π]``, which jumps when a joint
passes ``b = ±90°`` (the shoulder's middle hinge ranges over ±100°) or an outer angle passes
±180°. :func:`angles_from_matrices` instead picks, per frame, the triple nearest to a reference
(the linear interpolation of keyframe angles, or the previous frame), or, without one, the
triple that violates the joint's range least.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.pose import HINGE_HI, HINGE_LO
from freemotion.body.skeleton import SKELETON

TWO_PI = 2.0 * np.pi
HINGE_ORDERS: tuple[str, ...] = tuple(j.hinge_order.upper() for j in SKELETON.joints[1:])


def wrap_near(x: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``x`` shifted by multiples of 2π to lie within π of ``ref``."""
    return x + TWO_PI * np.round((ref - x) / TWO_PI)


def euler_candidates(rot: Rotation, order: str) -> np.ndarray:
    """(N, 2, 3): both Tait-Bryan triples of ``rot`` (N rotations) in intrinsic ``order``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: any valid triple is fine
        e1 = np.atleast_2d(rot.as_euler(order))
    e2 = np.stack([e1[:, 0] + np.pi, np.pi - e1[:, 1], e1[:, 2] + np.pi], axis=1)
    return np.stack([e1, e2], axis=1)


def _range_violation(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return (np.maximum(lo - c, 0.0) + np.maximum(c - hi, 0.0)).sum(axis=-1)


def angles_from_matrices(mats_mj: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
    """(T, 23, 3) hinge angles from (T, 23, 3, 3) local rotations (MuJoCo frame).

    ``reference`` (T, 23, 3): per frame, the angles the result should stay near; the triple
    (of the two, each wrapped by 2π) nearest to it is chosen. Without it, frame 0 takes the
    triple nearest to the joint's range (wrapped to the range's centre) and every later frame the
    one nearest to the frame before, so the result is continuous."""
    mats_mj = np.asarray(mats_mj, dtype=float)
    t = mats_mj.shape[0]
    cands = np.empty((t, len(HINGE_ORDERS), 2, 3))
    for j, order in enumerate(HINGE_ORDERS):
        cands[:, j] = euler_candidates(Rotation.from_matrix(mats_mj[:, j]), order)
    if reference is not None:
        ref = np.asarray(reference, dtype=float)[:, :, None, :]
        c = wrap_near(cands, ref)
        pick = np.argmin(np.linalg.norm(c - ref, axis=-1), axis=-1)  # (T, 23)
        return np.take_along_axis(c, pick[..., None, None], axis=2)[:, :, 0]
    out = np.empty((t, len(HINGE_ORDERS), 3))
    centre = 0.5 * (HINGE_LO + HINGE_HI)
    c0 = wrap_near(cands[0], centre[:, None, :])
    viol = _range_violation(c0, HINGE_LO[:, None, :], HINGE_HI[:, None, :])
    dist = np.linalg.norm(c0 - centre[:, None, :], axis=-1)
    pick = np.where(np.abs(viol[:, 0] - viol[:, 1]) > 1e-9, np.argmin(viol, axis=1),
                    np.argmin(dist, axis=1))
    out[0] = c0[np.arange(len(HINGE_ORDERS)), pick]
    for i in range(1, t):
        ref = out[i - 1][:, None, :]
        c = wrap_near(cands[i], ref)
        k = np.argmin(np.linalg.norm(c - ref, axis=-1), axis=-1)
        out[i] = c[np.arange(len(HINGE_ORDERS)), k]
    return out


def matrices_from_angles(angles: np.ndarray) -> np.ndarray:
    """(T, 23, 3, 3) local rotations (MuJoCo frame) from (T, 23, 3) hinge angles."""
    angles = np.asarray(angles, dtype=float)
    out = np.empty(angles.shape[:2] + (3, 3))
    for j, order in enumerate(HINGE_ORDERS):
        out[:, j] = Rotation.from_euler(order, angles[:, j]).as_matrix()
    return out


def align_quat_signs(q: np.ndarray) -> np.ndarray:
    """(T, 4) quaternions with signs flipped so consecutive ones have a non-negative dot
    product (the first keeps its sign)."""
    q = np.array(q, dtype=float)
    for i in range(1, len(q)):
        if np.dot(q[i], q[i - 1]) < 0.0:
            q[i] = -q[i]
    return q
