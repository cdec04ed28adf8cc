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

Two methods (:class:`Interpolation`): ``linear`` is the paper's (above), kept for the ablation;
``smooth`` (the default) is smooth in velocity and exact at keyframes:

* the root position is a cubic Hermite spline per axis with monotone (Fritsch–Carlson, as
  PCHIP) tangents, zero at the first and last keyframe, so it never overshoots a keyframe;
* every rotation (root and joints) is a cubic Hermite curve in the tangent space around the
  keyframe before, ``R(s) = R_k exp(h(s))``, with ``h(0) = 0``, ``h(1) = log(R_k⁻¹ R_k+1)`` and
  monotone per-component angular-velocity tangents; the end tangent is mapped through the
  inverse right Jacobian of SO(3), so the angular velocity is continuous across keyframes;
* where keyframes are airborne (:func:`freemotion.motion.contacts.airborne_keyframes`: the
  whole body above the ground), the root from the take-off keyframe to the landing keyframe is
  ballistic: a parabola with ``g`` = :data:`~freemotion.body.frames.GRAVITY` vertically and
  constant velocity horizontally through take-off and landing, plus a monotone Hermite
  correction that passes through the airborne keyframes exactly (zero when they are ballistic
  already: the builtin planner puts its flight keyframes on the arc). The take-off and landing
  velocities are carried into the intervals before take-off and after landing
  where they agree with those intervals' direction (capped at three times the interval's mean
  slope to stay monotone); where they do not, they stop at the keyframe (an impact: landing
  and then rising).

The fallback of a joint to hinge-angle interpolation (above) is linear with ``linear`` and the
same monotone Hermite in the hinge angles with ``smooth``.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from freemotion.body.frames import GRAVITY, quat_wxyz_to_xyzw, quat_xyzw_to_wxyz
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip, ClipError
from freemotion.motion.euler import HINGE_ORDERS, align_quat_signs, euler_candidates, wrap_near
from freemotion.motion.splines import (
    hermite_basis,
    hermite_curve,
    monotone_tangents,
    monotone_tangents_from_slopes,
    segments,
)

#: The product's frame rate (the paper interpolates keyframes to 20 fps).
DEFAULT_FPS = 20.0


class Interpolation(str, Enum):
    """How keyframes are filled in (module docstring)."""

    linear = "linear"  # the paper's: linear root, slerp
    smooth = "smooth"  # velocity-smooth Hermite in the tangent space, ballistic flight


DEFAULT_INTERPOLATION = Interpolation.smooth


class InterpolationError(ClipError):
    """Keyframes and intervals that cannot be interpolated."""


def _slerp(key_t: np.ndarray, rots: Rotation, query_t: np.ndarray) -> Rotation:
    if len(key_t) == 1:
        return Rotation.concatenate([rots] * len(query_t)) if len(query_t) > 1 else rots
    return Slerp(key_t, rots)(np.clip(query_t, key_t[0], key_t[-1]))


