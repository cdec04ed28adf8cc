"""The page in a real headless Chromium: loads cleanly, draws, plays, jumps to keyframes."""

import io
import os
import shutil
import time

import numpy as np
import pytest
from PIL import Image

from freemotion.render import Renderer
from freemotion.viewer import KeyframeInfo, write_viewer
from freemotion.viewer.browser import SWIFTSHADER_FLAGS, Browser, find_chromium
from tests.viewer.clips import keyframes, scene_parts, standing_clip, waving_clip

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(find_chromium() is None,
                       reason="no Chromium binary (install the Debian package 'chromium' or set "
                              "FREEMOTION_CHROMIUM)"),
]

#: Set to a folder to keep the screenshots for a look.
SHOTS_ENV = "FREEMOTION_VIEWER_SHOTS"


def keep(path) -> None:
    folder = os.environ.get(SHOTS_ENV)
    if folder:
        os.makedirs(folder, exist_ok=True)
        shutil.copy(path, folder)


@pytest.fixture(scope="module")
def page_path(tmp_path_factory):
    """Kinematic + tracked clips, keyframes with a real rendered picture of the first pose."""
    clip = waving_clip()
    with Renderer(width=256, height=256) as r:
        picture = r.render(clip.pose(0))
    buf = io.BytesIO()
    Image.fromarray(picture).save(buf, "PNG")
    kfs = keyframes()
    kfs[0] = KeyframeInfo(kfs[0].time_s, kfs[0].description, kfs[0].details, buf.getvalue())
    tracked = waving_clip(1.8, drift=0.38)
    return write_viewer(tmp_path_factory.mktemp("viewer") / "viewer.html",
                        clips={"kinematic": clip, "tracked": tracked}, keyframes=kfs,
                        title="browser test")


def canvas_pixels(page) -> np.ndarray:
    """The canvas region of a screenshot, (H, W, 3) uint8."""
    png = page.screenshot()
    rect = page.evaluate("(() => { const r = document.getElementById('fm-canvas')"
                         ".getBoundingClientRect(); "
                         "return [r.left, r.top, r.right, r.bottom]; })()")
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    x0, y0, x1, y1 = (int(round(v)) for v in rect)
    return img[y0:y1, x0:x1]


def blue_mask(img: np.ndarray) -> np.ndarray:  # the left side's colour (0.20, 0.45, 0.95)
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (b > 140) & (b - r > 70) & (b - g > 30)


def yellow_mask(img: np.ndarray) -> np.ndarray:  # the right side's colour (0.98, 0.78, 0.10)
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 140) & (g > 100) & (r - b > 100) & (g - b > 70)


def errors_of(browser) -> list[str]:
    return [f"{e.level}: {e.text}" for e in browser.console if e.level in ("error", "exception")]


def open_viewer(browser, path, query: str = ""):
    page = browser.open(path.resolve().as_uri() + query)
    page.wait_for("window.viewer && window.viewer.state.framesDrawn > 0")
    return page


@pytest.fixture(scope="module")
def browser():
    """Chromium with exactly the project's headless flags."""
    with Browser() as b:
        yield b


@pytest.fixture
def page(browser, page_path):
    """This test's own tab of the page: the mode, speed, camera and frame it changes go with
    it (only Chromium is shared)."""
    tab = open_viewer(browser, page_path)
    yield tab
    target = browser.call("Target.getTargetInfo", session=tab.session)["targetInfo"]["targetId"]
    browser.call("Target.closeTarget", {"targetId": target})


def test_loads_without_console_errors(browser, page):
    assert page.evaluate("viewer.state.renderer") in ("webgl", "canvas2d")
    assert page.evaluate("viewer.errors") == []
    assert errors_of(browser) == []
    assert page.evaluate("viewer.clips.map(c => c.name)") == ["kinematic", "tracked"]
    assert page.evaluate("document.querySelectorAll('.fm-label').length") == 2  # side by side


def test_canvas_is_drawn_with_both_sides_coloured(page, tmp_path):
    page.evaluate("viewer.seek(0); viewer.redraw()")
    shot = tmp_path / "viewer.png"
    shot.write_bytes(page.screenshot())
    keep(shot)
    img = canvas_pixels(page)
    assert img.std() > 15  # not blank
    assert blue_mask(img).sum() > 300 and yellow_mask(img).sum() > 300


