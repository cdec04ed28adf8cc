"""``train_tracker`` (what ``freemotion train-tracker`` does): options, observer, summary."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import replace

import pytest

from freemotion.motion.io import ClipReadError
from freemotion.tracking.learned.config import ConfigError
from freemotion.tracking.learned.data import TrackingDataError
from freemotion.tracking.learned.run import TrainObserver, TrainRunOptions, train_tracker


class Recorder(TrainObserver):
    def __init__(self) -> None:
        self.events: list[tuple] = []

    @contextmanager
    def preparing(self, tasks: int):
        self.events.append(("preparing", tasks))
        yield

    def message(self, text: str) -> None:
        self.events.append(("message", text))

    def start(self, iteration: int) -> None:
        self.events.append(("start", iteration))

    def iteration(self, log, row) -> None:
        self.events.append(("iteration", log.iteration, row["iteration"]))


def test_a_run_resumes_reports_to_its_observer_and_exports(tmp_path, short_clip):
    clip = tmp_path / "ws.npz"
    short_clip.save(clip)
    out = tmp_path / "ck.pt"
    opts = TrainRunOptions(clips=(clip,), out=out, scenes=("flat", "terrain"), max_iters=1,
                           config="tiny", action="residual", eval_every=0, resume=True,
                           export=tmp_path / "small.pt", command=("freemotion", "test"))
    first = Recorder()
    summary = train_tracker(opts, first)
    assert first.events == [("preparing", 2), ("start", 0), ("iteration", 1, 1)]
    d = summary.to_dict()
    assert list(d) == ["checkpoint", "iteration", "env_steps", "train_wall_s", "eval_success",
                       "eval_mpjpe_mm", "exported_from", "export"]
    assert d["checkpoint"] == str(out) and d["iteration"] == 1 and d["env_steps"] > 0
    assert d["export"] == str(tmp_path / "small.pt") and (tmp_path / "small.json").is_file()
    assert 0.0 <= d["eval_success"] <= 1.0
    again = Recorder()
    resumed = train_tracker(replace(opts, max_iters=2, export=None), again)
    assert again.events[1] == ("message", f"resumed {out} at iteration 1 "
                                          f"({summary.env_steps} transitions, "
                                          f"{summary.env_steps} in the buffer)")
    assert again.events[2:] == [("start", 1), ("iteration", 2, 2)]
    assert resumed.iteration == 2 and "export" not in resumed.to_dict()


def test_bad_options_raise_the_library_errors(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a clip")
    with pytest.raises(ConfigError, match="unknown method 'sgd'; methods are: controlvae"):
        train_tracker(TrainRunOptions(clips=(bad,), out=tmp_path / "ck.pt", method="sgd"))
    with pytest.raises(ConfigError, match="unknown config 'huge'"):
        train_tracker(TrainRunOptions(clips=(bad,), out=tmp_path / "ck.pt", config="huge"))
    with pytest.raises(TrackingDataError, match="no such clip file or folder"):
        train_tracker(TrainRunOptions(clips=(tmp_path / "none.npz",), out=tmp_path / "ck.pt"))
    with pytest.raises(ClipReadError, match="bad.npz: not a .npz archive"):
        train_tracker(TrainRunOptions(clips=(bad,), out=tmp_path / "ck.pt"))
    assert not (tmp_path / "ck.pt").exists()