def _skew(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def _right_jacobian_inv(phi: np.ndarray) -> np.ndarray:
    """(N, 3, 3) inverse right Jacobian of SO(3) at rotation vectors ``phi`` (N, 3)."""
    theta = np.linalg.norm(phi, axis=-1)[:, None, None]
    w = _skew(phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = 1.0 / theta ** 2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    c = np.where(theta < 1e-6, 1.0 / 12.0, c)
    return np.eye(3) + 0.5 * w + c * (w @ w)


def smooth_rotations(key_t: np.ndarray, rots: Rotation, query_t: np.ndarray) -> Rotation:
    """Rotations through ``rots`` (K) at ``key_t``, smooth in angular velocity (module
    docstring), at ``query_t``. Exact at key times."""
    if len(key_t) == 1:
        return _slerp(key_t, rots, query_t)
    dt = np.diff(key_t)
    rel = (rots[:-1].inv() * rots[1:]).as_rotvec()  # (K-1, 3): also in R_k+1's frame
    omega = monotone_tangents_from_slopes(dt, rel / dt[:, None])  # body rates at the keys
    seg, s = segments(key_t, query_t)
    d = dt[seg][:, None]
    m0 = omega[seg] * d
    m1 = np.einsum("nij,nj->ni", _right_jacobian_inv(rel[seg]), omega[seg + 1]) * d
    _, h10, h01, h11 = (h[:, None] for h in hermite_basis(s))
    h = h10 * m0 + h01 * rel[seg] + h11 * m1
    return rots[seg] * Rotation.from_rotvec(h)


def _flight_runs(airborne: np.ndarray) -> list[tuple[int, int]]:
    """(take-off key, landing key) around each run of airborne keys that has both."""
    runs, k, n = [], 1, len(airborne)
    while k < n - 1:
        if airborne[k]:
            j = k
            while j < n - 1 and airborne[j]:
                j += 1
            if not airborne[j]:
                runs.append((k - 1, j))
            k = j
        k += 1
    return runs


def smooth_root_positions(key_t: np.ndarray, root_pos: np.ndarray, query_t: np.ndarray,
                          airborne: np.ndarray | None = None,
                          gravity: float = GRAVITY) -> np.ndarray:
    """(T, 3) root positions (MuJoCo frame, Z up): monotone Hermite, ballistic between the
    take-off and landing keys around airborne keys (module docstring)."""
    if len(key_t) == 1:
        return np.repeat(root_pos[:1], len(query_t), axis=0)
    tangents = monotone_tangents(key_t, root_pos)
    flights = _flight_runs(np.asarray(airborne, dtype=bool)) if airborne is not None else []
    accel = np.array([0.0, 0.0, -gravity])
    def carried(v: np.ndarray, k: int, other: int) -> np.ndarray:
        """The flight's velocity ``v`` at key ``k`` as the tangent of the ground interval
        between keys ``k`` and ``other``: kept where it agrees with that interval's slope
        (capped at three times it, which keeps the interval monotone), zero where it does
        not (an impact stops it)."""
        slope = (root_pos[other] - root_pos[k]) / (key_t[other] - key_t[k])
        return np.where(v * slope > 0, np.sign(slope) * np.minimum(np.abs(v), 3 * np.abs(slope)),
                        0.0)

    for i, j in flights:
        span = key_t[j] - key_t[i]
        v_off = (root_pos[j] - root_pos[i]) / span - 0.5 * accel * span
        v_land = v_off + accel * span
        if i > 0:
            tangents[i] = carried(v_off, i, i - 1)
        if j < len(key_t) - 1:
            tangents[j] = carried(v_land, j, j + 1)
    out = hermite_curve(key_t, root_pos, tangents, query_t)
    for i, j in flights:
        sel = (query_t >= key_t[i]) & (query_t <= key_t[j])
        t0, span = key_t[i], key_t[j] - key_t[i]

        def ballistic(t: np.ndarray, i: int = i, j: int = j, t0: float = t0,
                      span: float = span) -> np.ndarray:
            u = (t - t0)[:, None]
            return (root_pos[i] + (root_pos[j] - root_pos[i]) * u / span
                    - 0.5 * accel * u * (span - u))

        kt = key_t[i:j + 1]
        resid = root_pos[i:j + 1] - ballistic(kt)
        out[sel] = ballistic(query_t[sel]) + hermite_curve(kt, resid, monotone_tangents(
            kt, resid), query_t[sel])
    return out


def interpolate_tracks(key_t: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray,
                       angles: np.ndarray, query_t: np.ndarray,
                       method: Interpolation = Interpolation.linear,
                       airborne: np.ndarray | None = None, gravity: float = GRAVITY,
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
    angles (T, 23, 3) and the ``(key interval, joint row)`` pairs that fell back to linear.

    ``method`` ``smooth`` uses the velocity-smooth curves of the module docstring instead
    (``airborne`` (K,) marks keys in flight for the ballistic root, ``gravity`` in the units
    of the positions over those of the times squared; the fallback is a monotone Hermite in
    the hinge angles)."""
    key_t = np.asarray(key_t, dtype=float)
    query_t = np.asarray(query_t, dtype=float)
    n_keys, n_j = len(key_t), angles.shape[1]
    smooth = Interpolation(method) is Interpolation.smooth and n_keys > 1
    rotations = smooth_rotations if smooth else _slerp
    if smooth:
        pos = smooth_root_positions(key_t, root_pos, query_t, airborne, gravity)
    else:
        pos = np.stack([np.interp(query_t, key_t, root_pos[:, k]) for k in range(3)], axis=1)
    keys_q = align_quat_signs(root_quat)
    q = np.atleast_2d(quat_xyzw_to_wxyz(
        rotations(key_t, Rotation.from_quat(quat_wxyz_to_xyzw(keys_q)), query_t).as_quat()))
    seg = np.clip(np.searchsorted(key_t, query_t, side="right") - 1, 0, max(n_keys - 2, 0))
    if np.dot(q[0], keys_q[seg[0]]) < 0.0:
        q[0] = -q[0]
    q = align_quat_signs(q)
    if smooth:
        flat = angles.reshape(n_keys, -1)
        lin = hermite_curve(key_t, flat, monotone_tangents(key_t, flat),
                            query_t).reshape(len(query_t), n_j, 3)
    else:
        lin = np.stack([np.stack([np.interp(query_t, key_t, angles[:, j, k])
                                  for k in range(3)], axis=1) for j in range(n_j)], axis=1)
    cands = np.empty((len(query_t), n_j, 2, 3))
    for j, order in enumerate(HINGE_ORDERS):
        rot = rotations(key_t, Rotation.from_euler(order, angles[:, j]), query_t)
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
                          fps: float = DEFAULT_FPS, meta: dict | None = None,
                          method: Interpolation | str = DEFAULT_INTERPOLATION,
                          airborne: Sequence[bool] | np.ndarray | None = None) -> Clip:
    """A clip at ``fps`` through keyframe ``poses`` separated by ``intervals_s`` seconds.

    ``method``: :class:`Interpolation` (``smooth`` by default, ``linear`` the paper's).
    ``airborne`` (one per pose) marks keyframes in flight for the smooth method's ballistic
    root (default: :func:`~freemotion.motion.contacts.airborne_keyframes` over flat ground).

    Exact at keyframes (to float precision; the root quaternion may have its sign flipped to
    stay continuous). Raises :class:`InterpolationError` for a wrong number of intervals,
    non-positive or non-finite intervals, keyframes closer than one frame or an unknown
    method."""
    try:
        method = Interpolation(method)
    except ValueError:
        raise InterpolationError(
            f"unknown interpolation {method!r}; use one of "
            f"{', '.join(m.value for m in Interpolation)}") from None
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
    flight = None
    if method is Interpolation.smooth:
        if airborne is None:
            from freemotion.motion.contacts import airborne_keyframes

            flight = airborne_keyframes(poses)
        else:
            flight = np.asarray(airborne, dtype=bool)
            if flight.shape != (len(poses),):
                raise InterpolationError(f"airborne needs one flag per keyframe "
                                         f"({len(poses)}), got {flight.shape}")
    pos, quat, ang, fallback = interpolate_tracks(frames.astype(float), root_pos, root_quat,
                                                  angles, query, method, flight,
                                                  GRAVITY / fps ** 2)  # times are frames
    aligned = align_quat_signs(root_quat)
    pos[frames] = root_pos
    ang[frames] = angles
    quat[frames] = aligned
    info = {"source": "interpolation", "keyframe_frames": frames.tolist(),
            "intervals_s": intervals, "interpolation": method.value,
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
