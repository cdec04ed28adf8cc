"""What ``freemotion generate`` prints for each motion source (real runs, builtin planner)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.pipeline.report import MotionSource, RunReport
from freemotion.pipeline.run_folder import RunFolder


def generate(*args: str) -> str:
    result = CliRunner().invoke(app, ["generate", *args, "--llm", "builtin", "--no-preview"])
    assert result.exit_code == 0, result.output
    return result.output


def test_failed_tracking_warns_that_the_motion_is_kinematic(tmp_path):
    # PD alone cannot keep the walk up: it fails at frame 15 of 68 (measured at ae7de15).
    out = generate("a person walks forward", "--tracker", "pd", "--out", str(tmp_path / "walk"))
    report = RunFolder(tmp_path / "walk").read_report()
    assert report is not None and report.motion_source is MotionSource.TRACKING_FAILED
    assert report.tracking is not None and report.tracking.failed_frame == 15
    assert "tracking (pd): success=False" in out
    text = " ".join(out.split())  # the console wraps long lines
    assert (f"warning: motion.npz and the exports hold the {report.motion_source_text}; the "
            "simulated attempt is in motion_tracked.npz") in text
    assert "kinematic (tracking failed at frame 15: mean body error" in text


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
