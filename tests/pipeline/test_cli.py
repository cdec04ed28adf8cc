"""What ``freemotion generate`` prints for each motion source, and ``generate --resume`` after
an interruption (real runs, builtin planner)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import freemotion
from freemotion.cli import app
from freemotion.motion.bvh import read_bvh
from freemotion.motion.clip import Clip
from freemotion.pipeline.report import MotionSource, RunReport
from freemotion.pipeline.run_folder import RunFolder
from freemotion.progress import ProgressEvent, ProgressKind


def generate(*args: str) -> str:
    result = CliRunner().invoke(app, ["generate", *args, "--llm", "builtin", "--no-preview"])
    assert result.exit_code == 0, result.output
    return result.output


def mtimes(path: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in path.iterdir() if p.is_file()}


def test_failed_tracking_warns_that_the_motion_is_kinematic(tmp_path):
    # PD alone cannot keep the walk up: it falls within its first steps (frame 20 of 78).
    out = generate("a person walks forward", "--tracker", "pd", "--out", str(tmp_path / "walk"))
    report = RunFolder(tmp_path / "walk").read_report()
    assert report is not None and report.motion_source is MotionSource.TRACKING_FAILED
    assert report.tracking is not None and report.tracking.failed_frame is not None
    failed = report.tracking.failed_frame
    assert 0 < failed < 40
    assert "tracking (pd): success=False" in out
    text = " ".join(out.split())  # the console wraps long lines
    assert (f"warning: motion.npz and the exports hold the {report.motion_source_text}; the "
            "simulated attempt is in motion_tracked.npz") in text
    assert f"kinematic (tracking failed at frame {failed}: mean body error" in text


def test_successful_tracking_prints_the_tracking_and_no_warning(tmp_path):
    out = generate("a person waves", "--tracker", "pd", "--out", str(tmp_path / "wave"))
    report = RunFolder(tmp_path / "wave").read_report()
    assert report is not None and report.motion_source is MotionSource.TRACKED
    assert "tracking (pd): success=True, MPJPE" in out and "warning" not in out
    assert "Open the viewer: file://" in " ".join(out.split())


def test_json_carries_the_motion_source_sentence(tmp_path):
    out = generate("a person stands", "--tracker", "none", "--out", str(tmp_path / "stand"),
                   "--json")
    data = json.loads(out[out.index("{"):])
    assert data["motion_source"] == "kinematic (no tracking requested)"
    report = RunReport.from_dict(data)
    assert report.motion_source is MotionSource.NOT_TRACKED
    assert data == json.loads((tmp_path / "stand" / "report.json").read_text())
    plain = generate("a person stands", "--tracker", "none", "--out", str(tmp_path / "again"))
    assert "warning" not in plain and "tracking (" not in plain


class Interrupt:
    """A progress callback that stops the run (as Ctrl-C does) at the first event ``when``
    accepts."""

    def __init__(self, when) -> None:
        self.when = when

    def __call__(self, event: ProgressEvent) -> None:
        if self.when(event):
            raise KeyboardInterrupt


def halfway_through_tracking(event: ProgressEvent) -> bool:
    return event.kind is ProgressKind.WINDOWS and event.done == event.total // 2


@pytest.fixture(scope="module")
def stopped_in_tracking(tmp_path_factory) -> Path:
    """A run stopped halfway through tracking: keyframes and the kinematic clip saved."""
    path = tmp_path_factory.mktemp("interrupted") / "wave"
    with pytest.raises(KeyboardInterrupt):
        freemotion.generate("a person waves", llm="builtin", out=path, tracker="pd",
                            preview=False, progress=Interrupt(halfway_through_tracking))
    return path


def resume(path: Path) -> RunReport:
    out = generate("a person waves", "--resume", str(path), "--tracker", "pd", "--json")
    report = RunReport.from_dict(json.loads(out[out.index("{"):]))
    assert report == RunFolder(path).read_report()
    return report


def assert_finished_from(path: Path, report: RunReport) -> None:
    """The run in ``path`` is whole: tracked, every export of motion.npz, the viewer."""
    assert report.motion_source is MotionSource.TRACKED and report.tracking is not None
    assert report.tracking.success and report.plausibility is not None
    assert list(report.stages) == ["keyframes", "interpolation", "tracking", "exports", "viewer"]
    motion, tracked = Clip.load(path / "motion.npz"), Clip.load(path / "motion_tracked.npz")
    np.testing.assert_array_equal(motion.angles, tracked.angles)
    assert report.tracking.frames_compared == tracked.num_frames == \
        Clip.load(path / "motion_kinematic.npz").num_frames
    assert read_bvh(path / "motion.bvh").num_frames == tracked.num_frames
    assert np.load(path / "motion_humanml3d.npy").shape == (tracked.num_frames, 22, 3)
    with np.load(path / "motion_smpl.npz") as smpl:
        assert smpl["poses"].shape == (tracked.num_frames, 156)  # AMASS SMPL-H
    with np.load(path / "motion_smpl_yup.npz") as smpl:
        assert smpl["poses"].shape == (tracked.num_frames, 72)
    assert (path / "motion.glb").read_bytes()[:4] == b"glTF"
    assert "<canvas" in (path / "viewer.html").read_text()


def test_resume_after_an_interruption_during_tracking(stopped_in_tracking, tmp_path):
    path = Path(shutil.copytree(stopped_in_tracking, tmp_path / "wave"))
    assert not (path / "motion_tracked.npz").exists() and not (path / "motion.npz").exists()
    before = mtimes(path)
    transcript = (path / "transcript.jsonl").read_text()
    stopped = RunFolder(path).read_report()
    assert stopped is not None and list(stopped.stages) == ["keyframes", "interpolation"]
    report = resume(path)
    # Keyframes and interpolation read back (no model request, the same kinematic clip and the
    # stage times of the run that made them); tracking and everything after done.
    assert (path / "transcript.jsonl").read_text() == transcript
    assert mtimes(path)["motion_kinematic.npz"] == before["motion_kinematic.npz"]
    assert report.stages["keyframes"] == stopped.stages["keyframes"]
    assert_finished_from(path, report)


def test_resume_after_an_interruption_during_the_exports(stopped_in_tracking, tmp_path,
                                                         monkeypatch):
    import freemotion.motion.export_smpl as export_smpl

    path = Path(shutil.copytree(stopped_in_tracking, tmp_path / "wave"))
    # Resumed once more, the run is stopped again after the BVH, glTF and HumanML3D exports,
    # while the AMASS one is written.
    def stop(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(export_smpl, "export_amass", stop)
    with pytest.raises(KeyboardInterrupt):
        freemotion.generate("a person waves", llm="builtin", out=path, tracker="pd",
                            resume=True, preview=False)
    monkeypatch.undo()
    assert {"motion.npz", "motion.bvh", "motion.glb", "motion_humanml3d.npy"} <= set(mtimes(path))
    assert not (path / "motion_smpl.npz").exists() and not (path / "viewer.html").exists()
    assert not (path / "motion_smpl_yup.npz").exists()
    stopped = RunFolder(path).read_report()
    assert stopped is not None and stopped.plausibility is None
    assert list(stopped.stages) == ["keyframes", "interpolation", "tracking"]
    before = mtimes(path)
    transcript = (path / "transcript.jsonl").read_text()
    report = resume(path)
    # Tracking read back (the same simulated clip and metrics file); the exports done again
    # from the start, over the files of the stopped attempt.
    assert (path / "transcript.jsonl").read_text() == transcript
    after = mtimes(path)
    for name in ("motion_kinematic.npz", "motion_tracked.npz", "tracking.json"):
        assert after[name] == before[name], name
    for name in ("motion.npz", "motion.bvh", "motion_humanml3d.npy"):
        assert after[name] != before[name], name  # written again
    assert report.stages["tracking"] == stopped.stages["tracking"]
    assert_finished_from(path, report)


def test_generate_sets_the_agents_picture_size_and_the_designers_picture_history(tmp_path):
    from PIL import Image

    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["generate", "a person waves", "--llm", "builtin",
                                      "--tracker", "none", "--no-preview", "--out", str(out),
                                      "--image-size", "160", "--designer-images", "1"])
    assert result.exit_code == 0, result.output
    settings = json.loads((out / "keyframes.json").read_text())["settings"]
    assert settings["image_size"] == 160 and settings["designer_images"] == 1
    pictures = sorted((out / "images").glob("kf*.png"))
    assert pictures and {Image.open(p).size for p in pictures} == {(160, 160)}
