"""Tracking metrics between a reference clip and a tracked (simulated) clip (docs/metrics.md).

PHC / UHC's metrics:

* A run is **tracked to the end** unless the mean body-position error (over the 24 joints, world
  frame) exceeds :data:`FAIL_DISTANCE` (0.5 m) at some frame, or the tracked clip ends early (the
  tracker stopped at a fall or a divergence).
* ``mpjpe_mm``: global mean per-joint position error (mm), over all frames and joints compared.
* ``mpjpe_local_mm``: the same after subtracting each clip's pelvis (root-relative).
* ``accel_error``: mean norm of the difference of joint accelerations by second differences,
  in mm/frame² (PHC's definition, at the reference's frame rate).

Posture (ours; PHC's test passes a character that ends the clip bent 30° forward):

* pelvis and torso (``upper_chest`` body) **orientation error**: the angle (degrees) of the
  rotation between the reference's and the tracked body's world orientation, worst and mean;
* **head offset error**: the head's horizontal (x, y) offset from the pelvis in the tracked clip
  minus the same offset in the reference, its norm (m), worst, mean and at the last frame;
* **root height error**: ``|z_pelvis(tracked) - z_pelvis(reference)|`` (m), worst and mean;
* **contact agreement**: over the (frame, foot) pairs where the reference's foot is planted
  (:func:`planted_feet`), the share where the tracked foot is planted too.

``success`` = tracked to the end **and** within :data:`POSTURE_BOUNDS` at every frame compared
(pelvis and torso orientation error, head offset error). Contact agreement is reported, not
bounded (docs/metrics.md says why).

Frames are compared one to one; the tracked clip must have the reference's frame rate. All
positions are in the MuJoCo world frame (Z up, metres). Where
``freemotion.motion.metrics.plausibility`` exists, its keys (penetration_mm, float_mm, skating_mm,
skating_ratio, jitter) of the tracked clip are added by :func:`clip_metrics`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.frames import quat_wxyz_to_xyzw
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip, shared_kinematics

if TYPE_CHECKING:
    pass

#: Mean body-position error (m) above which a frame counts as a tracking failure (PHC).
FAIL_DISTANCE = 0.5
#: Body whose world orientation is "the torso" (the top of the trunk: it carries neck and arms,
#: so a stoop shows in it in full).
TORSO_BODY = "upper_chest"
#: Bound on the pelvis and torso orientation error at every frame (degrees).
MAX_ORIENTATION_ERROR_DEG = 15.0
#: Bound on the head's horizontal offset from the pelvis, tracked minus reference (m).
MAX_HEAD_OFFSET_ERROR_M = 0.08
#: A foot point is *low* when its clearance (height minus its height standing flat in the rest
#: pose: ankle 8.05 cm, toes 2.55 cm) is below this (m); the same 5 cm as the plausibility
#: metrics' contact rule.
PLANT_CLEARANCE_M = 0.05
#: A foot point is *slow* when its speed (3-D, backward difference; forward at frame 0) is
#: below this (m/s).
PLANT_SPEED_M_S = 0.4
#: The foot points: a foot is planted when its ankle or its toe joint is both low and slow.
FOOT_POINTS: dict[str, tuple[str, str]] = {"left": ("left_ankle", "left_toes"),
                                           "right": ("right_ankle", "right_toes")}


@dataclass(frozen=True)
class PostureBounds:
    """What ``success`` asks of the posture besides PHC's test, at every frame compared."""

    orientation_deg: float = MAX_ORIENTATION_ERROR_DEG  # pelvis and torso, each
    head_offset_m: float = MAX_HEAD_OFFSET_ERROR_M


POSTURE_BOUNDS = PostureBounds()


