"""A long instruction through the pipeline's stages (builtin planner offline, real MuJoCo):
one clip, the report's segment table, the viewer's segment marks; the single-pass ablation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from freemotion.physics.scene import Scene
from freemotion.pipeline import stages
from freemotion.pipeline.report import RunReport, segment_table
from freemotion.pipeline.run_folder import RunFolder

LONG = "a person walks forward, then squats, then waves"
SIZE = 32


def _run(path: Path, director: bool | None) -> tuple[RunReport, dict, float]:
    folder = RunFolder.open(path, resume=False)
    scene = Scene.flat()
    report = RunReport(LONG, scene.to_dict(), "none")
    ctx = stages.StageContext(folder, report)
    run = stages.keyframes(ctx, stages.KeyframeRequest(
        LONG, llm="builtin", image_size=SIZE, commands_per_part=2, no_cache=True,
        director=director), scene.parts())
    kinematic = stages.interpolate(ctx, run)
    paths = stages.view(ctx, run, kinematic, None, scene.parts(), preview=False)
    html = paths["viewer"].read_text(encoding="utf-8")
    data = json.loads(html.split('<script type="application/json" id="fm-data">')[1]
                      .split("</script>")[0])
    return report, data, kinematic.num_frames / kinematic.fps


@pytest.fixture(scope="module")
def directed(tmp_path_factory) -> tuple[Path, RunReport, dict, float]:
    path = tmp_path_factory.mktemp("directed")
    return (path, *_run(path, None))  # auto: the instruction puts three parts in order


def test_one_clip_and_a_segment_table(directed):
    path, report, _, seconds = directed
    assert [g.segment.instruction for g in report.segments] == [
        "a person walks forward", "a person squats", "a person waves"]
    assert report.segments[0].start_s == 0.0
    assert report.segments[-1].end_s == pytest.approx(seconds, abs=0.051)  # one 20 fps clip
    saved = RunReport.from_dict(json.loads((path / "report.json").read_text()))
    assert saved.segments == report.segments
    lines = segment_table(report.segments)
    assert len(lines) == 4 and lines[0].split()[:3] == ["#", "start", "s"]
    assert lines[2].split()[0] == "2" and lines[2].endswith("a person squats")
    assert f"{report.segments[1].first_keyframe}-{report.segments[1].last_keyframe}" in lines[2]


def test_the_viewer_marks_the_segments(directed):
    _, report, data, _ = directed
    assert [(g["index"], g["instruction"]) for g in data["segments"]] == [
        (g.segment.index, g.segment.instruction) for g in report.segments]
    assert [(g["start_s"], g["end_s"]) for g in data["segments"]] == [
        (g.start_s, g.end_s) for g in report.segments]
    times = [k["time_s"] for k in data["keyframes"]]
    for g in data["segments"]:  # every segment holds its keyframes' markers
        assert any(g["start_s"] < t <= g["end_s"] + 1e-9 for t in times)


def test_no_director_is_one_segment_without_marks(tmp_path):
    report, data, _ = _run(tmp_path, False)
    assert len(report.segments) == 1 and report.segments[0].segment.instruction == LONG
    assert report.segments[0].segment.duration_s is None
    assert data["segments"] == [] and report.agents is not None
    assert report.agents["director"] is False
