"""Clips recorded in a world get that world: the benchmark's scene files
(:func:`freemotion.tracking.bench.clip_scene`) and the seated CMU clip resting on its chair in
the real simulation."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.tracking.bench import CLIP_SCENES_DIR, clip_scene, load_cmu
from freemotion.tracking.pd import PDTracker

SEATED_CLIP = "143_18"  # sit down, get up (twice); bench_scenes/ has its chair


def test_every_shipped_clip_scene_loads():
    files = sorted(CLIP_SCENES_DIR.glob("*.yaml"))
    assert files, f"no scene files in {CLIP_SCENES_DIR}"
    for f in files:
        scene = clip_scene(f.stem)
        assert scene is not None and scene.type == "objects"
        assert scene.geometry.primitives  # it puts something into the world


def test_a_scene_beside_the_clip_takes_precedence_and_open_ground_is_none(tmp_path):
    Scene.parse("terrain").save(tmp_path / f"{SEATED_CLIP}.scene.yaml")
    own = clip_scene(SEATED_CLIP, tmp_path)
    assert own is not None and own.type == "terrain"
    assert clip_scene("no_such_clip", tmp_path) is None


def _hold(clip: Clip, frame: int, seconds: float) -> Clip:
    """``clip``'s pose at ``frame`` held still for ``seconds``."""
    n = int(seconds * clip.fps) + 1
    return Clip(clip.fps, np.repeat(clip.root_pos[frame:frame + 1], n, axis=0),
                np.repeat(clip.root_quat[frame:frame + 1], n, axis=0),
                np.repeat(clip.angles[frame:frame + 1], n, axis=0))


@pytest.mark.shared("cmu")
def test_the_seated_pose_rests_on_its_chair_and_falls_without_it():
    clip = load_cmu(SEATED_CLIP)
    assert clip is not None
    seated = int(np.argmin(clip.root_pos[:, 2]))  # the lowest pelvis: sitting
    hold = _hold(clip, seated, 1.0)
    chair = clip_scene(SEATED_CLIP)
    assert chair is not None
    on_chair = PDTracker(stop_on_failure=False).track(hold, chair)
    on_floor = PDTracker(stop_on_failure=False).track(hold, Scene.flat())
    z_ref = float(clip.root_pos[seated, 2])
    # On the chair the pelvis stays where the clip sits; without it the body drops to the floor.
    assert on_chair.success, on_chair.reason
    assert np.abs(on_chair.clip.root_pos[:, 2] - z_ref).max() < 0.05
    assert np.linalg.norm(on_chair.clip.root_pos[-1, :2] - clip.root_pos[seated, :2]) < 0.05
    assert on_floor.clip.root_pos[-1, 2] < z_ref - 0.15
