import json
import math

import pytest
from typer.testing import CliRunner

from freemotion.cli import app


def test_train_tracker_command_writes_a_resumable_checkpoint(tmp_path, short_clip):
    clip = tmp_path / "ws.npz"
    short_clip.save(clip)
    out = tmp_path / "ck.pt"
    args = ["train-tracker", str(clip), "--out", str(out), "--max-iters", "1",
            "--config", "tiny", "--action", "residual", "--eval-every", "0",
            "--export", str(tmp_path / "small.pt")]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert summary["iteration"] == 1
    manifest = json.loads((tmp_path / "small.json").read_text())
    assert manifest["clips"][0]["clip_hash"] and manifest["iterations"] == 1
    r = CliRunner().invoke(app, args[:5] + ["2", "--resume", "--config", "tiny",
                                            "--action", "residual", "--eval-every", "0"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout.strip().splitlines()[-1])["iteration"] == 2
    # The physics package's track command runs the learned tracker from this checkpoint.
    r = CliRunner().invoke(app, ["track", str(clip), "--tracker", "controlvae", "--policy",
                                 str(out), "--out", str(tmp_path / "trk"), "--json"])
    assert r.exit_code == 0, r.output
    metrics = json.loads((tmp_path / "trk" / "metrics.json").read_text())
    assert metrics["tracker"] == "controlvae" and "mpjpe_mm" in metrics


def test_train_tracker_reports_bad_inputs(tmp_path):
    r = CliRunner().invoke(app, ["train-tracker", str(tmp_path / "nope.npz"), "--out",
                                 str(tmp_path / "ck.pt")])
    assert r.exit_code == 2
    assert "no such clip" in r.output


def test_default_checkpoint_loads_and_is_small():
    from freemotion.tracking.learned.policy_tracker import DEFAULT_CHECKPOINT, ControlVAETracker

    assert DEFAULT_CHECKPOINT.is_file(), (
        "the package ships freemotion/tracking/learned/checkpoints/default.pt")
    assert DEFAULT_CHECKPOINT.stat().st_size <= 20 * 2**20
    trk = ControlVAETracker()
    assert trk.policy.cfg.experts == 6
    manifest = json.loads(DEFAULT_CHECKPOINT.with_suffix(".json").read_text())
    assert (manifest["command"].startswith("freemotion train-tracker")
            or "train-tracker" in manifest["command"])
    assert manifest["clips"]


def test_bench_controlvae_measures_any_tracker_on_the_same_runs(tmp_path):
    # An empty CMU folder leaves the physics package's interpolated clips (4 on flat ground).
    args = ["bench", "controlvae", "--cmu", str(tmp_path), "--flat-only", "--json"]
    r = CliRunner().invoke(app, args + ["--tracker", "pd"])
    assert r.exit_code == 0, r.output
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["tracker"] == "pd" and len(res["runs"]) == 4
    assert set(res["by_scene"]) == {"flat"} and set(res["by_source"]) == {"interpolated"}
    # Plain PD holds the two standing clips and falls in the stepping and the squat (as
    # tests/tracking/test_tracking.py finds for the stepping): half of the runs succeed.
    success = {r["clip"]: r["success"] for r in res["runs"]}
    assert success == {"standing": True, "weight_shift": True, "stepping_in_place": False,
                       "squat": False}
    assert all(r["failed_frame"] is not None and r["reason"] for r in res["runs"]
               if not r["success"])
    assert res["success_rate"] == res["by_scene"]["flat"]["success_rate"] == 0.5
    assert res["by_source"]["interpolated"]["runs"] == 4
    assert math.isfinite(res["mpjpe_mm"]) and math.isfinite(res["wall_s_per_motion_s"])
    r = CliRunner().invoke(app, args + ["--tracker", "nope"])
    assert r.exit_code != 0
    assert "unknown tracker 'nope'" in r.output and "sampling" in r.output


@pytest.mark.parametrize("name", ["weight_shift", "squat"])
def test_default_checkpoint_tracks_interpolated_clips_to_the_end_within_the_bounds(name):
    # docs/tracking.md: the shipped student tracks interpolated keyframe clips (measured on
    # this commit: weight shift 17 mm, squat 12 mm, both well inside the posture bounds).
    from freemotion.physics.scene import Scene
    from freemotion.tracking.metrics import measure_tracking
    from freemotion.tracking.registry import make_tracker
    from freemotion.tracking.synthetic import SYNTHETIC_CLIPS

    clip = SYNTHETIC_CLIPS[name]()
    res = make_tracker("controlvae").track(clip, Scene.flat())
    assert res.success and res.clip.num_frames == clip.num_frames, res.reason
    m = measure_tracking(clip, res.clip)
    assert m.success, m.failure
    assert m.mpjpe_mm < 30.0
    assert res.info["checkpoint"].endswith("default.pt")
