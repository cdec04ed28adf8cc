"""The task commands end to end with the builtin planner (small cases), resume, compare."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.tasks import runner
from freemotion.tasks.suite import run_task
from tests.llm.conftest import clean_env  # noqa: F401  (autouse fixture)

#: Small pictures keep the runs fast; the builtin planner reads coordinates only.
SIZE = 32


def task_cli(task: str, out: Path, *args: str) -> dict:
    """``freemotion task TASK --json`` with the builtin planner and small pictures: the JSON it
    prints, which is table.json's without the per-row details."""
    result = CliRunner().invoke(app, ["task", task, "--llm", "builtin", "--out", str(out),
                                      "--image-size", str(SIZE), "--json", *args])
    assert result.exit_code == 0, result.output
    printed = json.loads(result.stdout)
    table = json.loads((out / "table.json").read_text())
    assert {k: v for k, v in printed.items() if k != "rows"} == \
        {k: v for k, v in table.items() if k != "rows"}
    assert printed["rows"] == [{k: r[k] for k in ("name", "status", "reason", "evaluation")
                                if k in r} for r in table["rows"]]
    return printed


@pytest.fixture(scope="module")
def synthesis_run(tmp_path_factory) -> tuple[Path, dict]:
    """A finished synthesis folder (through the CLI) and what the command printed; read only:
    a test that writes into it takes its own copy (``synthesis_dir``)."""
    out = tmp_path_factory.mktemp("synthesis") / "task"
    return out, task_cli("synthesis", out, "--cases", "phone,ballet", "--tracker", "none")


@pytest.fixture
def synthesis_dir(synthesis_run, tmp_path) -> Path:
    """This test's own copy of the finished synthesis folder (modification times kept)."""
    return Path(shutil.copytree(synthesis_run[0], tmp_path / "synthesis"))


def test_synthesis_runs_the_catalogue_and_skips_the_rest(synthesis_run):
    synthesis_dir, printed = synthesis_run
    assert [(r["name"], r["status"]) for r in printed["rows"]] == [
        ("phone", "done"), ("olympic_ballet", "skipped")]
    data = json.loads((synthesis_dir / "table.json").read_text())
    rows = {r["name"]: r for r in data["rows"]}
    assert rows["phone"]["status"] == "done" and rows["phone"]["keyframes"] >= 2
    assert set(rows["phone"]["plausibility"]) == {"kinematic"}
    assert rows["olympic_ballet"] == {**rows["olympic_ballet"], "status": "skipped",
                                      "reason": "not in the builtin catalogue"}
    assert not (synthesis_dir / "olympic_ballet" / "motion.npz").exists()  # no fake motion
    for f in ("keyframes.json", "transcript.jsonl", "motion.npz", "motion.bvh", "viewer.html",
              "report.json", "case.json"):
        assert (synthesis_dir / "phone" / f).exists()
    md = (synthesis_dir / "table.md").read_text()
    assert "| Phone | done | phone |" in md and "not in the builtin catalogue" in md


def test_finished_cases_are_skipped_and_interrupted_ones_resumed(synthesis_dir, monkeypatch):
    calls = []
    real = runner.run_case
    monkeypatch.setattr(runner, "run_case", lambda *a, **k: calls.append(a[0].name)
                        or real(*a, **k))
    run_task("synthesis", out=synthesis_dir, llm="builtin", cases="phone,ballet",
             tracker="none", image_size=SIZE, progress=False)
    assert calls == []  # both rows were read back
    # An interrupted case: keyframes done, nothing after → resumed, not redone.
    phone = synthesis_dir / "phone"
    for f in ("case.json", "motion_kinematic.npz", "motion.npz", "report.json"):
        (phone / f).unlink()
    before = (phone / "transcript.jsonl").read_text()
    run_task("synthesis", out=synthesis_dir, llm="builtin", cases="phone", tracker="none",
             image_size=SIZE, progress=False)
    assert calls == ["phone"] and (phone / "motion.npz").exists()
    assert (phone / "transcript.jsonl").read_text() == before  # no model request again


def test_style_with_the_sampling_tracker(tmp_path):
    printed = task_cli("style", tmp_path, "--cases", "stand_happy", "--tracker", "sampling")
    assert printed["tracker"] == "sampling" and printed["llm"] == "builtin"
    (row,) = json.loads((tmp_path / "table.json").read_text())["rows"]
    assert row["status"] == "done" and row["tracker"] == "sampling"
    assert set(row["plausibility"]) == {"kinematic", "tracked"}
    assert {"penetration_mm", "float_mm", "skating_mm"} <= set(row["plausibility"]["tracked"])
    assert (tmp_path / "stand_happy" / "motion_tracked.npz").exists()
    assert "| happy |" in (tmp_path / "table.md").read_text()


