import math

import numpy as np
import pytest
import torch

from freemotion.tracking.learned.checkpoint import TrackingCheckpointError, load_checkpoint
from freemotion.tracking.learned.train import RunOptions, Trainer, train


@pytest.fixture(scope="module")
def trained(tmp_path_factory, tiny_model, tiny_train, tasks):
    out = tmp_path_factory.mktemp("run") / "ck.pt"
    tr = Trainer(tasks, tiny_model, tiny_train, seed=0, config_name="tiny")
    # Bounded by iterations only (no wall-clock limit): a slow machine runs the same two.
    ev = train(tr, out, RunOptions(minutes=math.inf, max_iters=2, eval_every=1))
    return out, tr, ev


def test_tiny_run_writes_checkpoint_logs_and_plot(trained):
    out, tr, ev = trained
    assert out.is_file() and out.with_name("ck.pt.buffer.npz").is_file()
    assert out.with_suffix(".csv").read_text().count("\n") == 3  # header + 2 iterations
    assert out.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"
    assert any((out.parent / "ck_tb").iterdir())
    best = load_checkpoint(out.with_name("ck.best.pt"))  # the best-evaluated networks
    assert "optimizers" not in best and len(best["eval_score"]) == 2
    ck = load_checkpoint(out)
    assert ck["counters"]["iteration"] == 2
    assert ck["counters"]["env_steps"] >= 2 * 48
    # The evaluation's success rate is the share of its tasks tracked to the end, and the log
    # keeps it with the iteration it was measured at.
    assert set(ev["per_task"]) == {"ws@flat", "ws@terrain"}
    assert ev["eval_success"] == np.mean(list(ev["per_task"].values()))
    assert ck["history"][-1]["eval_success"] == ev["eval_success"]
    assert math.isfinite(ck["history"][-1]["world_loss"])


def test_checkpoint_tracks_a_short_clip_end_to_end(trained, short_clip):
    from freemotion.physics.scene import Scene
    from freemotion.tracking.base import TrackResult
    from freemotion.tracking.metrics import FAIL_DISTANCE, tracking_metrics
    from freemotion.tracking.registry import make_tracker

    out, _, ev = trained
    trk = make_tracker("controlvae", policy=out)
    res = trk.track(short_clip, Scene.flat())
    assert isinstance(res, TrackResult)
    assert res.clip.num_frames >= 1 and res.clip.fps == short_clip.fps
    assert res.motion_s > 0 and res.wall_s > 0
    # The tracker's verdict (tracked to the end) agrees with the independent PHC-style part of
    # the metrics, and with the trainer's own evaluation of the same checkpoint on the same task;
    # the metrics' success also asks for the posture bounds, which a tiny policy need not meet.
    m = tracking_metrics(short_clip, res.clip)
    assert res.success == m["tracked_to_end"] == ev["per_task"]["ws@flat"]
    assert m["success"] == (m["tracked_to_end"] and m["within_bounds"])
    if res.success:
        assert res.clip.num_frames == short_clip.num_frames and m["max_error_m"] <= FAIL_DISTANCE
    else:
        assert res.clip.num_frames <= res.failed_frame + 1 < short_clip.num_frames
    assert res.info["checkpoint"] == str(out) and res.info["action_mode"] == "residual"


def test_resume_continues_from_the_saved_step(trained, tiny_model, tiny_train, tasks):
    out, tr, _ = trained
    tr2 = Trainer(tasks, tiny_model, tiny_train, seed=5)
    tr2.load(out)
    assert tr2.counters.iteration == 2
    assert tr2.counters.env_steps == tr.counters.env_steps
    assert len(tr2.buffer) == len(tr.buffer)
    assert [len(h) for h in tr2.history] == [len(h) for h in tr.history]
    assert np.allclose(tr2.err_stats[0], tr.err_stats[0])
    for a, b in zip(tr2.policy.parameters(), tr.policy.parameters(), strict=True):
        assert torch.equal(a, b.cpu())
    assert tr2.opt_policy.state_dict()["state"]  # optimiser moments restored
    log = tr2.iteration()
    assert log.iteration == 3