def test_play_advances_the_frame_counter(page):
    # Slow enough (20 s of playing) that a stall of the loaded machine cannot reach the end,
    # where playback stops by itself and the second click would start it again.
    page.evaluate("viewer.pause(); viewer.seek(0); viewer.setSpeed(0.1)")
    assert page.evaluate("document.getElementById('fm-frame').textContent").startswith("frame 0 /")
    page.click("#fm-play")
    assert page.evaluate("viewer.state.playing") is True
    page.wait_for("viewer.state.frame >= 3", timeout_s=10)
    text = page.evaluate("document.getElementById('fm-frame').textContent")
    assert int(text.split()[1]) >= 3
    assert "pause" in page.evaluate("document.getElementById('fm-play').textContent")
    page.click("#fm-play")
    assert page.evaluate("viewer.state.playing") is False
    frame = page.evaluate("viewer.state.frame")
    time.sleep(0.3)
    assert page.evaluate("viewer.state.frame") == frame


def test_keyframe_marker_jumps_and_shows_text_and_picture(page):
    assert page.evaluate("document.querySelectorAll('.fm-marker').length") == 3
    page.click(".fm-marker:nth-child(2)")
    assert page.evaluate("viewer.state.time") == pytest.approx(1.0)
    assert page.evaluate("viewer.state.frame") == 20
    assert page.evaluate("document.getElementById('fm-slider').value") == "20"
    desc = page.evaluate("document.getElementById('fm-kf-desc').textContent")
    assert desc.startswith("Raise the right arm </script>")
    assert "bend left_knee 50" in page.evaluate("document.getElementById('fm-kf-details')"
                                                ".textContent")
    src = page.evaluate("document.getElementById('fm-kf-img').src")
    assert src.startswith("data:image/png;base64,")
    page.click(".fm-marker:nth-child(1)")
    assert page.wait_for("document.getElementById('fm-kf-img').naturalWidth") == 256
    page.click(".fm-marker:nth-child(3)")
    assert page.evaluate("document.getElementById('fm-kf-img').hidden") is True


def test_speed_mode_and_orbit_controls(page):
    page.evaluate("(() => { const s = document.getElementById('fm-speed'); s.value = '0.25';"
                  " s.dispatchEvent(new Event('change')); })()")
    assert page.evaluate("viewer.state.speed") == 0.25
    page.evaluate("(() => { const s = document.getElementById('fm-mode'); s.value = 'overlay';"
                  " s.dispatchEvent(new Event('change')); })()")
    assert page.evaluate("document.querySelectorAll('.fm-label').length") == 1
    az = page.evaluate("viewer.state.cam.az")
    dist = page.evaluate("viewer.state.cam.dist")
    rect = page.evaluate("(() => { const r = document.getElementById('fm-canvas')"
                         ".getBoundingClientRect(); "
                         "return [r.left, r.top, r.width, r.height]; })()")
    cx, cy = rect[0] + rect[2] / 2, rect[1] + rect[3] / 2
    page.drag(cx, cy, cx + 100, cy)
    assert page.evaluate("viewer.state.cam.az") == pytest.approx(az - 40.0, abs=1.0)
    page.browser.call("Input.dispatchMouseEvent", {"type": "mouseWheel", "x": cx, "y": cy,
                                                   "deltaX": 0, "deltaY": 300},
                      session=page.session)
    page.wait_for(f"viewer.state.cam.dist > {dist}")


@pytest.mark.parametrize("renderer", ["webgl", "canvas2d"])
def test_each_renderer_draws_the_scene_with_left_blue_on_the_left(renderer, page_path, tmp_path):
    """A standing humanoid seen from its front-left: its left side (blue) is right of its right
    side (yellow) in the picture, as a person facing the camera; scene objects are drawn."""
    path = write_viewer(tmp_path / "scene.html", clips={"kinematic": standing_clip()},
                        parts=scene_parts(), keyframes=keyframes()[:1])
    flags = SWIFTSHADER_FLAGS if renderer == "webgl" else ()
    query = "?renderer=canvas2d" if renderer == "canvas2d" else ""
    with Browser(extra_flags=flags) as b:
        page = open_viewer(b, path, query)
        assert page.evaluate("viewer.state.renderer") == renderer
        page.evaluate("viewer.redraw()")
        shot = tmp_path / f"scene_{renderer}.png"
        shot.write_bytes(page.screenshot())
        keep(shot)
        img = canvas_pixels(page)
        assert errors_of(b) == []
    assert img.std() > 15
    blue, yellow = blue_mask(img), yellow_mask(img)
    assert blue.sum() > 300 and yellow.sum() > 300
    assert np.nonzero(blue)[1].mean() > np.nonzero(yellow)[1].mean()
    red = (img[..., 0].astype(int) > 150) & (img[..., 1] < 110) & (img[..., 2] < 110)
    assert red.sum() > 200  # the crate (0.8, 0.3, 0.3) in front of the humanoid
