"""Motion filling by interpolation (the paper's "Motion Filling", first step), and resampling.

Between consecutive keyframes the root position is interpolated linearly and every rotation
(the root orientation and each joint's local rotation) spherically-linearly (scipy ``Slerp``:
constant angular velocity about a fixed axis, the shorter way round). Joint rotations are built
from the hinge angles (``Rotation.from_euler(hinge_order.upper(), …)``), slerped, and turned back
into hinge angles on the Euler branch nearest to the frame before (:mod:`freemotion.motion.euler`),
so the angles are continuous. Where a joint's slerp path cannot be written continuously between
the two keyframes' angles (it passes a gimbal configuration, or the keyframes sit on different
Euler branches), or leaves the joint's range although both keyframes are inside it (at a 3-DoF
joint the geodesic between two in-range rotations can leave the range box), that joint is
interpolated linearly in its hinge angles over that interval instead; the clip's
``meta["linear_fallback"]`` lists those ``joint@interval`` pairs.

Keyframe times: keyframe ``k`` is at ``t_k = sum(intervals[:k])`` seconds. Times that do not fall
on the frame grid are rounded to the nearest frame, ``n_k = round(t_k * fps)``; the keyframe is
reproduced exactly at frame ``n_k`` and the in-between frames are spread evenly between the
rounded frames (so an interval may be stretched or shrunk by up to one frame; rounding the
cumulative time, not each interval, keeps the error from adding up). Two keyframes that round to
the same frame are an error. The clip has ``n_last + 1`` frames.

Root quaternions are sign-aligned: each keyframe's quaternion is flipped, if needed, to have a
non-negative dot product with the previous one, and every frame with the frame before. A keyframe
frame therefore holds the keyframe's rotation exactly, as ``q`` or ``-q``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from freemotion.body.frames import quat_wxyz_to_xyzw, quat_xyzw_to_wxyz
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip, ClipError
from freemotion.motion.euler import HINGE_ORDERS, align_quat_signs, euler_candidates, wrap_near

#: The product's frame rate (the paper interpolates keyframes to 20 fps).
DEFAULT_FPS = 20.0


class InterpolationError(ClipError):
    """Keyframes and intervals that cannot be interpolated."""


def _slerp(key_t: np.ndarray, rots: Rotation, query_t: np.ndarray) -> Rotation:
    if len(key_t) == 1:
        return Rotation.concatenate([rots] * len(query_t)) if len(query_t) > 1 else rots
    return Slerp(key_t, rots)(np.clip(query_t, key_t[0], key_t[-1]))


def interpolate_tracks(key_t: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray,
                       angles: np.ndarray, query_t: np.ndarray,
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[int, int]]]:
    """Interpolate pose tracks given at increasing times ``key_t`` (K,) at ``query_t`` (T,).

    ``root_pos`` (K, 3) linearly, ``root_quat`` (K, 4, wxyz) and the joints' rotations from
    ``angles`` (K, 23, 3) by slerp. Query times equal to a key time get that key exactly.

    Hinge angles follow the slerped rotation on the Euler branch nearest to the frame before
    (continuity), starting from the key's own angles. Where that path does not arrive at the
    next key's angles (it crossed a gimbal configuration, or the keys sit on different Euler
    branches) or leaves a joint's range although both keys are inside it, that joint is
    interpolated linearly in its hinge angles over that key interval instead (continuous and
    in range by construction). Returns root_pos (T, 3), root_quat (T, 4, sign-aligned),
    angles (T, 23, 3) and the ``(key interval, joint row)`` pairs that fell back to linear."""
    key_t = np.asarray(key_t, dtype=float)
    query_t = np.asarray(query_t, dtype=float)
    n_keys, n_j = len(key_t), angles.shape[1]
    pos = np.stack([np.interp(query_t, key_t, root_pos[:, k]) for k in range(3)], axis=1)
    keys_q = align_quat_signs(root_quat)
    q = np.atleast_2d(quat_xyzw_to_wxyz(
        _slerp(key_t, Rotation.from_quat(quat_wxyz_to_xyzw(keys_q)), query_t).as_quat()))
    seg = np.clip(np.searchsorted(key_t, query_t, side="right") - 1, 0, max(n_keys - 2, 0))
    if np.dot(q[0], keys_q[seg[0]]) < 0.0:
        q[0] = -q[0]
    q = align_quat_signs(q)
    lin = np.stack([np.stack([np.interp(query_t, key_t, angles[:, j, k]) for k in range(3)],
                             axis=1) for j in range(n_j)], axis=1)
    cands = np.empty((len(query_t), n_j, 2, 3))
    for j, order in enumerate(HINGE_ORDERS):
        rot = _slerp(key_t, Rotation.from_euler(order, angles[:, j]), query_t)
        cands[:, j] = euler_candidates(rot, order)
    tol_t = 1e-9 * max(1.0, float(np.abs(key_t).max()))
    near = np.searchsorted(key_t, query_t - tol_t)
    near = np.clip(near, 0, n_keys - 1)
    key_at = np.where(np.abs(key_t[near] - query_t) <= tol_t, near, -1)
    rows = np.arange(n_j)
    out = np.empty((len(query_t), n_j, 3))
    bad = np.zeros((max(n_keys - 1, 1), n_j), dtype=bool)
    for i in range(len(query_t)):
        ref = out[i - 1] if i > 0 else (angles[key_at[0]] if key_at[0] >= 0 else lin[0])
        c = wrap_near(cands[i], ref[:, None, :])
        choice = c[rows, np.argmin(np.linalg.norm(c - ref[:, None, :], axis=-1), axis=-1)]
        k = key_at[i]
        if k >= 0:
            if i > 0 and k > 0:
                bad[k - 1] |= np.linalg.norm(choice - angles[k], axis=-1) > 1e-6
            choice = angles[k]
        out[i] = choice
    in_range = np.all((angles >= HINGE_LO - 1e-12) & (angles <= HINGE_HI + 1e-12), axis=-1)
    if n_keys > 1:
        both = in_range[:-1] & in_range[1:]  # (K-1, 23)
        outside = np.any((out < HINGE_LO - 1e-9) | (out > HINGE_HI + 1e-9), axis=-1)  # (T, 23)
        for k in range(n_keys - 1):
            bad[k] |= both[k] & np.any(outside[seg == k], axis=0)
        use_lin = bad[seg]  # (T, 23)
        out = np.where(use_lin[..., None], lin, out)
    fallback = [(int(k), int(j)) for k, j in np.argwhere(bad)] if n_keys > 1 else []
    return pos, q, out, fallback


def keyframe_frames(intervals_s: list[float], fps: float) -> np.ndarray:
    """Frame index of each keyframe: ``round(cumulative time · fps)`` (see module docstring)."""
    times = np.concatenate([[0.0], np.cumsum(np.asarray(intervals_s, dtype=float))])
    return np.rint(times * fps).astype(int)


def interpolate_keyframes(poses: list[Pose], intervals_s: list[float],
                          fps: float = DEFAULT_FPS, meta: dict | None = None) -> Clip:
    """A clip at ``fps`` through keyframe ``poses`` separated by ``intervals_s`` seconds.

    Exact at keyframes (to float precision; the root quaternion may have its sign flipped to
    stay continuous). Raises :class:`InterpolationError` for a wrong number of intervals,
    non-positive or non-finite intervals, or keyframes closer than one frame."""
    if not poses:
        raise InterpolationError("need at least one keyframe pose")
    intervals = [float(x) for x in intervals_s]
    if len(intervals) != len(poses) - 1:
        raise InterpolationError(f"{len(poses)} keyframes need {len(poses) - 1} intervals "
                                 f"(one between each consecutive pair), got {len(intervals)}")
    if not (np.isfinite(fps) and fps > 0):
        raise InterpolationError(f"fps must be a positive number, got {fps!r}")
    for k, dt in enumerate(intervals):
        if not (np.isfinite(dt) and dt > 0):
            raise InterpolationError(f"interval {k} (keyframe {k} -> {k + 1}) must be a positive "
                                     f"number of seconds, got {dt!r}")
    frames = keyframe_frames(intervals, fps)
    same = np.flatnonzero(np.diff(frames) <= 0)
    if len(same):
        k = int(same[0])
        raise InterpolationError(
            f"keyframes {k} and {k + 1} fall on the same frame at {fps:g} fps (interval "
            f"{intervals[k]:g} s); intervals must be at least one frame ({1 / fps:g} s)")
    root_pos = np.stack([p.root_pos for p in poses])
    root_quat = np.stack([p.root_quat for p in poses])
    angles = np.stack([p.angles for p in poses])
    query = np.arange(frames[-1] + 1, dtype=float)
    pos, quat, ang, fallback = interpolate_tracks(frames.astype(float), root_pos, root_quat,
                                                  angles, query)
    aligned = align_quat_signs(root_quat)
    pos[frames] = root_pos
    ang[frames] = angles
    quat[frames] = aligned
    info = {"source": "interpolation", "keyframe_frames": frames.tolist(),
            "intervals_s": intervals,
            "linear_fallback": [f"{SKELETON.joints[j + 1].name}@{k}" for k, j in fallback]}
    info.update(meta or {})
    return Clip(float(fps), pos, quat, ang, info)


def resample(clip: Clip, fps: float) -> Clip:
    """The clip at another frame rate: frames at ``j / fps`` for ``j = 0 … floor(duration·fps)``
    (linear root position, slerped rotations). A clip already at ``fps`` is returned as is."""
    if not (np.isfinite(fps) and fps > 0):
        raise ClipError(f"fps must be a positive number, got {fps!r}")
    if abs(float(fps) - clip.fps) < 1e-9:
        return clip
    key_t = np.arange(clip.num_frames) / clip.fps
    n = int(np.floor(clip.duration * fps + 1e-9)) + 1
    query = np.arange(n) / float(fps)
    pos, quat, ang, _ = interpolate_tracks(key_t, clip.root_pos, clip.root_quat, clip.angles,
                                           query)
    meta = dict(clip.meta)
    meta["resampled_from_fps"] = clip.fps
    return Clip(float(fps), pos, quat, ang, meta)
