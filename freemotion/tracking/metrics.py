"""Tracking metrics as in PHC / UHC, between a reference clip and a tracked (simulated) clip.

* A run **fails** when the mean body-position error (over the 24 joints, world frame) exceeds
  :data:`FAIL_DISTANCE` (0.5 m) at any frame, or when the tracked clip ends early (the tracker
  stopped at a fall or a divergence).
* ``mpjpe_mm``: global mean per-joint position error (mm), over all frames and joints compared.
* ``mpjpe_local_mm``: the same after subtracting each clip's pelvis (root-relative).
* ``accel_error``: mean norm of the difference of joint accelerations by second differences,
  in mm/frame² (PHC's definition, at the reference's frame rate).

Frames are compared one to one; the tracked clip must have the reference's frame rate. Where
``freemotion.motion.metrics.plausibility`` exists, its keys (penetration_mm, float_mm, skating_mm,
skating_ratio, jitter) of the tracked clip are added by :func:`clip_metrics`.
"""

from __future__ import annotations

import numpy as np

from freemotion.motion.clip import Clip

#: Mean body-position error (m) above which a frame counts as a tracking failure.
FAIL_DISTANCE = 0.5


def per_frame_error(ref_pos: np.ndarray, sim_pos: np.ndarray) -> np.ndarray:
    """(T,) mean joint distance (m) between (T, J, 3) position arrays."""
    return np.linalg.norm(ref_pos - sim_pos, axis=-1).mean(axis=-1)


def tracking_metrics(reference: Clip, tracked: Clip) -> dict:
    """PHC/UHC tracking metrics of ``tracked`` against ``reference`` (see the module docstring).

    Returns ``success``, ``mpjpe_mm``, ``mpjpe_local_mm``, ``accel_error`` (mm/frame²),
    ``max_error_m`` (worst per-frame mean error), ``failed_frame`` (first failing frame or None),
    ``frames_compared`` and ``frames_reference``."""
    if abs(reference.fps - tracked.fps) > 1e-6:
        raise ValueError(f"frame rates differ: reference {reference.fps} fps, tracked "
                         f"{tracked.fps} fps")
    n = min(reference.num_frames, tracked.num_frames)
    ref = reference.joint_positions()[:n]
    sim = tracked.joint_positions()[:n]
    err = per_frame_error(ref, sim)
    bad = np.flatnonzero(err > FAIL_DISTANCE)
    failed_frame = int(bad[0]) if len(bad) else (n if tracked.num_frames < reference.num_frames
                                                 else None)
    ref_l = ref - ref[:, :1]
    sim_l = sim - sim[:, :1]
    if n >= 3:
        acc_r = ref[2:] - 2 * ref[1:-1] + ref[:-2]
        acc_s = sim[2:] - 2 * sim[1:-1] + sim[:-2]
        accel = float(np.linalg.norm(acc_r - acc_s, axis=-1).mean() * 1000.0)
    else:
        accel = 0.0
    return {
        "success": failed_frame is None,
        "mpjpe_mm": float(err.mean() * 1000.0),
        "mpjpe_local_mm": float(np.linalg.norm(ref_l - sim_l, axis=-1).mean() * 1000.0),
        "accel_error": accel,
        "max_error_m": float(err.max()),
        "failed_frame": failed_frame,
        "frames_compared": int(n),
        "frames_reference": int(reference.num_frames),
    }


def plausibility_metrics(clip: Clip) -> dict:
    """The motion engineer's plausibility metrics of ``clip`` when that module exists, else {}."""
    try:
        from freemotion.motion.metrics import plausibility
    except ImportError:
        return {}
    return dict(plausibility(clip))


def clip_metrics(reference: Clip, tracked: Clip) -> dict:
    """:func:`tracking_metrics` plus :func:`plausibility_metrics` of the tracked clip."""
    out = tracking_metrics(reference, tracked)
    out.update(plausibility_metrics(tracked))
    return out
