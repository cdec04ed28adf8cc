"""The whole pipeline through the Python API and the CLI, with the offline builtin planner."""

import json
import os
import re
import shutil

import numpy as np
import pytest
from typer.testing import CliRunner

import freemotion
from freemotion.api import OUTPUTS
from freemotion.cli import app
from freemotion.errors import FreeMotionError
from freemotion.motion.clip import Clip
from freemotion.pipeline.run_folder import ResumeError
from freemotion.tracking.metrics import tracking_metrics

EXPECTED = ["keyframes.json", "transcript.jsonl", "images", "motion_kinematic.npz", "motion.npz",
            *OUTPUTS.values(), "report.json"]


@pytest.fixture(scope="module")
def waved(tmp_path_factory):
    """One whole run, read by the tests and never changed (a test that writes takes a copy)."""
    out = tmp_path_factory.mktemp("run") / "wave"
    return freemotion.generate("a person waves", llm="builtin", out=out, tracker="sampling")


@pytest.fixture
def waved_copy(waved, tmp_path):
    """This test's own copy of the finished run (modification times kept)."""
    return shutil.copytree(waved.directory, tmp_path / "wave")


def test_generate_writes_every_output(waved):
    for name in EXPECTED:
        assert (waved.directory / name).exists(), name
    report = json.loads((waved.directory / "report.json").read_text())
    assert set(report["stages"]) >= {"keyframes", "interpolation", "tracking", "exports",
                                     "viewer"}
    assert report["agents"]["model_calls"] > 0
    assert {"kinematic", "tracked"} <= set(report["plausibility"])
    # The sampling tracker follows the wave to the end, so motion.npz is the simulated clip and
    # the report's metrics are those of the files.
    tracking = report["tracking"]
    assert tracking["tracker"] == "sampling" and tracking["success"] is True
    assert tracking["failed_frame"] is None and tracking["reason"] == ""
    assert report["motion_source"] == "tracked"
    kinematic = Clip.load(waved.directory / "motion_kinematic.npz")
    tracked = Clip.load(waved.directory / "motion_tracked.npz")
    np.testing.assert_array_equal(Clip.load(waved.directory / "motion.npz").angles, tracked.angles)
    assert tracking["frames_compared"] == tracked.num_frames == kinematic.num_frames
    again = tracking_metrics(kinematic, tracked)
    assert tracking["mpjpe_mm"] == pytest.approx(again["mpjpe_mm"])
    assert tracking["mpjpe_mm"] < 50.0  # waving while standing: within a few centimetres
    hml = np.load(waved.directory / "motion_humanml3d.npy")
    assert hml.shape == (tracked.num_frames, 22, 3) and hml.dtype == np.float32
    assert waved.kinematic.fps == 20
    assert "<canvas" in (waved.directory / "viewer.html").read_text()


def test_load_reads_the_run_back(waved):
    again = freemotion.load(waved.directory)
    assert again.instruction == "a person waves"
    np.testing.assert_allclose(again.kinematic.angles, waved.kinematic.angles)
    assert again.motion.num_frames == Clip.load(waved.directory / "motion.npz").num_frames


def test_resume_finished_run_asks_nothing(waved_copy):
    calls = json.loads((waved_copy / "report.json").read_text())["agents"]["model_calls"]
    lines = (waved_copy / "transcript.jsonl").read_text().count("\n")
    tracked = (waved_copy / "motion_tracked.npz").stat().st_mtime_ns
    again = freemotion.generate("a person waves", llm="builtin", out=waved_copy,
                                tracker="sampling", resume=True, preview=False)
    assert (waved_copy / "transcript.jsonl").read_text().count("\n") == lines
    assert again.report.model_calls == calls
    assert (waved_copy / "motion_tracked.npz").stat().st_mtime_ns == tracked  # not tracked again