def test_resume_with_another_model_config_is_refused(trained, tiny_train, tasks):
    from dataclasses import replace

    out, tr, _ = trained
    other = Trainer(tasks, replace(tr.model_cfg, decoder_hidden=48), tiny_train)
    with pytest.raises(TrackingCheckpointError, match="model config"):
        other.load(out)


def test_corrupted_checkpoints_give_clear_errors(trained, tmp_path):
    from freemotion.tracking.learned.policy_tracker import ControlVAETracker

    out, _, _ = trained
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"this is not a checkpoint" * 10)
    with pytest.raises(TrackingCheckpointError, match="not a readable tracker checkpoint"):
        ControlVAETracker(garbage)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(out.read_bytes()[:5000])
    with pytest.raises(TrackingCheckpointError, match="expected"):
        ControlVAETracker(truncated)
    ck = torch.load(out, weights_only=True)
    ck["format"] = "something/9"
    torch.save(ck, tmp_path / "fmt.pt")
    with pytest.raises(TrackingCheckpointError, match="freemotion.controlvae/1"):
        ControlVAETracker(tmp_path / "fmt.pt")
    ck = torch.load(out, weights_only=True)
    ck["model_config"]["decoder_hidden"] = 64
    torch.save(ck, tmp_path / "shape.pt")
    with pytest.raises(TrackingCheckpointError, match="do not fit"):
        ControlVAETracker(tmp_path / "shape.pt")
    with pytest.raises(TrackingCheckpointError, match="no checkpoint file"):
        ControlVAETracker(tmp_path / "missing.pt")


def test_cuda_request_without_cuda_is_a_clear_error(tiny_model, tiny_train, tasks):
    from freemotion.tracking.learned.train import TrainingError

    if torch.cuda.is_available():
        pytest.skip("CUDA is available here")
    with pytest.raises(TrainingError, match="no CUDA device"):
        Trainer(tasks, tiny_model, tiny_train, device="cuda")


def test_start_frames_favour_weak_frames(tiny_model, tiny_train, tasks):
    tr = Trainer(tasks, tiny_model, tiny_train, seed=3)
    for e in tr.err_stats:
        e[:] = 0.0
    tr.err_stats[1][7] = 5.0
    eps = tr.plan_episodes(400)
    share = np.mean([(e.task == 1 and e.start == 7) for e in eps])
    assert share > 0.5


def test_distillation_learns_from_expert_labels_and_saves_a_tracker(tmp_path, tiny_model,
                                                                    tiny_train, tasks, short_clip):
    from freemotion.physics.scene import Scene
    from freemotion.tracking.learned.distill import DistillConfig, Distiller
    from freemotion.tracking.learned.policy_tracker import ControlVAETracker

    tr = Trainer(tasks[:1], tiny_model, tiny_train, seed=4)
    cfg = DistillConfig(episodes_per_iter=1, episode_len=4, samples=6, horizon=0.2, updates=3,
                        batch=4, threads=1)
    d = Distiller(tr, cfg)
    logs = [d.iteration() for _ in range(2)]
    assert len(d.data["expert"]) == sum(int(h.mean_episode_len) for h in logs)
    assert all(np.isfinite(h.policy_loss) for h in logs)
    out = tr.save(tmp_path / "distilled.pt")
    d.save(out)
    # A resumed run keeps every expert label; a broken data file is a clear error.
    again = Distiller(Trainer(tasks[:1], tiny_model, tiny_train, seed=4), cfg)
    assert again.load(out) == len(d.data["expert"])
    assert np.array_equal(np.stack(again.data["expert"]), np.stack(d.data["expert"]))
    Distiller.data_path(out).write_bytes(b"not an npz")
    with pytest.raises(TrackingCheckpointError, match="distillation data"):
        again.load(out)
    res = ControlVAETracker(out).track(short_clip.slice(0, 8), Scene.flat())
    assert res.clip.num_frames >= 1
