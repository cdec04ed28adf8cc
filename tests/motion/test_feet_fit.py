"""A capture's feet on our skeleton (``retarget``'s foot fit, :data:`MOCAP_RULES`): a standing
foot that tilts or floats is put flat on the ground, a low flight stays a flight, and a
FreeMotion file is left as it is."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.body.kinematics import lowest_geom_point
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip, shared_kinematics
from freemotion.motion.contacts import FOOT_EFFECTORS, MOCAP_RULES, detect_contacts
from freemotion.motion.retarget import fit_feet_to_ground

FPS = 20.0


def _sole_tilt_deg(clip: Clip, foot: str) -> np.ndarray:
    km = shared_kinematics()
    ji = SKELETON.index[foot]
    level = km.body_rotations(Pose.standing())[ji]
    up = np.array([(km.body_rotations(clip.pose(f))[ji] @ level.T)[:, 2]
                   for f in range(clip.num_frames)])
    return np.degrees(np.arccos(np.clip(up[:, 2], -1.0, 1.0)))


def _foot_clearance(clip: Clip) -> np.ndarray:
    """(T,) height of the lowest foot geometry above the ground (m)."""
    km = shared_kinematics()
    m = km.model
    feet = {int(km.layout.body_ids[SKELETON.index[f"{s}_{j}"]]) for s in ("left", "right")
            for j in ("ankle", "toes")}
    geoms = np.array([g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in feet])
    out = []
    for f in range(clip.num_frames):
        km.set_pose(clip.pose(f))
        out.append(lowest_geom_point(m, km.data, geoms))
    return np.array(out)


def _standing_capture(tilt_deg: float, float_m: float, seconds: float = 1.5) -> Clip:
    """Standing, with both soles turned ``tilt_deg`` toes up at the ankles and the whole body
    ``float_m`` above the ground: what a capture whose foot is not ours gives."""
    pose = Pose.standing()
    for side in ("left", "right"):
        pose.angles[SKELETON.index[f"{side}_ankle"] - 1, 0] -= np.radians(tilt_deg)
    pose.root_pos[2] += float_m
    # the arms move (a punch), so the clip is not one pose repeated
    n = int(seconds * FPS)
    poses = []
    for f in range(n):
        p = pose.copy()
        p.angles[SKELETON.index["right_shoulder"] - 1, 1] = -1.2 * np.sin(np.pi * f / n)
        poses.append(p)
    return Clip.from_poses(poses, FPS, {"name": "standing capture"})


@pytest.mark.parametrize("foot", ["left_ankle", "right_ankle"])
def test_a_tilted_floating_standing_foot_is_put_flat_on_the_ground(foot):
    raw = _standing_capture(tilt_deg=15.0, float_m=0.05)
    assert _sole_tilt_deg(raw, foot).min() > 10.0  # the input is what the fit is for
    assert _foot_clearance(raw).min() > 0.03
    fit = fit_feet_to_ground(raw)
    assert _sole_tilt_deg(fit, foot).max() < 1.0
    clear = _foot_clearance(fit)
    assert np.abs(clear).max() < 0.002, clear
    # the arms are the capture's
    arm = SKELETON.index["right_shoulder"] - 1
    np.testing.assert_allclose(fit.angles[:, arm], raw.angles[:, arm], atol=1e-9)


def _hop(apex_m: float, forward_m_s: float = 0.2) -> Clip:
    """Standing 0.5 s, a ballistic hop whose feet rise ``apex_m`` (moving forward slowly), then
    standing again: a running stride's low flight, without the stride."""
    g = 9.81
    flight = 2.0 * np.sqrt(2.0 * apex_m / g)
    t = np.arange(int((1.0 + flight) * FPS) + 1) / FPS
    z = np.where((t > 0.5) & (t < 0.5 + flight),
                 (g * flight / 2) * (t - 0.5) - 0.5 * g * (t - 0.5) ** 2, 0.0)
    x = forward_m_s * np.clip(t - 0.5, 0.0, flight)
    poses = []
    for k in range(len(t)):
        p = Pose.standing()
        p.root_pos[0] += x[k]
        p.root_pos[2] += z[k]
        poses.append(p)
    return Clip.from_poses(poses, FPS, {"name": "hop"})


def test_a_low_flight_is_not_planted():
    clip = _hop(apex_m=0.07)
    clear = _foot_clearance(clip)
    flight = np.flatnonzero(clear > 0.005)
    assert len(flight) >= 3 and clear.max() < MOCAP_RULES.plant_clearance_m  # low enough
    planted = detect_contacts(clip, effectors=FOOT_EFFECTORS, rules=MOCAP_RULES)
    for foot, mask in planted.items():
        assert not mask[flight].any(), foot
        assert mask[:5].all() and mask[-5:].all(), foot  # standing before and after
    fit = fit_feet_to_ground(clip)
    np.testing.assert_allclose(_foot_clearance(fit)[flight], clear[flight], atol=0.003)


def test_a_capture_is_fitted_and_our_own_export_is_not(cmu_bvh):
    from freemotion.motion.export_bvh import clip_to_bvh
    from freemotion.motion.retarget import retarget

    bvh = next(iter(cmu_bvh.values()))
    fitted, plain = retarget(bvh), retarget(bvh, fit_feet=False)
    assert fitted.meta["contacts"]["spans"] and "contacts" not in plain.meta
    # the fit moves the legs only
    legs = {SKELETON.index[f"{s}_{j}"] - 1 for s in ("left", "right")
            for j in ("hip", "knee", "ankle")}
    others = [i for i in range(len(SKELETON.names) - 1) if i not in legs]
    np.testing.assert_allclose(fitted.angles[:, others], plain.angles[:, others], atol=1e-9)
    again = retarget(clip_to_bvh(fitted))
    assert again.meta["name_map"] == "freemotion" and "contacts" not in again.meta
    np.testing.assert_allclose(again.angles, fitted.angles, atol=1e-6)
