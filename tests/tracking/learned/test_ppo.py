"""PPO (model-free) training of the tracker: advantages, reward, a tiny run, resume, bad state."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.tracking.learned.ppo import PPO, RewardWeights, gae, tracking_reward
from freemotion.tracking.metrics import tracking_metrics
from freemotion.tracking.registry import make_tracker


def test_gae_bootstraps_truncations_but_not_failures():
    r = np.ones((1, 3), np.float32)
    v = np.zeros((1, 3), np.float32)
    nv = np.full((1, 3), 10.0, np.float32)
    no = np.zeros((1, 3), bool)
    # No boundary: δ = 1 + γ·10 at every step, accumulated with γλ.
    a = gae(r, v, nv, no, no, gamma=0.5, lam=1.0)
    assert a[0, 2] == pytest.approx(6.0) and a[0, 1] == pytest.approx(6.0 + 0.5 * 6.0)
    # A failure after step 1: no bootstrap there, and nothing flows back across it.
    term = np.array([[False, True, False]])
    a = gae(r, v, nv, term, term, gamma=0.5, lam=1.0)
    assert a[0, 1] == pytest.approx(1.0) and a[0, 0] == pytest.approx(6.0 + 0.5 * 1.0)
    # A truncation (clip end) after step 1 bootstraps but does not accumulate across.
    a = gae(r, v, nv, no, term, gamma=0.5, lam=1.0)
    assert a[0, 1] == pytest.approx(6.0) and a[0, 0] == pytest.approx(6.0 + 0.5 * 6.0)


def test_tracking_reward_is_one_on_the_reference_and_falls_with_the_error():
    rng = np.random.default_rng(0)
    ref = rng.normal(size=(24, 13)).astype(np.float32)
    r, err = tracking_reward(ref, ref)
    assert r == pytest.approx(1.0) and err == 0.0
    shifted = ref.copy()
    shifted[:, :3] += [0.15, 0.0, 0.0]  # the whole body 15 cm off: only the world term drops
    w = RewardWeights()
    r, err = tracking_reward(shifted, ref, w)
    total = w.world + w.local + w.vel
    assert err == pytest.approx(0.15, abs=1e-6)
    assert r == pytest.approx((w.world * np.exp(-1.0) + w.local + w.vel) / total, rel=1e-5)


def test_tiny_ppo_run_checkpoints_resumes_and_rejects_a_broken_state(tmp_path, short_clip):
    clip = tmp_path / "ws.npz"
    short_clip.save(clip)
    out = tmp_path / "ck.pt"
    args = ["train-tracker", str(clip), "--out", str(out), "--config", "tiny", "--action",
            "feedforward", "--method", "ppo", "--eval-every", "0"]
    r = CliRunner().invoke(app, args + ["--max-iters", "1"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout.strip().splitlines()[-1])["iteration"] == 1
    state = PPO.state_path(out)
    assert state.is_file()
    # The resumed run collects in a spawned worker process instead of this one.
    r = CliRunner().invoke(app, args + ["--max-iters", "2", "--resume", "--workers", "1"])
    assert r.exit_code == 0, r.output
    assert "resumed the PPO value network" in r.output
    assert json.loads(r.stdout.strip().splitlines()[-1])["iteration"] == 2
    rows = (tmp_path / "ck.csv").read_text().strip().splitlines()
    assert len(rows) == 3  # header + two iterations, the second one after the resume
    # The trained checkpoint tracks with the learned tracker.
    r = CliRunner().invoke(app, ["track", str(clip), "--tracker", "controlvae", "--policy",
                                 str(out), "--out", str(tmp_path / "trk"), "--json"])
    assert r.exit_code == 0, r.output
    # … this checkpoint: the command's motion is the one the tracker built from it gives, and
    # metrics.json is that motion's verdict.
    direct = make_tracker("controlvae", policy=out).track(short_clip, Scene.flat())
    tracked = Clip.load(tmp_path / "trk" / "motion.npz")
    np.testing.assert_array_equal(tracked.angles, direct.clip.angles)
    np.testing.assert_array_equal(tracked.root_pos, direct.clip.root_pos)
    metrics = json.loads((tmp_path / "trk" / "metrics.json").read_text())
    assert metrics["tracker"] == "controlvae" and metrics["frames"] == tracked.num_frames
    assert metrics["success"] == (direct.success
                                  and tracking_metrics(short_clip, direct.clip)["success"])
    state.write_bytes(b"not a torch file")
    r = CliRunner().invoke(app, args + ["--max-iters", "3", "--resume"])
    assert r.exit_code != 0
    assert "unreadable PPO state" in r.output and "delete it" in r.output