@dataclass(frozen=True)
class TrackingMetrics:
    """Tracking metrics of one tracked clip against its reference (the module docstring; units
    in the names: mm, m, deg; ``accel_error`` in mm/frame²). ``failed_frame`` is PHC's (the
    first frame over :data:`FAIL_DISTANCE`, or the number of frames compared when the tracked
    clip ends early); ``posture_failed_frame`` the first frame outside the posture bounds."""

    success: bool
    tracked_to_end: bool
    within_bounds: bool
    mpjpe_mm: float
    mpjpe_local_mm: float
    accel_error: float
    max_error_m: float
    failed_frame: int | None
    max_pelvis_error_deg: float
    mean_pelvis_error_deg: float
    max_torso_error_deg: float
    mean_torso_error_deg: float
    max_head_offset_error_m: float
    mean_head_offset_error_m: float
    final_head_offset_error_m: float
    max_root_height_error_m: float
    mean_root_height_error_m: float
    contact_agreement: float | None  # None: the reference never plants a foot
    posture_failed_frame: int | None
    failure: str  # why not ``success`` ("" when it is)
    frames_compared: int
    frames_reference: int
    bounds: PostureBounds = POSTURE_BOUNDS

    def to_dict(self) -> dict:
        """The JSON keys (``bounds`` as ``{"orientation_deg": …, "head_offset_m": …}``)."""
        return asdict(self)


# --- pure functions of arrays ---------------------------------------------------------------
def per_frame_error(ref_pos: np.ndarray, sim_pos: np.ndarray) -> np.ndarray:
    """(T,) mean joint distance (m) between (T, J, 3) position arrays."""
    return np.linalg.norm(ref_pos - sim_pos, axis=-1).mean(axis=-1)


def orientation_error_deg(ref: Rotation, sim: Rotation) -> np.ndarray:
    """(T,) angle (degrees) of the rotation taking each ``ref`` orientation to ``sim``'s."""
    return np.degrees((ref.inv() * sim).magnitude())


def head_offset_error_m(ref_pos: np.ndarray, sim_pos: np.ndarray) -> np.ndarray:
    """(T,) norm (m) of the head's horizontal offset from the pelvis in ``sim_pos`` minus that in
    ``ref_pos`` ((T, 24, 3) joint positions, Z up)."""
    head, pelvis = SKELETON.index["head"], SKELETON.index["pelvis"]
    off_r = ref_pos[:, head, :2] - ref_pos[:, pelvis, :2]
    off_s = sim_pos[:, head, :2] - sim_pos[:, pelvis, :2]
    return np.linalg.norm(off_s - off_r, axis=-1)


def planted_feet(joint_pos: np.ndarray, fps: float) -> np.ndarray:
    """(T, 2) whether the left and right foot is planted in each frame of (T, 24, 3) joint
    positions at ``fps``: its ankle or toe joint is low (:data:`PLANT_CLEARANCE_M`) and slow
    (:data:`PLANT_SPEED_M_S`)."""
    from freemotion.body.mjcf import rest_layout

    rest = rest_layout().landmarks
    out = np.zeros((len(joint_pos), len(FOOT_POINTS)), dtype=bool)
    for f, names in enumerate(FOOT_POINTS.values()):
        for n in names:
            p = joint_pos[:, SKELETON.index[n]]
            low = p[:, 2] - rest[n][2] < PLANT_CLEARANCE_M
            if len(p) >= 2:
                step = np.linalg.norm(np.diff(p, axis=0), axis=-1) * fps
                speed = np.concatenate([step[:1], step])
            else:
                speed = np.zeros(len(p))
            out[:, f] |= low & (speed < PLANT_SPEED_M_S)
    return out


def contact_agreement(ref_planted: np.ndarray, sim_planted: np.ndarray) -> float | None:
    """Share of the (frame, foot) pairs planted in ``ref_planted`` that are planted in
    ``sim_planted`` too ((T, 2) booleans); None when the reference plants no foot."""
    n = int(ref_planted.sum())
    return float((ref_planted & sim_planted).sum() / n) if n else None


# --- clips ------------------------------------------------------------------------------------
def body_rotation(clip: Clip, body: str, frames: int | None = None) -> Rotation:
    """World orientation of ``body`` (a skeleton joint's body) in the first ``frames`` frames of
    ``clip``, by MuJoCo forward kinematics."""
    km = shared_kinematics()
    i = SKELETON.index[body]
    n = clip.num_frames if frames is None else frames
    return Rotation.from_matrix(np.stack([km.body_rotations(clip.pose(t))[i] for t in range(n)]))


