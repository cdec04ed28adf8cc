import json

import numpy as np
import pytest
from typer.testing import CliRunner

from freemotion.body.pose import Pose
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.motion.video import VideoError, export_video, ffmpeg_available


def _clip():
    a, b = Pose.standing(), Pose.standing()
    b.root_pos = b.root_pos + np.array([0.5, 0.0, 0.0])
    b.set_joint("left_knee", {"y": 0.8})
    return interpolate_keyframes([a, b], [0.3])


@pytest.mark.skipif(not ffmpeg_available(), reason="no ffmpeg binary")
def test_mp4_has_even_size(tmp_path, video_renderer):
    out = export_video(_clip(), tmp_path / "a.mp4", width=63, height=41, max_frames=4,
                       renderer=video_renderer, progress=False)
    assert out.suffix == ".mp4"
    import imageio.v2 as imageio

    reader = imageio.get_reader(str(out), format="FFMPEG")
    first = reader.get_data(0)
    n = sum(1 for _ in reader)
    reader.close()
    assert first.shape[:2] == (42, 64) and n == 4


def test_gif_fallback_and_validation(tmp_path, monkeypatch, video_renderer):
    import freemotion.motion.video as video

    monkeypatch.setattr(video, "ffmpeg_available", lambda: False)
    out = video.export_video(_clip(), tmp_path / "a.mp4", width=32, height=32, max_frames=2,
                             renderer=video_renderer, progress=False)
    assert out.suffix == ".gif" and out.exists()
    with pytest.raises(VideoError, match="width"):
        export_video(_clip(), tmp_path / "b.gif", width=0, renderer=video_renderer)
    with pytest.raises(VideoError, match="fps"):
        export_video(_clip(), tmp_path / "b.gif", fps=-1, renderer=video_renderer)


def test_cli_import_export_eval(tmp_path):
    from freemotion.cli import app

    from .conftest import CMU_FILES

    runner = CliRunner()
    src = next((f for f in CMU_FILES if f.stem == "02_03"), None)
    if src is None:
        pytest.skip("the shared CMU clips are not available")
    r = runner.invoke(app, ["import", str(src), "--out", str(tmp_path / "run.npz"), "--json"])
    assert r.exit_code == 0, r.output
    info = json.loads(r.output)
    assert info["name_map"] == "cmu" and info["fps"] == 20
    for fmt, name in [("bvh", "run.bvh"), ("humanml3d", "run.npy"), ("smpl", "run_smpl.npz")]:
        r = runner.invoke(app, ["export", str(tmp_path / "run.npz"), "--format", fmt,
                                "--out", str(tmp_path / name), "--names", "mixamo"])
        assert r.exit_code == 0, r.output
        assert (tmp_path / name).exists()
    r = runner.invoke(app, ["eval", "plausibility", str(tmp_path / "run.npz"), "--json"])
    assert r.exit_code == 0, r.output
    m = json.loads(r.output)
    assert set(m) >= {"penetration_mm", "float_mm", "skating_mm", "skating_ratio", "jitter",
                      "root_height_range_m", "frames", "fps"}
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    r = runner.invoke(app, ["import", str(bad), "--out", str(tmp_path / "x.npz")])
    assert r.exit_code == 2 and "line" in r.output
