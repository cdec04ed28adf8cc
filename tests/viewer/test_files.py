"""``view_files`` (what ``freemotion view`` does): the page for clip files, errors first."""

from __future__ import annotations

import json

import pytest

from freemotion.motion.clip import ClipError
from freemotion.physics.scene import SceneError
from freemotion.viewer.files import view_files
from freemotion.viewer.scene_data import ViewerError

from .clips import waving_clip


@pytest.fixture(scope="module")
def clip_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("clips")
    clip = waving_clip(1.0)
    return clip.save(d / "kin.npz"), clip.slice(0, 7).save(d / "trk.npz")


def test_the_page_holds_both_clips_in_the_scene(tmp_path, clip_files):
    kin, trk = clip_files
    page = view_files(kin, tmp_path / "v" / "page.html", tracked=trk, scene="stepping_stones")
    assert page.html == (tmp_path / "v" / "page.html").resolve() and page.html.is_file()
    assert page.bytes == page.html.stat().st_size
    assert page.clips == {"kinematic": 21, "tracked": 7} and page.keyframes == 0
    assert page.to_dict() == {"html": str(page.html), "bytes": page.bytes,
                              "clips": page.clips, "keyframes": 0}
    text = page.html.read_text()
    assert "<title>kin" in text  # the default title is the clip's file name
    assert "stone" in text  # the stepping-stones scene is in the page data


@pytest.mark.parametrize("what, error", [("clip", ClipError), ("scene", SceneError),
                                         ("keyframes", ViewerError)])
def test_bad_input_raises_before_the_page_is_written(tmp_path, clip_files, what, error):
    kin, _ = clip_files
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"not": "a list"}))
    args = {"clip": dict(clip=bad), "scene": dict(clip=kin, scene="moon"),
            "keyframes": dict(clip=kin, keyframes=bad)}[what]
    with pytest.raises(error):
        view_files(out=tmp_path / "page.html", **args)
    assert not (tmp_path / "page.html").exists()
