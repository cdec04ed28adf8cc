"""Tracking metrics on constructed clips whose answers are known by construction."""

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from freemotion.body.frames import quat_wxyz_to_xyzw, quat_xyzw_to_wxyz
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.tracking.metrics import (
    MAX_HEAD_OFFSET_ERROR_M,
    MAX_ORIENTATION_ERROR_DEG,
    PLANT_SPEED_M_S,
    TrackingMetrics,
    measure_tracking,
    planted_feet,
    tracking_metrics,
)
from freemotion.tracking.synthetic import standing

HEAD, PELVIS, SPINE = (SKELETON.index[n] for n in ("head", "pelvis", "spine"))
OLD_KEYS = ("success", "mpjpe_mm", "mpjpe_local_mm", "accel_error", "max_error_m",
            "failed_frame", "frames_compared", "frames_reference")


@pytest.fixture(scope="module")
def still() -> Clip:
    return standing(1.0)  # 21 frames, both feet flat on the ground


def _copy(clip: Clip) -> Clip:
    return Clip(clip.fps, clip.root_pos.copy(), clip.root_quat.copy(), clip.angles.copy())


def _pitch(deg: float) -> Rotation:
    """A forward pitch (about +Y: +Z tips towards +X, the facing direction)."""
    return Rotation.from_euler("y", deg, degrees=True)


def _hinge(joint: str, axis: str) -> tuple[int, int]:
    j = SKELETON.index[joint]
    return j - 1, SKELETON.joints[j].hinge_order.index(axis)


def _horizontal_change(d: np.ndarray, rot: Rotation) -> float:
    """|xy of rot(d) - xy of d|: how far a rotation about d's base moves d's tip horizontally."""
    return float(np.linalg.norm((rot.apply(d) - d)[:2]))


def test_identical_clips_read_zero_and_succeed(still):
    m = measure_tracking(still, still)
    assert isinstance(m, TrackingMetrics) and m.success and m.tracked_to_end and m.within_bounds
    assert m.mpjpe_mm == pytest.approx(0.0, abs=1e-9)
    assert m.max_pelvis_error_deg == pytest.approx(0.0, abs=1e-6)
    assert m.max_torso_error_deg == pytest.approx(0.0, abs=1e-6)
    assert m.max_head_offset_error_m == pytest.approx(0.0, abs=1e-9)
    assert m.max_root_height_error_m == pytest.approx(0.0, abs=1e-12)
    assert m.contact_agreement == 1.0
    assert m.posture_failed_frame is None and m.failure == ""


def test_a_body_pitched_30_degrees_reads_30(still):
    tracked = _copy(still)
    rot = _pitch(30.0) * Rotation.from_quat(quat_wxyz_to_xyzw(still.root_quat))
    tracked.root_quat = quat_xyzw_to_wxyz(rot.as_quat())
    m = measure_tracking(still, tracked)
    assert m.max_pelvis_error_deg == pytest.approx(30.0, abs=1e-6)
    assert m.mean_pelvis_error_deg == pytest.approx(30.0, abs=1e-6)
    assert m.max_torso_error_deg == pytest.approx(30.0, abs=1e-6)  # rigid: the trunk too
    # The head's offset from the pelvis: the rest vector pelvis → head turned by 30°.
    d = still.joint_positions()[0, HEAD] - still.joint_positions()[0, PELVIS]
    assert m.max_head_offset_error_m == pytest.approx(_horizontal_change(d, _pitch(30.0)),
                                                      abs=1e-6)
    assert m.max_head_offset_error_m > 0.25  # ≈ 0.58 m × sin 30°
    assert m.tracked_to_end and not m.success and m.posture_failed_frame == 0
    assert "orientation" in m.failure


