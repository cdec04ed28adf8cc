"""``track_to_folder`` (what ``freemotion track`` does) and ``clip_from_spec``."""

from __future__ import annotations

import json

import pytest

from freemotion.errors import InputError
from freemotion.motion.clip import Clip
from freemotion.motion.io import ClipReadError
from freemotion.physics.scene import SceneError
from freemotion.tracking.base import TrackerError
from freemotion.tracking.run import TrackOptions, track_to_folder
from freemotion.tracking.synthetic import SYNTHETIC_CLIPS, clip_from_spec


def test_clip_from_spec_reads_synthetic_names_and_files(tmp_path):
    squat = clip_from_spec("synthetic:squat")
    assert squat.num_frames == SYNTHETIC_CLIPS["squat"]().num_frames
    squat.slice(0, 4).save(tmp_path / "s.npz")
    assert clip_from_spec(tmp_path / "s.npz").num_frames == 4
    with pytest.raises(InputError, match="unknown synthetic clip 'hop'; choose from standing"):
        clip_from_spec("synthetic:hop")
    with pytest.raises(ClipReadError, match="no such file"):
        clip_from_spec(str(tmp_path / "none.bvh"))


def test_options_reach_only_the_tracker_that_takes_them():
    opts = TrackOptions(samples=8, seed=3, policy=None)
    assert opts.tracker_options("sampling") == {"samples": 8, "seed": 3}
    assert opts.tracker_options("pd") == {}
    assert TrackOptions(policy="ck.pt").tracker_options("controlvae") == {"policy": "ck.pt"}
    assert TrackOptions(tracker="pd", samples=8).make_tracker().name == "pd"


def test_track_to_folder_writes_the_run_and_reports_its_stages(tmp_path):
    seen: list[tuple[str, int, int | None]] = []
    out = tmp_path / "run"
    run = track_to_folder("synthetic:standing", out, scene="flat",
                          options=TrackOptions(tracker="pd", video=True, video_size=24),
                          progress=lambda stage, done, total: seen.append((stage, done, total)))
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics == json.loads(json.dumps(run.to_dict()))
    assert list(metrics)[0] == "success"  # in place of clip_metrics' own verdict
    # The keys ``freemotion track`` always wrote: clip_metrics' keys, then the run's.
    assert list(metrics) == [*run.metrics, "tracker", "reason", "wall_s", "motion_s",
                             "wall_s_per_motion_s", "cpu_s", "cpu_s_per_motion_s", "scene",
                             "video", "notes"]
    assert metrics["notes"] == [] and metrics["reason"] == run.reason
    # CPU seconds are measured (the process's, over the tracking loop), beside the wall's
    assert metrics["cpu_s"] > 0 and metrics["cpu_s_per_motion_s"] == pytest.approx(
        metrics["cpu_s"] / metrics["motion_s"])
    assert metrics["tracker"] == "pd" and metrics["scene"]["type"] == "flat"
    assert metrics["mpjpe_mm"] == pytest.approx(run.mpjpe_mm) and run.success == metrics["success"]
    ref = SYNTHETIC_CLIPS["standing"]()
    assert Clip.load(out / "motion.npz").num_frames == ref.num_frames
    assert (out / "motion.bvh").read_text().startswith("HIERARCHY")
    assert (out / metrics["video"]).stat().st_size > 0
    stages = list(dict.fromkeys(s for s, _, _ in seen))
    assert stages == [f"tracking {ref.duration:.1f} s (pd)", f"rendering {metrics['video']}"]
    render = [(d, t) for s, d, t in seen if s == stages[1]]
    assert render[0] == (0, ref.num_frames) and render[-1] == (ref.num_frames, ref.num_frames)


@pytest.mark.parametrize("clip, scene, tracker, error", [
    ("synthetic:hop", "flat", "pd", InputError),
    ("synthetic:standing", "moon", "pd", SceneError),
    ("synthetic:standing", "flat", "nope", TrackerError),
])
def test_bad_input_raises_before_anything_is_written(tmp_path, clip, scene, tracker, error):
    with pytest.raises(error):
        track_to_folder(clip, tmp_path / "run", scene=scene, options=TrackOptions(tracker=tracker))
    assert not (tmp_path / "run").exists()
