"""The whole pipeline through the Python API and the CLI, with the offline builtin planner."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import freemotion
from freemotion.api import OUTPUTS, PipelineError
from freemotion.cli import app
from freemotion.motion.clip import Clip

EXPECTED = ["keyframes.json", "transcript.jsonl", "images", "motion_kinematic.npz", "motion.npz",
            *OUTPUTS.values(), "report.json"]


@pytest.fixture(scope="module")
def waved(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "wave"
    return freemotion.generate("a person waves", llm="builtin", out=out, tracker="sampling")


def test_generate_writes_every_output(waved):
    for name in EXPECTED:
        assert (waved.directory / name).exists(), name
    report = json.loads((waved.directory / "report.json").read_text())
    assert set(report["stages"]) >= {"keyframes", "interpolation", "tracking", "exports",
                                     "viewer"}
    assert report["agents"]["model_calls"] > 0
    assert {"kinematic", "tracked"} <= set(report["plausibility"])
    assert report["tracking"]["tracker"] == "sampling"
    assert "mpjpe_mm" in report["tracking"]
    hml = np.load(waved.directory / "motion_humanml3d.npy")
    assert hml.shape[1:] == (22, 3) and hml.dtype == np.float32
    assert waved.kinematic.fps == 20
    assert "<canvas" in (waved.directory / "viewer.html").read_text()


def test_load_reads_the_run_back(waved):
    again = freemotion.load(waved.directory)
    assert again.instruction == "a person waves"
    np.testing.assert_allclose(again.kinematic.angles, waved.kinematic.angles)
    assert again.motion.num_frames == Clip.load(waved.directory / "motion.npz").num_frames


def test_resume_finished_run_asks_nothing(waved):
    calls = json.loads((waved.directory / "report.json").read_text())["agents"]["model_calls"]
    lines = (waved.directory / "transcript.jsonl").read_text().count("\n")
    again = freemotion.generate("a person waves", llm="builtin", out=waved.directory,
                                tracker="sampling", resume=True, preview=False)
    assert (waved.directory / "transcript.jsonl").read_text().count("\n") == lines
    assert again.report.model_calls == calls


def test_existing_folder_is_not_overwritten(waved):
    with pytest.raises(PipelineError, match="already holds"):
        freemotion.generate("a person waves", llm="builtin", out=waved.directory)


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
    assert result.exit_code == 1
    assert "catalogue" in result.output.lower() or "catalog" in result.output.lower()
