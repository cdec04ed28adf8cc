"""Small reference clips made from keyframed hinge angles, for tests and the tracking benchmark.

Each clip is a list of keyframes (time, hinge angles in degrees on top of the standing pose),
eased between keyframes (smoothstep), and then *anchored*: the root is moved, frame by frame, so
that the stance foot's sole stays where it was (forward kinematics), which makes the clips
kinematically consistent with the ground (no foot sliding or penetration on the stance side).

Angles follow the skeleton's MuJoCo-frame hinges: hip ``y`` < 0 swings the thigh forward, knee
``y`` > 0 bends the knee, ankle ``y`` < 0 lifts the toes; hip ``x`` < 0 together with ankle
``x`` > 0 moves the pelvis to the body's left over parallel legs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import Pose
from freemotion.errors import InputError
from freemotion.motion.clip import Clip
from freemotion.motion.io import load_clip

Key = tuple[float, dict[str, dict[str, float]], str]  # (time s, {joint: {axis: deg}}, stance)

_SHIFT = 6.0  # degrees of hip roll that move the pelvis over one foot (≈ 9 cm)


def _shift(deg: float) -> dict[str, dict[str, float]]:
    """Pelvis to the left (deg > 0) or right over parallel legs, feet flat."""
    return {"left_hip": {"x": -deg}, "right_hip": {"x": -deg},
            "left_ankle": {"x": deg}, "right_ankle": {"x": deg}}


def _lift(side: str, hip: float = -35.0, knee: float = 60.0) -> dict[str, dict[str, float]]:
    return {f"{side}_hip": {"y": hip}, f"{side}_knee": {"y": knee},
            f"{side}_ankle": {"y": -(hip + knee)}}


def _merge(*parts: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for p in parts:
        for j, axes in p.items():
            out.setdefault(j, {}).update(axes)
    return out


def keyframe_clip(keys: list[Key], fps: float = 20.0, name: str = "") -> Clip:
    """A clip through ``keys`` (times ascending, the first at 0), eased, anchored on each
    keyframe segment's stance foot (``left``/``right``: that foot's sole stays put)."""
    base = Pose.standing()
    km = KinematicModel()
    times = np.arange(int(round(keys[-1][0] * fps)) + 1) / fps
    key_t = np.array([k[0] for k in keys])
    joints = sorted({j for _, a, _ in keys for j in a})
    poses: list[Pose] = []
    anchor: dict[str, np.ndarray] = {}
    prev_stance = None
    for t in times:
        i = int(np.clip(np.searchsorted(key_t, t, side="right") - 1, 0, len(keys) - 2))
        u = (t - key_t[i]) / max(key_t[i + 1] - key_t[i], 1e-9)
        u = float(np.clip(u, 0.0, 1.0))
        u = u * u * (3 - 2 * u)
        pose = base.copy()
        for j in joints:
            a0, a1 = keys[i][1].get(j, {}), keys[i + 1][1].get(j, {})
            axes = set(a0) | set(a1)
            pose.set_joint(j, {ax: base.joint_angles(j)[ax]
                               + math.radians((1 - u) * a0.get(ax, 0.0) + u * a1.get(ax, 0.0))
                               for ax in axes})
        stance = keys[i][2]
        site = f"{stance}_heel"
        if poses:
            pose.root_pos = poses[-1].root_pos.copy()
        km.set_pose(pose)
        p = km.site_position(site)
        if stance != prev_stance:
            # The new stance foot is planted where it is now (double support at the switch).
            if poses:
                km.set_pose(poses[-1])
                anchor[stance] = km.site_position(site)
                km.set_pose(pose)
            else:
                anchor[stance] = np.array([p[0], p[1], km.site_position(site)[2]])
            prev_stance = stance
        pose.root_pos = pose.root_pos + (anchor[stance] - p)
        poses.append(pose)
    # Put the lowest point of the first frame on the ground.
    low = km.lowest_point(poses[0])
    for frame in poses:
        frame.root_pos[2] -= low
    return Clip.from_poses(poses, fps, {"name": name, "source": "freemotion.tracking.synthetic"})


def standing(seconds: float = 2.0, fps: float = 20.0) -> Clip:
    return keyframe_clip([(0.0, {}, "left"), (seconds, {}, "left")], fps, "standing")


def weight_shift(seconds: float = 3.0, fps: float = 20.0) -> Clip:
    q = seconds / 4
    keys: list[Key] = [(0.0, {}, "left"), (q, _shift(_SHIFT), "left"), (2 * q, {}, "left"),
                       (3 * q, _shift(-_SHIFT), "left"), (4 * q, {}, "left")]
    return keyframe_clip(keys, fps, "weight_shift")


def stepping_in_place(cycles: int = 1, fps: float = 20.0) -> Clip:
    """Shift left, lift and put down the right foot; shift right, the same with the left foot."""
    keys: list[Key] = [(0.0, {}, "left")]
    t = 0.0
    for _ in range(cycles):
        for side, other, sgn in (("right", "left", 1.0), ("left", "right", -1.0)):
            keys += [(t + 0.5, _shift(sgn * _SHIFT), other),
                     (t + 0.85, _merge(_shift(sgn * _SHIFT), _lift(side)), other),
                     (t + 1.2, _shift(sgn * _SHIFT), other)]
            t += 1.2
    keys.append((t + 0.5, {}, keys[-1][2]))
    return keyframe_clip(keys, fps, "stepping_in_place")


def squat(seconds: float = 3.0, depth_deg: float = 60.0, fps: float = 20.0) -> Clip:
    """Hips and knees bend (trunk leaning forward to keep balance) and straighten again."""
    d = depth_deg
    down = _merge({"left_hip": {"y": -d}, "right_hip": {"y": -d},
                   "left_knee": {"y": 1.6 * d}, "right_knee": {"y": 1.6 * d},
                   "left_ankle": {"y": -0.6 * d}, "right_ankle": {"y": -0.6 * d}},
                  {"spine": {"y": 0.25 * d}})
    keys: list[Key] = [(0.0, {}, "left"), (seconds * 0.45, down, "left"),
                       (seconds * 0.55, down, "left"), (seconds, {}, "left")]
    return keyframe_clip(keys, fps, "squat")


#: Clip makers by name; each takes its own length argument first (seconds or cycles) and
#: ``fps``, and called with none gives its default clip at 20 fps.
SYNTHETIC_CLIPS: dict[str, Callable[..., Clip]] = {
    "standing": standing, "weight_shift": weight_shift, "stepping_in_place": stepping_in_place,
    "squat": squat}

#: A clip spec naming a synthetic clip: ``synthetic:NAME``.
SYNTHETIC_PREFIX = "synthetic:"


def clip_from_spec(spec: str | Path) -> Clip:
    """The clip a user named: ``synthetic:NAME`` (a clip of :data:`SYNTHETIC_CLIPS`, made at
    20 fps) or a clip file read by :func:`freemotion.motion.io.load_clip` (``.npz`` or ``.bvh``).

    Raises :class:`~freemotion.errors.InputError` for an unknown synthetic name and
    :class:`~freemotion.motion.io.ClipReadError` (an ``InputError``) for a bad file."""
    text = str(spec)
    if text.startswith(SYNTHETIC_PREFIX):
        name = text.removeprefix(SYNTHETIC_PREFIX)
        if name not in SYNTHETIC_CLIPS:
            raise InputError(f"unknown synthetic clip {name!r}; choose from "
                             f"{', '.join(SYNTHETIC_CLIPS)}")
        return SYNTHETIC_CLIPS[name]()
    return load_clip(spec)
