"""Real offscreen pictures (MuJoCo + EGL/Mesa): content, colours, arrows, camera, labels, scenes."""

import io
import math

import numpy as np
import pytest
from PIL import Image

from freemotion.body.mjcf import ModelParts
from freemotion.body.pose import Pose
from freemotion.render import CameraState, Renderer, RenderError, orbit
from freemotion.render.scene import ArrowSpec
from tests.render import masks


@pytest.fixture(scope="module")
def renderer():
    with Renderer() as r:
        yield r


@pytest.fixture(scope="module")
def standing(renderer) -> np.ndarray:
    return renderer.render(Pose.standing())


def raised_arms_bent_knee() -> Pose:
    p = Pose.standing()
    p.set_joint("left_shoulder", {"x": math.radians(60.0)})
    p.set_joint("right_shoulder", {"x": math.radians(-60.0)})
    p.set_joint("left_hip", {"y": math.radians(-60.0)})
    p.set_joint("left_knee", {"y": math.radians(80.0)})
    return p


def test_picture_is_not_blank_and_shows_the_humanoid(standing):
    assert standing.shape == (512, 512, 3) and standing.dtype == np.uint8
    assert standing.std() > 20
    assert masks.left_blue(standing).sum() > 500
    assert masks.right_yellow(standing).sum() > 500


def test_arrow_colours_are_pure_and_only_from_the_arrows(renderer, standing):
    assert masks.pure_red(standing).sum() > 150
    assert masks.pure_green(standing).sum() > 150
    with Renderer(arrows=None) as bare:
        img = bare.render(Pose.standing())
    assert masks.pure_red(img).sum() < 5 and masks.pure_green(img).sum() < 5


def test_arrow_tips_land_where_they_are_projected(renderer):
    """Green ends at tail + length * (MuJoCo +Y), red at tail + length * (+X): checks the arrows'
    directions, their drawn length and the projection used for labels."""
    pose = Pose.standing()
    for az in (-100.0, 45.0, 170.0):
        cam = CameraState(azimuth_deg=az)
        img = renderer.render(pose, cam)
        cp = renderer.camera_pose(pose, cam)
        pelvis = pose.root_pos
        found = (masks.pure_green(img), masks.pure_red(img))
        for (tail, tip, _, text), mask in zip(ArrowSpec().segments(pelvis, az), found,
                                              strict=True):
            ys, xs = np.nonzero(mask)
            uv, _ = renderer.project(np.array([tail, tip]), cp)
            for u, v in uv:
                assert 0 <= u < 512 and 0 <= v < 512, (az, text)
                assert np.min(np.hypot(xs - u, ys - v)) < 8, (az, text)


def test_world_anchored_arrows_stay_put(renderer):
    spec = ArrowSpec(anchor="world")
    a = spec.segments(np.array([3.0, 1.0, 0.9]), 45.0)
    b = spec.segments(np.zeros(3), -120.0)
    assert np.allclose(a[0][0], b[0][0]) and np.allclose(a[1][1], b[1][1])
    follow = ArrowSpec(anchor="pelvis").segments(np.array([3.0, 1.0, 0.9]), 0.0)
    assert np.allclose(follow[0][0][:2], np.array([3.0, 1.0]) + spec.origin)
    with pytest.raises(ValueError, match="anchor"):
        ArrowSpec(anchor="camera")


def test_left_is_blue_and_on_the_right_of_the_picture_from_the_front(renderer, standing):
    # From the front left, the humanoid's left side is on the picture's right.
    assert masks.centroid_x(masks.left_blue(standing)) > masks.centroid_x(
        masks.right_yellow(standing))
    behind = renderer.render(Pose.standing(), orbit(CameraState(), 180.0))
    assert masks.centroid_x(masks.left_blue(behind)) < masks.centroid_x(
        masks.right_yellow(behind))


def test_mujoco_camera_matches_our_camera_pose(renderer):
    pose = raised_arms_bent_knee()
    pose.root_pos[:2] = [1.5, -0.7]
    cam = CameraState(azimuth_deg=130.0, distance_m=2.7, height_m=0.4)
    renderer.render(pose, cam)
    scene = renderer._renderer.scene
    ours = renderer.camera_pose(pose, cam)
    eyes = [scene.camera[0], scene.camera[1]]  # stereo eyes; a mono picture uses their mean
    got = np.mean([np.array(e.pos) for e in eyes], axis=0)
    assert np.allclose(got, ours.position, atol=1e-5)
    assert np.allclose(np.array(scene.camera[0].forward), ours.forward, atol=1e-5)
    assert np.allclose(np.array(scene.camera[0].up), ours.up, atol=1e-5)


def test_rotating_changes_the_picture_and_a_full_turn_restores_it(renderer, standing):
    pose, cam = Pose.standing(), CameraState()
    turned = renderer.render(pose, orbit(cam, 90.0))
    assert np.abs(turned.astype(int) - standing).mean() > 5
    back = cam
    for _ in range(4):
        back = orbit(back, 90.0)
    full = renderer.render(pose, back)
    assert np.abs(full.astype(int) - standing).max() <= 2


def test_camera_follows_the_pelvis(renderer, standing):
    moved = Pose.standing()
    moved.root_pos[:2] += [2.0, 1.0]
    img = renderer.render(moved)
    for m in (masks.left_blue, masks.right_yellow):
        assert abs(masks.centroid_x(m(img)) - masks.centroid_x(m(standing))) < 3
        assert abs(m(img).sum() - m(standing).sum()) < 0.1 * m(standing).sum()