def test_hsi_cli_json_reports_success_rate_and_contact_error(tmp_path):
    result = CliRunner().invoke(app, ["task", "hsi", "--llm", "builtin", "--trials", "1",
                                      "--cases", "sit_000", "--tracker", "none", "--out",
                                      str(tmp_path), "--image-size", str(SIZE), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    sit = data["tasks"]["sit"]
    assert sit["clip"] == "kinematic" and sit["success_rate"] == 1.0
    # the pelvis rests on the seat: its skin within 3 cm of the seat point, its joint within
    # the paper's 20 cm (0.156 m above the seat, docs/tasks.md)
    assert sit["contact_error_m"] < 0.03 and sit["joint_distance_m"] < 0.2
    assert data["overall"]["success_rate"] == 1.0
    assert "Ours (builtin, kinematic)" in (tmp_path / "table.md").read_text()


def test_stepping_stones_one_setting(tmp_path):
    data = task_cli("stepping-stones", tmp_path, "--trials", "1", "--cases", "flat_phi0",
                    "--distances", "0.6", "--tracker", "none")
    assert data["trials"] == 1
    s = data["settings"]["flat_phi0"]
    assert s["max_d_all"] == 0.6 and s["max_d_any"] == 0.6
    assert s["kinematic"] == {"max_d_all": 0.6, "max_d_any": 0.6}
    (row,) = data["rows"]
    assert row["evaluation"]["stones_reached"] == row["evaluation"]["n_stones"] == 5
    (full,) = json.loads((tmp_path / "table.json").read_text())["rows"]
    assert full["compute_s"] >= full["wall_s"] * 0.5 > 0  # the stages' seconds, kept on resume
    table = (tmp_path / "table.md").read_text()
    # without a tracker the kinematic clip is the one evaluated: one column of ours, not two
    assert "| &nbsp;&nbsp;Φ = 0 | 1.45, 1.50 | 1.40, 1.45 | 0.60, 0.60 |\n" in table
    assert table.count("Ours (kinematic)") == 1


def test_compare_writes_the_voting_page_with_both_videos(synthesis_dir, tmp_path):
    assert not list((synthesis_dir / "phone").glob("preview.*"))  # the task ran without
    other = tmp_path / "other"
    shutil.copytree(synthesis_dir, other)
    out = tmp_path / "cmp"
    result = CliRunner().invoke(app, ["compare", str(synthesis_dir), str(other), "--out",
                                      str(out), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["cases"] == ["phone"]  # the skipped sport has no motion to show
    page = (out / "index.html").read_text()
    assert 'src="videos/phone_1.' in page and 'src="videos/phone_2.' in page
    assert 'type="radio" name="phone" value="1"' in page and "new Blob(" in page
    assert "Download votes as JSON" in page and "http" not in page.replace(
        "playsinline", "")
    videos = sorted(p.name for p in (out / "videos").iterdir())
    assert len(videos) == 3  # the two videos and the side-by-side one
    assert (synthesis_dir / "phone" / "preview.mp4").exists() or \
        (synthesis_dir / "phone" / "preview.gif").exists()  # rendered on demand


def test_a_folder_never_mixes_settings(synthesis_dir):
    from freemotion.tasks.cases import TaskError

    with pytest.raises(TaskError, match="other settings.*tracker 'none' → 'sampling'"):
        run_task("synthesis", out=synthesis_dir, llm="builtin", cases="phone",
                 tracker="sampling", progress=False)


def test_compare_can_embed_the_videos(synthesis_dir, tmp_path):
    from freemotion.tasks.compare import compare_runs

    result = compare_runs(synthesis_dir, synthesis_dir, tmp_path / "cmp", embed=True,
                          side_by_side_videos=False)
    page = Path(result["page"]).read_text()
    assert page.count('src="data:') == 2 and 'src="videos/' not in page


def test_a_case_interrupted_during_its_keyframes_is_completed(tmp_path):
    from freemotion.tasks.cases import select
    from freemotion.tasks.synthesis import synthesis_cases

    (case,) = select(synthesis_cases(), "drink")
    settings = runner.RunSettings(llm="builtin", tracker="none", image_size=SIZE)

    def interrupt(stage: str, line: str) -> None:
        if "keyframe 3" in line:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        runner.run_case(case, tmp_path, settings, spec="builtin", builtin=True, say=interrupt)
    kf = json.loads((tmp_path / "keyframes.json").read_text())
    assert kf["stop_reason"] == "running" and not (tmp_path / "case.json").exists()
    row = runner.run_case(case, tmp_path, settings, spec="builtin", builtin=True)
    assert row["status"] == "done" and row["keyframes"] == 5  # all of drink's keyframes
    assert json.loads((tmp_path / "keyframes.json").read_text())["stop_reason"] == "done"