def test_a_stoop_at_the_spine_moves_the_torso_and_head_not_the_pelvis(still):
    tracked = _copy(still)
    row, col = _hinge("spine", "y")
    tracked.angles[:, row, col] += math.radians(20.0)
    m = measure_tracking(still, tracked)
    assert m.max_pelvis_error_deg == pytest.approx(0.0, abs=1e-6)
    assert m.max_torso_error_deg == pytest.approx(20.0, abs=1e-6)
    d = still.joint_positions()[0, HEAD] - still.joint_positions()[0, SPINE]
    expected = _horizontal_change(d, _pitch(20.0))
    assert m.max_head_offset_error_m == pytest.approx(expected, abs=1e-6)
    assert m.mean_head_offset_error_m == pytest.approx(expected, abs=1e-6)
    assert m.final_head_offset_error_m == pytest.approx(expected, abs=1e-6)
    # The head moved forward (+X), the way the body faces.
    moved = tracked.joint_positions()[0, HEAD] - still.joint_positions()[0, HEAD]
    assert moved[0] > 0.1


def test_root_height_error_of_a_lifted_body(still):
    tracked = _copy(still)
    tracked.root_pos[5:, 2] += 0.03
    m = measure_tracking(still, tracked)
    assert m.max_root_height_error_m == pytest.approx(0.03, abs=1e-9)
    assert m.mean_root_height_error_m == pytest.approx(0.03 * 16 / 21, abs=1e-9)
    assert m.max_head_offset_error_m == pytest.approx(0.0, abs=1e-9)
    assert m.success  # height is reported, not bounded


def test_contact_agreement_of_a_foot_lifted_in_k_of_n_frames(still):
    n, k = still.num_frames, 5
    assert planted_feet(still.joint_positions(), still.fps).all()  # both feet, every frame
    tracked = _copy(still)
    # Lift the left foot (hip forward, knee bent, foot level) in the last k frames.
    for joint, deg in (("left_hip", -35.0), ("left_knee", 60.0), ("left_ankle", -25.0)):
        row, col = _hinge(joint, "y")
        tracked.angles[n - k:, row, col] += math.radians(deg)
    planted = planted_feet(tracked.joint_positions(), tracked.fps)
    assert planted[:, 1].all() and planted[:n - k, 0].all() and not planted[n - k:, 0].any()
    m = measure_tracking(still, tracked)
    assert m.contact_agreement == pytest.approx((2 * n - k) / (2 * n))


@pytest.mark.parametrize("speed, agreement", [(1.0, 0.0), (0.5 * PLANT_SPEED_M_S, 1.0)])
def test_a_sliding_foot_is_not_planted(still, speed, agreement):
    tracked = _copy(still)
    tracked.root_pos[:, 0] += speed * np.arange(still.num_frames) / still.fps
    assert measure_tracking(still, tracked).contact_agreement == pytest.approx(agreement)


def test_a_tracked_clip_that_ends_pitched_fails_the_success_test():
    ref = standing(2.0)  # 41 frames
    tracked = _copy(ref)
    row, col = _hinge("spine", "y")
    # Upright to frame 30, then stooping 3° a frame: 30° at the last frame (40).
    tracked.angles[30:, row, col] += np.radians(3.0 * np.arange(11))
    m = measure_tracking(ref, tracked)
    assert m.tracked_to_end and m.failed_frame is None  # PHC's test passes it …
    assert m.mpjpe_mm < 100.0
    assert not m.success and not m.within_bounds  # … ours does not
    assert m.max_torso_error_deg == pytest.approx(30.0, abs=1e-6)
    # The first frame out of bounds: the head's offset (≈ 0.5 m × sin θ) passes 0.08 m before
    # the torso's angle passes 15° (frame 36).
    d = ref.joint_positions()[0, HEAD] - ref.joint_positions()[0, SPINE]
    first = next(f for f in range(30, 41)
                 if _horizontal_change(d, _pitch(3.0 * (f - 30))) > MAX_HEAD_OFFSET_ERROR_M)
    assert first < 30 + MAX_ORIENTATION_ERROR_DEG / 3.0
    assert m.posture_failed_frame == first and "head offset" in m.failure
    assert measure_tracking(ref, tracked.slice(0, 31)).success is False  # ends early
    assert measure_tracking(ref.slice(0, 31), tracked.slice(0, 31)).success