def test_labels_add_text(renderer, standing):
    pose = Pose.standing()
    one = renderer.render(pose, labels=["left_knee"])
    every = renderer.render(pose, labels=True)
    changed_one = (np.abs(one.astype(int) - standing).sum(-1) > 60).sum()
    changed_all = (np.abs(every.astype(int) - standing).sum(-1) > 60).sum()
    assert changed_one > 100
    assert changed_all > 10 * changed_one
    assert renderer.render(pose, labels="head_top").shape == standing.shape
    with pytest.raises(RenderError, match="unknown label"):
        renderer.render(pose, labels=["left_kneee"])


def test_scene_box_and_height_field_appear():
    n = 16
    x = np.linspace(-1, 1, n)
    bumps = np.clip(1.0 - (x[:, None] ** 2 + x[None, :] ** 2), 0.0, 1.0)
    parts = ModelParts(
        asset_xml=(f'<hfield name="hill" nrow="{n}" ncol="{n}" size="0.8 0.8 0.4 0.02" '
                   f'elevation="{" ".join(f"{v:.3f}" for v in bumps.ravel())}"/>'),
        worldbody_xml=('<geom name="box" type="box" pos="0.9 -0.9 0.2" size="0.2 0.2 0.2" '
                       'rgba="0.6 0.1 0.8 1"/>'
                       '<geom name="hill" type="hfield" hfield="hill" pos="0.2 1.6 0" '
                       'rgba="0.1 0.7 0.6 1"/>'),
    )
    with Renderer(256, 256, parts) as r:
        img = r.render(Pose.standing())
    with Renderer(256, 256) as r:
        plain = r.render(Pose.standing())
    assert masks.purple(img).sum() > 100 and masks.purple(plain).sum() == 0
    assert masks.teal(img).sum() > 100 and masks.teal(plain).sum() == 0


@pytest.mark.parametrize("size", [(97, 61), (640, 360), (64, 300)])
def test_any_size(size):
    w, h = size
    with Renderer(w, h, shadow_size=256) as r:
        img = r.render(raised_arms_bent_knee())
        assert r.render(raised_arms_bent_knee(), labels=True).shape == (h, w, 3)
    assert img.shape == (h, w, 3)
    assert img.std() > 10
    assert masks.left_blue(img).sum() > 0 and masks.right_yellow(img).sum() > 0


def test_png_and_video_frames(renderer, standing):
    png = renderer.render_png(Pose.standing())
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png)).convert("RGB")), standing)
    poses = [Pose.standing(), raised_arms_bent_knee(), Pose.standing()]
    frames = list(renderer.render_poses(poses))
    assert len(frames) == 3
    assert np.array_equal(frames[0], frames[2]) and not np.array_equal(frames[0], frames[1])


def test_shadows_can_be_turned_off(standing):
    with Renderer(shadow_size=0) as r:
        img = r.render(Pose.standing())
    assert np.abs(img.astype(int) - standing).mean() > 0.2


def test_bad_input_gives_clear_errors(renderer):
    bad = Pose.standing()
    bad.angles[3, 1] = np.nan  # bypasses Pose's own check
    with pytest.raises(RenderError, match="NaN"):
        renderer.render(bad)
    with pytest.raises(RenderError, match="needs a Pose"):
        renderer.render("standing")
    with pytest.raises(RenderError, match="CameraState"):
        renderer.render(Pose.standing(), camera=(45, 3, 0.6))
    for w, h in [(0, 512), (512, -1), (1.5, 512), (10**6, 10)]:
        with pytest.raises(RenderError, match="pixels"):
            Renderer(w, h)
    with pytest.raises(RenderError, match="shadow_size"):
        Renderer(shadow_size=-1)
    with pytest.raises(RenderError, match="does not compile"):
        Renderer(parts=ModelParts(worldbody_xml='<geom type="box"/>'))
    r = Renderer(32, 32)
    r.close()
    assert r.closed
    with pytest.raises(RenderError, match="closed"):
        r.render(Pose.standing())


def test_example_pictures_look_right(renderer, tmp_path_factory):
    """Writes the example pictures for a human (or an MLLM) to look at, and checks what they
    show: the picture rendered, both sides of the humanoid, the arms up where they are raised."""
    out = tmp_path_factory.mktemp("render_examples")
    figures = {}
    for name, pose, labels in [("standing", Pose.standing(), None),
                               ("raised_arms_bent_knee", raised_arms_bent_knee(), True)]:
        png = renderer.render_png(pose, labels=labels)
        (out / f"{name}.png").write_bytes(png)
        img = np.asarray(Image.open(out / f"{name}.png").convert("RGB"))
        assert np.array_equal(img, renderer.render(pose, labels=labels)), name
        assert masks.left_blue(img).sum() > 500 and masks.right_yellow(img).sum() > 500, name
        figures[name] = np.nonzero(masks.left_blue(img) | masks.right_yellow(img))
    print(f"example pictures in {out}")
    # Raised sideways, the arms reach far above the hanging arms' shoulders and widen the figure.
    (sy, sx), (ry, rx) = figures["standing"], figures["raised_arms_bent_knee"]
    assert ry.min() < sy.min() - 60
    assert np.ptp(rx) > np.ptp(sx) + 30
    # The labelled picture carries text where the unlabelled one of the same pose has none.
    plain = renderer.render(raised_arms_bent_knee())
    labelled = np.asarray(Image.open(out / "raised_arms_bent_knee.png").convert("RGB"))
    assert (np.abs(labelled.astype(int) - plain).sum(-1) > 60).sum() > 1000