def measure_tracking(reference: Clip, tracked: Clip,
                     bounds: PostureBounds = POSTURE_BOUNDS) -> TrackingMetrics:
    """:class:`TrackingMetrics` of ``tracked`` against ``reference`` (see the module docstring).
    Raises ValueError when the frame rates differ."""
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

    pelvis = orientation_error_deg(Rotation.from_quat(quat_wxyz_to_xyzw(reference.root_quat[:n])),
                                   Rotation.from_quat(quat_wxyz_to_xyzw(tracked.root_quat[:n])))
    torso = orientation_error_deg(body_rotation(reference, TORSO_BODY, n),
                                  body_rotation(tracked, TORSO_BODY, n))
    head = head_offset_error_m(ref, sim)
    height = np.abs(tracked.root_pos[:n, 2] - reference.root_pos[:n, 2])
    agreement = contact_agreement(planted_feet(ref, reference.fps),
                                  planted_feet(sim, tracked.fps))

    checks = (("pelvis orientation error", pelvis, bounds.orientation_deg, "°"),
              ("torso orientation error", torso, bounds.orientation_deg, "°"),
              ("head offset error", head, bounds.head_offset_m, " m"))
    posture_failed: int | None = None
    why = ""
    for label, values, bound, unit in checks:
        over = np.flatnonzero(values > bound)
        if len(over) and (posture_failed is None or over[0] < posture_failed):
            k = int(over[0])
            posture_failed = k
            why = f"{label} {values[k]:.3g}{unit} > {bound:g}{unit} at frame {k}"
    tracked_to_end = failed_frame is None
    if failed_frame is not None:
        why = (f"mean body error {err[failed_frame]:.2f} m > {FAIL_DISTANCE} m at frame "
               f"{failed_frame}" if failed_frame < n else
               f"tracked clip ends at frame {n} of {reference.num_frames}")
    return TrackingMetrics(
        success=tracked_to_end and posture_failed is None,
        tracked_to_end=tracked_to_end,
        within_bounds=posture_failed is None,
        mpjpe_mm=float(err.mean() * 1000.0),
        mpjpe_local_mm=float(np.linalg.norm(ref_l - sim_l, axis=-1).mean() * 1000.0),
        accel_error=accel,
        max_error_m=float(err.max()),
        failed_frame=failed_frame,
        max_pelvis_error_deg=float(pelvis.max()),
        mean_pelvis_error_deg=float(pelvis.mean()),
        max_torso_error_deg=float(torso.max()),
        mean_torso_error_deg=float(torso.mean()),
        max_head_offset_error_m=float(head.max()),
        mean_head_offset_error_m=float(head.mean()),
        final_head_offset_error_m=float(head[-1]),
        max_root_height_error_m=float(height.max()),
        mean_root_height_error_m=float(height.mean()),
        contact_agreement=agreement,
        posture_failed_frame=posture_failed,
        failure=why,
        frames_compared=int(n),
        frames_reference=int(reference.num_frames),
        bounds=bounds,
    )


def tracking_metrics(reference: Clip, tracked: Clip) -> dict:
    """:func:`measure_tracking` as its JSON-ready dict (:meth:`TrackingMetrics.to_dict`)."""
    return measure_tracking(reference, tracked).to_dict()


def plausibility_metrics(clip: Clip) -> dict:
    """The plausibility metrics of ``clip`` (:func:`freemotion.motion.metrics.plausibility`)."""
    from freemotion.motion.metrics import plausibility

    return dict(plausibility(clip))


def clip_metrics(reference: Clip, tracked: Clip) -> dict:
    """:func:`tracking_metrics` plus :func:`plausibility_metrics` of the tracked clip."""
    out = tracking_metrics(reference, tracked)
    out.update(plausibility_metrics(tracked))
    return out
