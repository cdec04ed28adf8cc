"""The data the viewer page embeds: bodies, frames, Y-up conversion, geoms, scene, keyframes."""

import base64
import json
import re

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from freemotion.body.frames import mj_to_agent
from freemotion.body.mjcf import SIDE_RGBA
from freemotion.body.skeleton import SKELETON
from freemotion.viewer import (
    VIEWER_DATA_FORMAT,
    KeyframeInfo,
    ViewerError,
    viewer_data,
    write_viewer,
)
from freemotion.viewer.bench import walking_like_clip
from freemotion.viewer.scene_data import compile_model
from tests.viewer.clips import keyframes, png_bytes, scene_parts, standing_clip, waving_clip


def f32(b64: str, *shape: int) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype="<f4").reshape(*shape)


def track(data: dict, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
    c = data["clips"][k]
    n = c["num_frames"]
    return f32(c["pos"], n, 24, 3), f32(c["quat"], n, 24, 4)


@pytest.fixture(scope="module")
def waving():
    return waving_clip()


@pytest.fixture(scope="module")
def data(waving) -> dict:
    return viewer_data({"kinematic": waving, "tracked": waving.slice(0, 30)},
                       keyframes=keyframes(), title="t")


def test_bodies_and_frames(data, waving):
    assert data["format"] == VIEWER_DATA_FORMAT and data["up"] == "y"
    assert data["bodies"] == list(SKELETON.names) and len(data["body_geoms"]) == 24
    assert all(len(g) >= 1 for g in data["body_geoms"])
    assert [c["name"] for c in data["clips"]] == ["kinematic", "tracked"]
    assert [c["num_frames"] for c in data["clips"]] == [waving.num_frames, 30]
    pos, quat = track(data)
    assert pos.shape == (waving.num_frames, 24, 3)
    assert np.allclose(np.linalg.norm(quat, axis=-1), 1.0, atol=1e-5)


def test_standing_is_y_up_with_the_head_highest():
    d = viewer_data({"k": standing_clip()})
    pos, _ = track(d)
    head = SKELETON.index["head"]
    assert int(np.argmax(pos[0, :, 1])) == head  # +Y is up
    assert pos[0, head, 1] > 1.3
    feet = [SKELETON.index[n] for n in ("left_ankle", "right_ankle")]
    assert np.all(pos[0, feet, 1] < 0.15)
    # left is +X in the agent frame, forward +Z: the left hip lies on +X of the right hip
    assert pos[0, SKELETON.index["left_hip"], 0] > pos[0, SKELETON.index["right_hip"], 0]


def test_body_positions_are_the_clip_forward_kinematics(data, waving):
    pos, _ = track(data)
    assert np.allclose(pos, mj_to_agent(waving.joint_positions()), atol=1e-5)
    # the clip moves forward along MuJoCo +X = agent +Z
    assert pos[-1, 0, 2] - pos[0, 0, 2] == pytest.approx(0.4 * waving.duration, abs=1e-4)


def test_quaternions_are_continuous(data):
    _, quat = track(data)
    assert np.all(np.sum(quat[1:] * quat[:-1], axis=-1) > 0)


def test_geom_world_poses_match_mujoco(waving, data):
    """Body pose (x) local geom pose, as the page composes them, lands where MuJoCo puts the
    geom."""
    model = compile_model(None)
    mdata = mujoco.MjData(model)
    from freemotion.body.kinematics import QposLayout

    layout = QposLayout(model)
    i = 25
    layout.pose_to_qpos(waving.pose(i), mdata.qpos)
    mujoco.mj_kinematics(model, mdata)
    pos, quat = track(data)
    for b, geoms in enumerate(data["body_geoms"]):
        rb = Rotation.from_quat(quat[i, b])
        for g in geoms:
            centre = pos[i, b] + rb.apply(g["pos"])
            gid = model.geom(g["name"]).id
            assert np.allclose(centre, mj_to_agent(mdata.geom_xpos[gid]), atol=2e-4)
            # the geom's canonical z axis (a capsule's axis), in the Y-up world
            axis = (rb * Rotation.from_quat(g["quat"])).apply([0.0, 0.0, 1.0])
            assert np.allclose(axis, mj_to_agent(mdata.geom_xmat[gid].reshape(3, 3)[:, 2]),
                               atol=2e-4)


def test_geoms_carry_the_side_colours(data):
    rgba = {n: data["body_geoms"][i][0]["rgba"] for i, n in enumerate(SKELETON.names)}
    assert rgba["left_knee"] == pytest.approx(SIDE_RGBA["left"])
    assert rgba["right_elbow"] == pytest.approx(SIDE_RGBA["right"])
    assert rgba["head"] == pytest.approx(SIDE_RGBA["centre"])


def test_no_scene_gets_the_default_ground(data):
    (ground,) = data["world_geoms"]
    assert ground["type"] == "plane"
    normal = Rotation.from_quat(ground["quat"]).apply([0.0, 0.0, 1.0])
    assert np.allclose(normal, [0.0, 1.0, 0.0], atol=1e-6)


def test_a_scene_without_floor_gets_no_ground():
    from freemotion.body.mjcf import ModelParts

    parts = ModelParts(worldbody_xml='<geom name="stone" type="box" size="0.3 0.3 0.05" '
                                     'pos="1 0 -0.05"/>')
    d = viewer_data({"k": standing_clip()}, parts=parts)
    assert [g["name"] for g in d["world_geoms"]] == ["stone"]


def test_scene_geoms_are_exported_in_the_y_up_world():
    d = viewer_data({"k": standing_clip()}, parts=scene_parts())
    by = {g["name"]: g for g in d["world_geoms"]}
    assert {g["type"] for g in d["world_geoms"]} == {"plane", "hfield", "box", "cylinder",
                                                     "sphere", "capsule", "ellipsoid"}
    assert by["ball"]["pos"] == pytest.approx([0.0, 0.25, 2.0])  # mj (2, 0, 0.25)
    assert by["table_top"]["pos"] == pytest.approx([1.0, 0.7, -1.0])  # a body's geom
    assert by["post"]["size"][:2] == pytest.approx([0.2, 0.4])
    assert by["crate"]["rgba"] == pytest.approx([0.8, 0.3, 0.3, 1.0])
    # cylinder axis stays vertical: its canonical z maps to +Y
    axis = Rotation.from_quat(by["post"]["quat"]).apply([0.0, 0.0, 1.0])
    assert np.allclose(axis, [0.0, 1.0, 0.0], atol=1e-6)


def test_hfield_heights_match_mujoco_ray_casts():
    parts = scene_parts()
    d = viewer_data({"k": standing_clip()}, parts=parts)
    g = next(g for g in d["world_geoms"] if g["type"] == "hfield")
    h = g["hfield"]
    e = f32(h["elevation"], h["nrow"], h["ncol"])
    sx, sy, sz = h["size"][:3]
    model = compile_model(parts)
    mdata = mujoco.MjData(model)
    mujoco.mj_kinematics(model, mdata)
    hf_id = model.geom(g["name"]).id
    rot = Rotation.from_quat(g["quat"])
    for i, j in [(1, 2), (3, 11), (10, 5), (6, 14)]:
        local = np.array([-sx + 2 * sx * j / (h["ncol"] - 1), -sy + 2 * sy * i / (h["nrow"] - 1),
                          e[i, j] * sz])
        world_agent = np.asarray(g["pos"]) + rot.apply(local)
        start_mj = np.array([world_agent[2], world_agent[0], 5.0])  # agent (x, y, z) = mj (y, z, x)
        geomid = np.zeros(1, np.int32)
        dist = mujoco.mj_ray(model, mdata, start_mj, np.array([0.0, 0.0, -1.0]), None, 1, -1,
                             geomid)
        assert geomid[0] == hf_id
        assert 5.0 - dist == pytest.approx(world_agent[1], abs=1e-4)


def test_ten_seconds_at_20_fps_is_small(tmp_path):
    clip = walking_like_clip(10.0, 20.0)
    path = write_viewer(tmp_path / "v.html", clips={"kinematic": clip, "tracked": clip})
    assert clip.num_frames == 201
    assert path.stat().st_size < 1_000_000  # two clips; the target is < 2 MB for one


def test_page_is_self_contained_and_escapes_text(tmp_path, waving):
    path = write_viewer(tmp_path / "v.html", clips={"kinematic": waving}, keyframes=keyframes(),
                        title="a <b> title")
    html = path.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    assert "import " not in html.split('id="fm-data"')[0]  # no module imports before the data
    assert html.count("</script>") == 2  # the data's "</script>" is escaped
    assert "<title>a &lt;b&gt; title</title>" in html
    data = json.loads(html.split('<script type="application/json" id="fm-data">')[1]
                      .split("</script>")[0])
    assert data["keyframes"][1]["description"].startswith("Raise the right arm </script>")
    assert data["keyframes"][0]["image"].startswith("data:image/png;base64,")
    assert data["keyframes"][2]["image"] is None


def test_bad_inputs_say_what_is_wrong(waving):
    with pytest.raises(ViewerError, match="at least one clip"):
        viewer_data({})
    with pytest.raises(ViewerError, match="not a PNG"):
        viewer_data({"k": waving}, keyframes=[KeyframeInfo(0.0, "x", {}, b"GIF89a")])
    with pytest.raises(ViewerError, match="seconds"):
        viewer_data({"k": waving}, keyframes=[KeyframeInfo(float("nan"), "x")])
    from freemotion.body.mjcf import ModelParts

    with pytest.raises(ViewerError, match="do not compile"):
        viewer_data({"k": waving}, parts=ModelParts(worldbody_xml='<geom type="nonsense"/>'))


def test_keyframes_are_sorted_by_time(waving):
    ks = keyframes()[::-1]
    d = viewer_data({"k": waving}, keyframes=ks)
    assert [k["time_s"] for k in d["keyframes"]] == [0.0, 1.0, 1.8]


def test_cli_view_writes_the_page(tmp_path, waving):
    import typer

    from freemotion.viewer.cli import register

    app, bench, ev = typer.Typer(), typer.Typer(), typer.Typer()
    app.add_typer(bench, name="bench")
    app.add_typer(ev, name="eval")
    register(app, bench_app=bench, eval_app=ev)
    kin = waving.save(tmp_path / "kin.npz")
    trk = waving.slice(0, 20).save(tmp_path / "trk.npz")
    (tmp_path / "kf.png").write_bytes(png_bytes())
    (tmp_path / "kf.json").write_text(json.dumps([
        {"time_s": 0.5, "description": "lift", "details": {"commands": "bend"},
         "image": "kf.png"}]))
    out = tmp_path / "out" / "viewer.html"
    r = CliRunner().invoke(app, ["view", str(kin), "--tracked", str(trk), "--keyframes",
                                 str(tmp_path / "kf.json"), "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    result = json.loads(r.output)
    assert result["clips"] == {"kinematic": waving.num_frames, "tracked": 20}
    assert result["keyframes"] == 1 and out.is_file()
    r = CliRunner().invoke(app, ["view", str(tmp_path / "kf.png"), "--out", str(out)])
    assert r.exit_code == 2 and "cannot read clip" in r.output
    r = CliRunner().invoke(app, ["bench", "viewer", "--seconds", "0.5", "--json"])
    assert r.exit_code == 0 and json.loads(r.output)["frames"] == 11
