"""The distillation label study: label noise of the sampling expert, predictability of labels."""

import numpy as np
import pytest
from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
from freemotion.tracking.learned.label_study import label_predictability, label_spread
from freemotion.tracking.sampling import SamplingConfig


def test_label_spread_replans_from_the_same_state(short_clip):
    res = label_spread(short_clip, seeds=3, every=6, cfg=SamplingConfig(samples=4, threads=1))
    assert res["probes"] == 3 and res["seeds"] == 3  # windows 6, 12, 18 of the 1 s clip
    # Different random streams from one state give different first actions, but close ones.
    assert 0.0 < res["seed_std_rad"] < 0.2
    # The search moves the labels off the nominal plan, and its warm start remembers that.
    assert 0.001 < res["mean_label_offset_rad"] < 0.1 and 0.001 < res["warm_start_rad"] < 0.1
    # Without search noise every stream gives the nominal plan: no spread, no offset, no memory.
    calm = label_spread(short_clip, seeds=3, every=6,
                        cfg=SamplingConfig(samples=4, threads=1, noise=0.0))
    assert calm["probes"] == 3 and calm["seed_std_rad"] < 1e-9
    assert calm["mean_label_offset_rad"] < 1e-6 and calm["warm_start_rad"] == 0.0


def _data(tmp_path, tasks, labels):
    t = tasks[0]
    n = t.num_frames - 1
    path = tmp_path / "d.distill.npz"
    base = t.action_base("feedforward")[1:]
    np.savez(path, state=t.ref_states[:-1], hm=t.ref_hm[:-1], target=t.ref_states[1:],
             target_hm=t.ref_hm[1:], ref_a=base, expert=base + labels(t.ref_states[:-1], n))
    return path


def test_label_predictability_finds_a_function_of_the_state_and_not_noise(tmp_path, tasks):
    # Labels that are a function of the pelvis height are mostly explained (0.82 after 200
    # steps, 0.91 after 400; pure noise -0.71 and -0.82) …
    f = lambda s, n: np.repeat(5.0 * (s[:, :1, 2] - s[:, 0, 2].mean()), 69, axis=1)  # noqa: E731
    res = label_predictability(_data(tmp_path, tasks, f), steps=200)
    assert res["labels"] == tasks[0].num_frames - 1 and res["explained_fraction"] > 0.5
    # … pure noise is not.
    rng = np.random.default_rng(0)
    g = lambda s, n: rng.normal(0.0, 0.02, (n, 69)).astype(np.float32)  # noqa: E731
    res = label_predictability(_data(tmp_path, tasks, g), steps=200)
    assert res["explained_fraction"] < 0.2


def test_label_study_rejects_a_broken_file(tmp_path):
    bad = tmp_path / "x.distill.npz"
    bad.write_bytes(b"nope")
    with pytest.raises(TrackingCheckpointError, match="not a distillation data file"):
        label_predictability(bad)
    r = CliRunner().invoke(app, ["bench", "distill-labels", "--clip", str(tmp_path / "no.bvh")])
    assert r.exit_code != 0 and "no.bvh" in r.output
