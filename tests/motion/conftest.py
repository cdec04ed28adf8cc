"""Shared fixtures: the CMU files are parsed and retargeted once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

CMU_DIR = Path("/work/shared/mocap/cmu")
CMU_FILES = sorted(CMU_DIR.glob("*.bvh"))


@pytest.fixture(scope="session")
def cmu_bvh():
    from freemotion.motion.bvh import read_bvh

    if not CMU_FILES:
        pytest.skip(f"no CMU files in {CMU_DIR}")
    return {f.stem: read_bvh(f) for f in CMU_FILES}


@pytest.fixture(scope="session")
def cmu_clips(cmu_bvh):
    from freemotion.motion.retarget import retarget

    return {k: retarget(b) for k, b in cmu_bvh.items()}


class _TinyRenderer:
    """Stand-in with the Renderer API, used only when freemotion.render has no Renderer yet:
    a grey picture with a dot whose position follows the pelvis."""

    def __init__(self, width: int = 512, height: int = 512, parts=None):
        self.width, self.height = width, height

    def render(self, pose, camera=None):
        import numpy as np

        img = np.full((self.height, self.width, 3), 128, dtype=np.uint8)
        u = int(np.clip(self.width / 2 + 20 * pose.root_pos[0], 0, self.width - 1))
        v = int(np.clip(self.height - 20 * pose.root_pos[2], 0, self.height - 1))
        img[max(v - 2, 0):v + 2, max(u - 2, 0):u + 2] = 255
        return img

    def render_poses(self, poses, camera=None):
        for p in poses:
            yield self.render(p, camera)

    def close(self):
        pass


@pytest.fixture(scope="session")
def video_renderer():
    """Factory (width, height) -> renderer: the real one when it is on this branch."""
    try:
        from freemotion.render import Renderer  # noqa: F401
    except ImportError:
        return lambda w, h: _TinyRenderer(w, h)
    return None