def test_the_dict_keeps_the_old_keys_and_adds_the_posture_keys(still):
    d = tracking_metrics(still, still)
    for key in (*OLD_KEYS, "tracked_to_end", "within_bounds", "max_pelvis_error_deg",
                "mean_pelvis_error_deg", "max_torso_error_deg", "mean_torso_error_deg",
                "max_head_offset_error_m", "mean_head_offset_error_m",
                "final_head_offset_error_m", "max_root_height_error_m",
                "mean_root_height_error_m", "contact_agreement", "posture_failed_frame",
                "failure"):
        assert key in d, key
    assert d["bounds"] == {"orientation_deg": MAX_ORIENTATION_ERROR_DEG,
                           "head_offset_m": MAX_HEAD_OFFSET_ERROR_M}
    json.dumps(d)
    with pytest.raises(ValueError, match="frame rates differ"):
        measure_tracking(still, Clip(30.0, still.root_pos, still.root_quat, still.angles))


def test_bench_tracking_reports_posture_per_clip_and_overall():
    from freemotion.tracking.bench import bench_tracking

    res = bench_tracking("pd", clips=["standing"], max_seconds=0.5)
    row = res["clips"][0]
    for key in ("max_torso_error_deg", "max_head_offset_error_m", "contact_agreement",
                "max_pelvis_error_deg", "max_root_height_error_m"):
        assert key in row and key in res, key
    for key in ("success_rate", "mpjpe_mm", "wall_s_per_motion_s", "cpu_s_per_motion_s"):
        assert key in res
    assert res["max_torso_error_deg"] == row["max_torso_error_deg"]
    assert res["bounds"]["orientation_deg"] == MAX_ORIENTATION_ERROR_DEG


def test_learned_bench_reports_posture_per_run_and_resumes_a_killed_run(tmp_path):
    from freemotion.errors import InputError
    from freemotion.tracking.learned.bench import bench_tracking

    results = tmp_path / "runs.jsonl"
    calls: list[str] = []
    res = bench_tracking("pd", cmu_dir=tmp_path, terrain=False, results=results,
                         progress=lambda done, total, run: calls.append(run))
    assert len(res["runs"]) == 4  # the 4 interpolated clips
    for key in ("max_torso_error_deg", "max_head_offset_error_m", "contact_agreement"):
        assert key in res and key in res["by_scene"]["flat"], key
    for key in ("max_torso_error_deg", "contact_agreement", "cpu_s_per_motion_s",
                "wall_s_per_motion_s"):
        assert key in res and all(key in r for r in res["runs"]), key
    assert res["max_torso_error_deg"] == max(r["max_torso_error_deg"] for r in res["runs"])
    assert res["cpu_s_per_motion_s"] > 0.0
    assert calls[:4] == [f"{r['clip']} on flat" for r in res["runs"]]

    # killed after two runs, in the middle of writing the third line
    lines = results.read_text().splitlines()
    assert len(lines) == 4
    results.write_text("\n".join(lines[:2]) + "\n" + lines[2][:40])
    calls.clear()
    again = bench_tracking("pd", cmu_dir=tmp_path, terrain=False, results=results,
                           progress=lambda done, total, run: calls.append(run))
    assert [c for c in calls if c] == [f"{r['clip']} on flat" for r in res["runs"][2:]]
    assert again["runs"][:2] == [json.loads(line) for line in lines[:2]]
    assert [r["mpjpe_mm"] for r in again["runs"]] == pytest.approx(
        [r["mpjpe_mm"] for r in res["runs"]])  # PD is deterministic
    assert len(results.read_text().splitlines()) == 4  # one line per run, none cut short
    calls.clear()
    bench_tracking("pd", cmu_dir=tmp_path, terrain=False, results=results,
                   progress=lambda done, total, run: calls.append(run))
    assert [c for c in calls if c] == []  # all done: nothing runs again
    with pytest.raises(InputError, match="holds runs of pd with options"):
        bench_tracking("sampling", cmu_dir=tmp_path, terrain=False, results=results)

    one = bench_tracking("pd", cmu_dir=tmp_path, terrain=False, clips=["squat"])
    assert [r["clip"] for r in one["runs"]] == ["squat"]
    with pytest.raises(InputError, match="no bench clip named 02_99; the clips are standing"):
        bench_tracking("pd", cmu_dir=tmp_path, terrain=False, clips=["squat", "02_99"])