def test_existing_folder_is_not_overwritten(waved_copy):
    before = {p: p.stat().st_mtime_ns for p in waved_copy.rglob("*")}
    with pytest.raises(FreeMotionError, match="already holds") as info:
        freemotion.generate("a person waves", llm="builtin", out=waved_copy)
    assert info.value.exit_code == 2  # a usage error: --resume or another folder
    assert {p: p.stat().st_mtime_ns for p in waved_copy.rglob("*")} == before


def test_cli_generate_json_without_tracking(tmp_path):
    out = tmp_path / "stand"
    result = CliRunner().invoke(app, ["generate", "a person stands", "--llm", "builtin",
                                      "--out", str(out), "--tracker", "none", "--no-preview",
                                      "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout[result.stdout.index("{"):])
    assert report["motion_source"].startswith("kinematic")
    assert (out / "motion.bvh").exists()


def test_cli_generate_unknown_instruction_is_a_clear_error(tmp_path):
    result = CliRunner().invoke(app, ["generate", "dance the tango", "--llm", "builtin",
                                      "--out", str(tmp_path / "x"), "--tracker", "none"])
    # refused before any work: a usage error, no folder, no resume hint
    assert result.exit_code == 2, result.output
    assert "catalogue" in result.output.lower() or "catalog" in result.output.lower()
    assert not (tmp_path / "x").exists() and "--resume" not in result.output


def test_resume_with_another_instruction_or_scene_is_refused_and_changes_nothing(waved_copy):
    before = {p: p.stat().st_mtime_ns for p in waved_copy.rglob("*")}
    with pytest.raises(ResumeError, match=r"another instruction: it was made for 'a person "
                                          r"waves' .*report\.json.*not 'a person jumps'"):
        freemotion.generate("a person jumps", llm="builtin", out=waved_copy, resume=True)
    with pytest.raises(ResumeError, match="in another scene"):
        freemotion.generate("a person waves", llm="builtin", out=waved_copy, resume=True,
                            scene="terrain")
    assert {p: p.stat().st_mtime_ns for p in waved_copy.rglob("*")} == before


def test_resume_with_another_model_is_refused_and_changes_nothing(waved_copy):
    before = {p: p.stat().st_mtime_ns for p in waved_copy.rglob("*")}
    with pytest.raises(ResumeError, match=r"another model: its keyframes were made by "
                                          r"'builtin', not 'openai:gpt-4o'"):
        freemotion.generate("a person waves", llm="openai:gpt-4o", out=waved_copy, resume=True)
    assert {p: p.stat().st_mtime_ns for p in waved_copy.rglob("*")} == before


def test_resume_of_a_missing_or_empty_folder_is_refused(tmp_path):
    with pytest.raises(ResumeError, match="does not exist"):
        freemotion.generate("a person waves", llm="builtin", out=tmp_path / "nope", resume=True)
    assert not (tmp_path / "nope").exists()
    (tmp_path / "empty").mkdir()
    with pytest.raises(ResumeError, match="holds no FreeMotion run"):
        freemotion.generate("a person waves", llm="builtin", out=tmp_path / "empty",
                            resume=True)
    assert not any((tmp_path / "empty").iterdir())


def test_cli_resume_refusal_is_a_usage_error_without_a_resume_hint(waved_copy):
    result = CliRunner().invoke(app, ["generate", "a person [/bold] jumps", "--llm", "builtin",
                                      "--resume", str(waved_copy)])
    assert result.exit_code == 2, result.output
    text = " ".join(result.output.split())
    # The instruction's brackets are printed as typed (not read as rich markup).
    assert "another instruction" in text and "'a person [/bold] jumps'" in text
    assert "continue with --resume" not in text


def test_a_lock_whose_process_ends_within_the_grace_is_taken_over(waved_copy):
    """A killed worker lives on for a moment; the retry of its run waits for it to end."""
    import subprocess
    import sys

    from freemotion.pipeline.run_folder import LOCK

    ending = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(0.2)"])
    try:
        (waved_copy / LOCK).write_text(str(ending.pid))
        result = freemotion.generate("a person waves", llm="builtin", out=waved_copy, resume=True)
        assert result.report.instruction == "a person waves"
        assert not (waved_copy / LOCK).exists()  # taken over, then released
    finally:
        ending.kill()
        ending.wait()


def test_a_folder_another_live_run_holds_is_refused_and_a_stale_lock_is_taken_over(waved_copy):
    import subprocess
    import sys

    from freemotion.pipeline.run_folder import LOCK, FolderInUse

    lock = waved_copy / LOCK
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock.write_text(str(other.pid))
        with pytest.raises(FolderInUse, match=f"in use by another FreeMotion run \\(pid "
                                              f"{other.pid}"):
            freemotion.generate("a person waves", llm="builtin", out=waved_copy, resume=True)
        assert lock.read_text() == str(other.pid)  # the other run's lock is left alone
    finally:
        other.kill()
        other.wait()
    # Its process is gone: the lock is stale, the resume runs, holds the lock while it works
    # and removes it at the end.
    seen: list[str] = []

    def watch(event):
        if lock.exists():
            seen.append(lock.read_text())

    freemotion.generate("a person waves", llm="builtin", out=waved_copy, resume=True,
                        progress=watch)
    assert seen and set(seen) == {str(os.getpid())}
    assert not lock.exists()


@pytest.mark.parametrize("text, llm, message", [
    ("", "builtin", "the instruction is empty"),
    ("a person waves", "nope:x", "unknown LLM backend 'nope'"),
    ("dance the tango", "builtin", "the builtin planner does not know the motion"),
])
def test_a_request_refused_before_any_work_leaves_no_folder(tmp_path, text, llm, message):
    with pytest.raises(FreeMotionError, match=message) as info:
        freemotion.generate(text, llm=llm, out=tmp_path / "run", tracker="none")
    assert info.value.exit_code == 2
    assert not (tmp_path / "run").exists()
    # A folder the user made is kept, even empty.
    (tmp_path / "mine").mkdir()
    with pytest.raises(FreeMotionError, match=message):
        freemotion.generate(text, llm=llm, out=tmp_path / "mine", tracker="none")
    assert (tmp_path / "mine").is_dir()


def test_out_naming_a_file_is_a_usage_error(tmp_path):
    (tmp_path / "afile").write_text("mine")
    with pytest.raises(FreeMotionError, match="is a file; a run needs a folder") as info:
        freemotion.generate("a person waves", llm="builtin", out=tmp_path / "afile")
    assert info.value.exit_code == 2 and (tmp_path / "afile").read_text() == "mine"


@pytest.mark.parametrize("options, message", [
    ("{samples: 3", "--tracker-options must be a JSON object"),
    ("[32]", "--tracker-options must be a JSON object"),
    ('{"bogus": 1}', "bad options for tracker 'pd'.*bogus"),
])
def test_bad_tracker_options_are_a_usage_error_before_any_work(tmp_path, options, message):
    result = CliRunner().invoke(app, ["generate", "a person waves", "--llm", "builtin",
                                      "--tracker", "pd", "--tracker-options", options,
                                      "--out", str(tmp_path / "run")])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and re.search(message, lines[0])
    assert not (tmp_path / "run").exists()


def test_a_lock_held_by_a_killed_but_unreaped_process_is_taken_over(tmp_path):
    """A worker killed with SIGKILL stays a zombie until its parent reaps it; the retry of its
    run (a batch's, seconds later) must not read the zombie as a live run."""
    import signal
    import subprocess
    import sys
    import time

    from freemotion.pipeline.run_folder import LOCK, RunFolder, _zombie

    folder = RunFolder.open(tmp_path / "run", resume=False)
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        other.send_signal(signal.SIGKILL)
        for _ in range(100):  # dead, not reaped: /proc still lists it, as a zombie
            if _zombie(other.pid):
                break
            time.sleep(0.05)
        (folder.path / LOCK).write_text(str(other.pid))
        with folder.locked():
            assert (folder.path / LOCK).read_text() == str(os.getpid())
    finally:
        other.wait()
    assert not (folder.path / LOCK).exists()
