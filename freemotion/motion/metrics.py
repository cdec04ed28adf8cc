"""Physical-plausibility metrics of a clip (definitions, formulas and units: docs/metrics.md).

All metrics are computed at :data:`METRIC_FPS` (clips at other rates are resampled first, so
per-frame quantities are comparable), in the MuJoCo world frame (Z up, metres), against the
ground plane z = 0.

* ``penetration_mm``: mean over frames of ``max(0, -h_t - tol)``, ``h_t`` the lowest point of
  the body geometry in frame t, ``tol`` = 5 mm (PhysDiff's tolerance).
* ``float_mm``: mean over frames of ``max(0, h_t - tol)``.
* ``skating_mm``: mean horizontal displacement per frame (mm) of the foot points (ankle and toe
  joints) while in contact; a point is in contact from frame t to t+1 when its clearance (its
  height minus its height when standing flat) is below 5 cm in both frames.
* ``skating_ratio``: GMD's skating ratio: fraction of (foot, frame transition) pairs in which
  the toe joint is below 5 cm in both frames and moves horizontally faster than 0.5 m/s.
* ``jitter``: mean norm of the joints' third finite difference (jerk), m/s³.
* ``root_height_range_m``: max minus min of the pelvis height (m).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from freemotion.body.mjcf import rest_layout
from freemotion.motion.clip import Clip, shared_kinematics

if TYPE_CHECKING:
    pass

#: Frame rate the metrics are computed at (the product's rate).
METRIC_FPS = 20.0
#: PhysDiff's ground tolerance (metres).
GROUND_TOL_M = 0.005
#: Foot contact: clearance below this in both adjacent frames (metres).
CONTACT_CLEARANCE_M = 0.05
#: GMD skating ratio: toe height threshold (m) and horizontal speed threshold (m/s).
GMD_HEIGHT_M = 0.05
GMD_SPEED_M_S = 0.5
FOOT_POINTS = ("left_ankle", "left_toes", "right_ankle", "right_toes")
TOE_JOINTS = ("left_toes", "right_toes")

def lowest_points(clip: Clip) -> np.ndarray:
    """(T,) lowest world z (m) of the humanoid's geometry in each frame (MuJoCo FK)."""
    km = shared_kinematics()
    return np.array([km.lowest_point(clip.pose(i)) for i in range(clip.num_frames)])


def _rest_heights(names: tuple[str, ...]) -> np.ndarray:
    layout = rest_layout()
    return np.array([layout.landmarks[n][2] for n in names])


def plausibility(clip: Clip) -> dict:
    """The metrics of docs/metrics.md as a JSON-ready dict (see the module docstring)."""
    from freemotion.body.skeleton import SKELETON
    from freemotion.motion.interpolate import resample

    c = resample(clip, METRIC_FPS)
    fps = c.fps
    h = lowest_points(c)
    joints = c.joint_positions()  # (T, 24, 3)
    penetration = np.maximum(0.0, -h - GROUND_TOL_M)
    floating = np.maximum(0.0, h - GROUND_TOL_M)

    fi = [SKELETON.index[n] for n in FOOT_POINTS]
    feet = joints[:, fi]  # (T, 4, 3)
    clearance = feet[:, :, 2] - _rest_heights(FOOT_POINTS)
    if c.num_frames >= 2:
        slide = np.linalg.norm(np.diff(feet[:, :, :2], axis=0), axis=-1)  # (T-1, 4)
        low = clearance < CONTACT_CLEARANCE_M
        contact = low[:-1] & low[1:]
        skating_mm = 1000.0 * float(slide[contact].mean()) if contact.any() else 0.0
        ti = [SKELETON.index[n] for n in TOE_JOINTS]
        toes = joints[:, ti]
        speed = np.linalg.norm(np.diff(toes[:, :, :2], axis=0), axis=-1) * fps  # (T-1, 2)
        below = toes[:, :, 2] < GMD_HEIGHT_M
        skate = below[:-1] & below[1:] & (speed > GMD_SPEED_M_S)
        ratio_per_foot = skate.mean(axis=0)
    else:
        skating_mm, ratio_per_foot = 0.0, np.zeros(2)
    if c.num_frames >= 4:
        jerk = np.diff(joints, n=3, axis=0) * fps ** 3
        jitter = float(np.linalg.norm(jerk, axis=-1).mean())
    else:
        jitter = 0.0
    return {
        "frames": int(c.num_frames),
        "fps": float(fps),
        "penetration_mm": 1000.0 * float(penetration.mean()),
        "float_mm": 1000.0 * float(floating.mean()),
        "skating_mm": skating_mm,
        "skating_ratio": float(ratio_per_foot.mean()),
        "skating_ratio_left": float(ratio_per_foot[0]),
        "skating_ratio_right": float(ratio_per_foot[1]),
        "jitter": jitter,
        "root_height_range_m": float(np.ptp(c.root_pos[:, 2])),
        "lowest_point_median_m": float(np.median(h)),
    }


#: Foot strike: a foot's clearance falls below this (m) …
STRIKE_LOW_M = 0.03
#: … after it had risen above this since its last strike (m).
STRIKE_HIGH_M = 0.06


