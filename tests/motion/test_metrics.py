import numpy as np
import pytest

from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.motion.metrics import gait, lowest_points, plausibility


def _standing(n=30, fps=20.0, dz=0.0, vx=0.0, jerk_x=0.0):
    t = np.arange(n) / fps
    poses = []
    for ti in t:
        p = Pose.standing()
        p.root_pos = p.root_pos + np.array([vx * ti + jerk_x * ti ** 3 / 6.0, 0.0, dz])
        poses.append(p)
    return Clip.from_poses(poses, fps)


def _stepping(speed_at, seconds=4.0, fps=20.0):
    """A stiff-legged figure that lifts each foot in turn (a knee bent 70°, two steps a second)
    while its pelvis moves forward at ``speed_at(t)`` m/s."""
    t = np.arange(int(seconds * fps)) / fps
    knee = {s: SKELETON.index[f"{s}_knee"] - 1 for s in ("left", "right")}
    bend = SKELETON.joints[knee["left"] + 1].hinge_order.index("y")
    poses, x = [], 0.0
    for ti in t:
        p = Pose.standing()
        p.root_pos = p.root_pos + np.array([x, 0.0, 0.0])
        x += speed_at(ti) / fps
        if 0.1 <= ti % 0.5 <= 0.35:
            p.angles[knee["left" if ti % 1.0 < 0.5 else "right"], bend] = np.radians(70)
        poses.append(p)
    return Clip.from_poses(poses, fps)


def test_the_cruising_speed_is_the_fastest_gait_cycle_after_a_slow_start():
    # two seconds at 0.5 m/s, then 1.5 m/s: the steps between the first and the last strike
    # average about 1 m/s; the gait's cruising speed is the fast part's
    g = gait(_stepping(lambda t: 0.5 if t < 2.0 else 1.5))
    assert g.strikes == 8 and g.cadence_steps_min == pytest.approx(120, abs=3)
    assert g.cruise_speed_m_s == pytest.approx(1.5)
    assert 0.9 < g.speed_m_s < 1.2
    steady = gait(_stepping(lambda t: 1.2))
    assert steady.cruise_speed_m_s == pytest.approx(1.2) == steady.speed_m_s


def test_the_pelvis_surge_is_the_speed_variation_within_a_gait_cycle():
    # the pelvis speeds up and slows down by 20 % once a cycle (two steps, 1 s): the standard
    # deviation of a sine is its amplitude over sqrt(2); a steady speed-up has no surge
    surging = gait(_stepping(lambda t: 1.2 * (1 + 0.2 * np.sin(2 * np.pi * t))))
    assert surging.pelvis_surge == pytest.approx(0.2 / np.sqrt(2), rel=0.05)
    assert gait(_stepping(lambda t: 0.6 + 0.3 * t)).pelvis_surge == pytest.approx(0.0, abs=1e-6)
    assert gait(_standing()).pelvis_surge is None  # no steps


def test_standing_still_is_all_zeros():
    m = plausibility(_standing())
    assert m["frames"] == 30 and m["fps"] == 20
    for k in ("penetration_mm", "float_mm", "skating_mm", "skating_ratio", "jitter",
              "root_height_range_m"):
        assert m[k] == pytest.approx(0.0, abs=1e-6), k


def test_standing_feet_touch_the_ground_exactly():
    assert lowest_points(_standing(3)) == pytest.approx(0.0, abs=1e-9)


def test_sunk_two_centimetres_gives_fifteen_mm_penetration():
    m = plausibility(_standing(dz=-0.02))
    assert m["penetration_mm"] == pytest.approx(15.0, abs=1e-6)
    assert m["float_mm"] == 0.0


def test_floating_three_centimetres_gives_twenty_five_mm():
    m = plausibility(_standing(dz=0.03))
    assert m["float_mm"] == pytest.approx(25.0, abs=1e-6)
    assert m["penetration_mm"] == 0.0
    # within tolerance: nothing
    assert plausibility(_standing(dz=0.004))["float_mm"] == 0.0


@pytest.mark.parametrize("fps", [20.0, 60.0])
def test_sliding_at_one_metre_per_second(fps):
    m = plausibility(_standing(n=int(2 * fps), fps=fps, vx=1.0))
    assert m["skating_ratio"] == pytest.approx(1.0)
    assert m["skating_ratio_left"] == pytest.approx(1.0)
    assert m["skating_ratio_right"] == pytest.approx(1.0)
    assert m["skating_mm"] == pytest.approx(50.0, rel=1e-6)  # 1 m/s over 1/20 s
    assert m["jitter"] == pytest.approx(0.0, abs=1e-6)
    # slow sliding (0.3 m/s) is below GMD's 0.5 m/s threshold but still slides 15 mm/frame
    slow = plausibility(_standing(n=40, vx=0.3))
    assert slow["skating_ratio"] == 0.0 and slow["skating_mm"] == pytest.approx(15.0, rel=1e-6)


def test_lifted_feet_do_not_skate():
    m = plausibility(_standing(vx=1.0, dz=0.2))
    assert m["skating_ratio"] == 0.0 and m["skating_mm"] == 0.0
    assert m["float_mm"] == pytest.approx(195.0, abs=1e-6)


def test_jitter_of_constant_jerk():
    m = plausibility(_standing(n=40, jerk_x=3.0))  # x = 3 t^3 / 6 -> jerk 3 m/s^3
    assert m["jitter"] == pytest.approx(3.0, rel=1e-6)


def test_root_height_range():
    poses = []
    for i in range(20):
        p = Pose.standing()
        p.root_pos[2] += 0.05 * np.sin(i / 3)
        poses.append(p)
    m = plausibility(Clip.from_poses(poses, 20))
    z = np.array([p.root_pos[2] for p in poses])
    assert m["root_height_range_m"] == pytest.approx(z.max() - z.min())


def test_real_motion_reference(cmu_clips):
    for stem, clip in cmu_clips.items():
        m = plausibility(clip)
        assert m["penetration_mm"] < 2.0, stem
        assert m["float_mm"] < 60.0, stem
        assert m["skating_ratio"] < 0.05, stem
        assert 0 < m["jitter"] < 400, stem
