"""``freemotion bench viewer``: how big and how fast the viewer page is."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from freemotion.body.pose import Pose
from freemotion.motion.clip import Clip
from freemotion.viewer.page import write_viewer


def walking_like_clip(seconds: float, fps: float) -> Clip:
    """A synthetic clip: the pelvis moves forward while hips, knees and shoulders swing."""
    poses = []
    n = int(round(seconds * fps)) + 1
    for i in range(n):
        t = i / fps
        p = Pose.standing()
        s = np.sin(2 * np.pi * t)
        p.set_joint("left_hip", {"y": -0.4 * s})
        p.set_joint("right_hip", {"y": 0.4 * s})
        p.set_joint("left_knee", {"y": 0.5 * max(s, 0.0)})
        p.set_joint("right_knee", {"y": 0.5 * max(-s, 0.0)})
        p.set_joint("left_shoulder", {"y": 0.3 * s})
        p.set_joint("right_shoulder", {"y": -0.3 * s})
        p.root_pos = p.root_pos + np.array([0.8 * t, 0.0, 0.0])
        poses.append(p)
    return Clip.from_poses(poses, fps=fps, meta={"source": "bench"})


def bench_viewer(seconds: float = 10.0, fps: float = 20.0, browser: bool = False) -> dict:
    """Export time (s) and size (bytes) of a page with two clips of ``seconds`` at ``fps``;
    with ``browser``, seconds from navigation to the first drawn frame in headless Chromium."""
    kin = walking_like_clip(seconds, fps)
    tracked = Clip(kin.fps, kin.root_pos + np.array([0.0, 0.0, -0.01]), kin.root_quat,
                   kin.angles * 0.95)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        path = write_viewer(Path(d) / "viewer.html", clips={"kinematic": kin, "tracked": tracked},
                            title="bench")
        export_s = time.perf_counter() - t0
        one = write_viewer(Path(d) / "one.html", clips={"kinematic": kin})
        result: dict[str, Any] = {
            "seconds": seconds, "fps": fps, "frames": kin.num_frames,
            "export_two_clips_s": round(export_s, 4),
            "html_bytes_two_clips": path.stat().st_size,
            "html_bytes_one_clip": one.stat().st_size,
        }
        if browser:
            from freemotion.viewer.browser import Browser, find_chromium

            if find_chromium() is None:
                result["browser"] = "no chromium found"
            else:
                with Browser() as b:
                    t0 = time.perf_counter()
                    page = b.open(path.resolve().as_uri())
                    page.wait_for("window.viewer && window.viewer.state.framesDrawn > 0")
                    result["browser_first_draw_s"] = round(time.perf_counter() - t0, 3)
                    result["renderer"] = page.evaluate("viewer.state.renderer")
    return result