@dataclass(frozen=True)
class GaitMetrics:
    """How a clip moves as a gait (docs/metrics.md, "Gait"): mean horizontal pelvis speed
    (m/s; between the first and the last foot strike when there are three or more); cadence
    (foot strikes per minute, None with fewer than three strikes); cruising speed (the
    fastest gait cycle's mean horizontal pelvis speed, a cycle being two steps, from a foot
    strike to the next but one, m/s; None with fewer than three strikes: a clip that starts
    and stops at rest gets up to its gait's speed over its first steps, and this is that
    speed); pelvis surge (the coefficient of variation of the horizontal pelvis speed within
    a gait cycle, frame by frame about its running mean over one cycle, median over the
    cycles; None with fewer than three strikes: a walker's pelvis slows a little over
    mid-stance and speeds up into double support, CMU walk 0.09, run 0.07); pelvis bob (median
    over steps of the pelvis height range within a step, m; None without steps); arm swing
    (fore-aft range, 5th to 95th percentile, of each wrist relative
    to the pelvis along the heading, mean of both arms, m); the correlation of the arms'
    fore-aft difference with the feet's (negative: the arms swing opposite to the legs; None
    when either does not move); the mean forward lean of the torso (pelvis to neck against
    the vertical, deg, relative to the standing pose; over the steps when there are three
    strikes or more) and the number of foot strikes."""

    speed_m_s: float
    cadence_steps_min: float | None
    cruise_speed_m_s: float | None
    pelvis_surge: float | None
    pelvis_bob_m: float | None
    arm_swing_m: float
    arm_leg_correlation: float | None
    torso_lean_deg: float
    strikes: int

    def to_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v)
                for k, v in self.__dict__.items()}


def foot_strikes(clip: Clip) -> list[int]:
    """Sorted frames at which a foot strikes the ground (:data:`STRIKE_LOW_M` after
    :data:`STRIKE_HIGH_M`, the foot's clearance being its lowest of ankle and toe joint above
    their standing heights, measured from its own 5th percentile)."""
    from freemotion.body.skeleton import SKELETON

    joints = clip.joint_positions()
    out: list[int] = []
    for side in ("left", "right"):
        names = (f"{side}_ankle", f"{side}_toes")
        idx = [SKELETON.index[n] for n in names]
        clear = (joints[:, idx, 2] - _rest_heights(names)).min(axis=1)
        clear -= np.percentile(clear, 5)  # from the foot's own ground level (mocap floats)
        raised = False
        for t, c in enumerate(clear):
            if c > STRIKE_HIGH_M:
                raised = True
            elif c < STRIKE_LOW_M and raised:
                out.append(t)
                raised = False
    return sorted(out)


def _corr(a: np.ndarray, b: np.ndarray) -> float | None:
    if len(a) < 3 or np.std(a) < 1e-6 or np.std(b) < 1e-6:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def _surge(step: np.ndarray, a: int, b: int) -> float:
    """Coefficient of variation of the per-frame distances ``step[a:b]`` (a gait cycle) about
    their running mean over a centred window one cycle long (shrunk symmetrically at the
    clip's ends): a cycle that speeds up or slows down steadily has no surge."""
    half = (b - a) // 2
    cum = np.concatenate([[0.0], np.cumsum(step)])
    t = np.arange(a, b)
    h = np.minimum(half, np.minimum(t, len(step) - 1 - t))
    mean = (cum[t + h + 1] - cum[t - h]) / (2 * h + 1)
    return float(np.std(step[a:b] - mean) / max(float(np.mean(step[a:b])), 1e-9))


def gait(clip: Clip) -> GaitMetrics:
    """:class:`GaitMetrics` of a clip (computed at :data:`METRIC_FPS`, MuJoCo frame)."""
    from freemotion.body.skeleton import SKELETON
    from freemotion.motion.interpolate import resample

    c = resample(clip, METRIC_FPS)
    j = c.joint_positions()
    ix = SKELETON.index
    n = c.num_frames
    strikes = foot_strikes(c)
    step = np.linalg.norm(np.diff(c.root_pos[:, :2], axis=0), axis=1)  # per frame (m)
    cadence = bob = cruise = surge = None
    lo, hi = 0, n
    if len(strikes) >= 3:
        cycles = list(zip(strikes[:-2], strikes[2:], strict=True))
        cadence = 60.0 * (len(strikes) - 1) / ((strikes[-1] - strikes[0]) / c.fps)
        bob = float(np.median([np.ptp(c.root_pos[a:b + 1, 2])
                               for a, b in zip(strikes[:-1], strikes[1:], strict=True)]))
        lo, hi = strikes[0], strikes[-1] + 1
        cruise = float(max(step[a:b].sum() / (b - a) for a, b in cycles) * c.fps)
        surge = float(np.median([_surge(step, a, b) for a, b in cycles]))
    speed = float(step[lo:hi - 1].mean() * c.fps) if hi - lo > 1 else 0.0
    lateral = j[:, ix["left_hip"]] - j[:, ix["right_hip"]]
    lateral[:, 2] = 0.0
    forward = np.cross(lateral, np.array([0.0, 0.0, 1.0]))
    forward /= np.maximum(np.linalg.norm(forward, axis=1, keepdims=True), 1e-9)

    def ahead(name: str) -> np.ndarray:
        return np.einsum("ti,ti->t", j[:, ix[name]] - j[:, 0], forward)[lo:hi]

    wl, wr = ahead("left_wrist"), ahead("right_wrist")
    swing = float(np.mean([np.percentile(w, 95) - np.percentile(w, 5) for w in (wl, wr)]))
    corr = _corr(wl - wr, ahead("left_ankle") - ahead("right_ankle"))
    trunk = j[:, ix["neck"]] - j[:, 0]
    rest = rest_layout().landmarks
    up = rest["neck"] - rest["pelvis"]  # the standing trunk leans a little: that is upright
    lean = np.degrees(np.arctan2(np.einsum("ti,ti->t", trunk, forward), trunk[:, 2])
                      - np.arctan2(up[0], up[2]))
    return GaitMetrics(speed, cadence, cruise, surge, bob, swing, corr, float(lean[lo:hi].mean()),
                       len(strikes))
