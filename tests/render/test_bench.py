"""`freemotion bench render`: one JSON object with the timing keys."""

import json

from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.render.bench import bench_render, standing_ish_poses


def test_bench_returns_the_documented_keys():
    out = bench_render(frames=2, width=64, height=48, shadow_size=256)
    for key in ("median_ms", "p95_ms", "png_median_ms", "frames", "width", "height"):
        assert key in out
    assert out["frames"] == 2 and (out["width"], out["height"]) == (64, 48)
    assert out["median_ms"] > 0 and out["png_median_ms"] > 0


def test_standing_ish_poses_are_valid_and_varied():
    poses = standing_ish_poses(3, seed=1)
    assert all(not p.limit_violations() for p in poses)
    assert not (poses[0].angles == poses[1].angles).all()


def test_cli_prints_one_json_object():
    res = CliRunner().invoke(app, ["bench", "render", "--json", "--frames", "1", "--width", "32",
                                   "--height", "32"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["bench"] == "render" and data["frames"] == 1
