"""Trackers and metrics on short synthetic clips (few samples; the long runs are the bench)."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from freemotion.physics.metrics import FAIL_DISTANCE, tracking_metrics
from freemotion.physics.sampling_tracker import SamplingTracker
from freemotion.physics.scene import Scene
from freemotion.physics.synthetic import stepping_in_place
from freemotion.physics.tracker import PDTracker, TrackerError, make_tracker


@pytest.fixture(scope="module")
def clip():
    return stepping_in_place()


@pytest.fixture(scope="module")
def runs(clip):
    pd = PDTracker(stop_on_failure=False).track(clip, Scene.flat())
    sampled = SamplingTracker(samples=16, seed=1).track(clip, Scene.flat())
    return pd, sampled


def test_plain_pd_falls_on_stepping(clip, runs):
    pd, _ = runs
    m = tracking_metrics(clip, pd.clip)
    assert not m["success"] and m["max_error_m"] > FAIL_DISTANCE
    assert pd.clip.root_pos[-1, 2] < 0.5  # on the floor


def test_sampling_tracker_keeps_stepping_upright_and_beats_pd(clip, runs):
    pd, sampled = runs
    assert sampled.success, sampled.reason
    assert sampled.clip.num_frames == clip.num_frames
    m = tracking_metrics(clip, sampled.clip)
    m_pd = tracking_metrics(clip, pd.clip)
    assert m["success"]
    assert np.all(sampled.clip.root_pos[:, 2] > 0.85)  # never crouched or fell
    assert m["mpjpe_mm"] < 0.5 * m_pd["mpjpe_mm"]
    assert m["mpjpe_mm"] < 60.0


def test_metrics_on_identical_and_shifted_clips(clip):
    m = tracking_metrics(clip, clip)
    assert m["success"] and m["mpjpe_mm"] == pytest.approx(0.0, abs=1e-9)
    shifted = clip.slice(0)
    shifted.root_pos = shifted.root_pos + np.array([0.1, 0.0, 0.0])
    m = tracking_metrics(clip, type(clip)(clip.fps, shifted.root_pos, clip.root_quat,
                                          clip.angles))
    assert m["mpjpe_mm"] == pytest.approx(100.0, abs=1e-6)
    assert m["mpjpe_local_mm"] == pytest.approx(0.0, abs=1e-6)
    assert m["accel_error"] == pytest.approx(0.0, abs=1e-6)
    short = clip.slice(0, 10)
    assert not tracking_metrics(clip, short)["success"]


def test_registry():
    assert make_tracker("pd").name == "pd"
    with pytest.raises(TrackerError, match="unknown tracker 'nope'"):
        make_tracker("nope")


def test_track_cli_writes_outputs(tmp_path):
    from freemotion.cli import app

    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["track", "synthetic:standing", "--tracker", "sampling",
                                   "--samples", "4", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("success", "mpjpe_mm", "mpjpe_local_mm", "accel_error"):
        assert key in metrics
    assert metrics["success"]
    assert (out / "motion.npz").exists()
