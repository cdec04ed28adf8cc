"""``freemotion bench render``: time per picture of the offscreen renderer.

Frames are random standing-ish poses (the standing pose with every hinge moved by up to
``jitter_deg`` and a random heading), seen by the default front-left camera. The first frame
(context warm-up) is timed apart and left out of the statistics.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from freemotion.body.pose import Pose
from freemotion.render.renderer import (
    DEFAULT_HEIGHT,
    DEFAULT_OFFSAMPLES,
    DEFAULT_SHADOW_SIZE,
    DEFAULT_WIDTH,
    Renderer,
    encode_png,
)

DEFAULT_FRAMES = 40
JITTER_DEG = 15.0


def standing_ish_poses(n: int, seed: int = 0, jitter_deg: float = JITTER_DEG) -> list[Pose]:
    """``n`` poses near :meth:`Pose.standing`: hinges jittered uniformly by ±``jitter_deg``
    (then clamped to the joint ranges) and a uniform random heading about +Z."""
    rng = np.random.default_rng(seed)
    base = Pose.standing()
    out = []
    for _ in range(n):
        p = base.copy()
        p.angles = p.angles + np.radians(rng.uniform(-jitter_deg, jitter_deg, p.angles.shape))
        p.clamp_to_limits()
        yaw = rng.uniform(-math.pi, math.pi)
        p.root_quat = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
        out.append(p)
    return out


def _ms(seconds: list[float]) -> tuple[float, float]:
    a = 1e3 * np.asarray(seconds)
    return float(np.median(a)), float(np.percentile(a, 95))


def bench_render(frames: int = DEFAULT_FRAMES, width: int = DEFAULT_WIDTH,
                 height: int = DEFAULT_HEIGHT, shadow_size: int = DEFAULT_SHADOW_SIZE,
                 offsamples: int = DEFAULT_OFFSAMPLES, labels: bool = False,
                 seed: int = 0) -> dict:
    """Render ``frames`` + 1 pictures and report milliseconds per frame (render only) and per
    PNG encoding, excluding the first (warm-up) frame."""
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    poses = standing_ish_poses(frames + 1, seed)
    t0 = time.perf_counter()
    with Renderer(width, height, shadow_size=shadow_size, offsamples=offsamples) as r:
        build_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        r.render(poses[0], labels=labels)
        warmup_s = time.perf_counter() - t0
        render_s, png_s, png_bytes = [], [], []
        for pose in poses[1:]:
            t0 = time.perf_counter()
            img = r.render(pose, labels=labels)
            t1 = time.perf_counter()
            data = encode_png(img)
            t2 = time.perf_counter()
            render_s.append(t1 - t0)
            png_s.append(t2 - t1)
            png_bytes.append(len(data))
    median, p95 = _ms(render_s)
    png_median, png_p95 = _ms(png_s)
    return {
        "bench": "render",
        "median_ms": round(median, 2),
        "p95_ms": round(p95, 2),
        "png_median_ms": round(png_median, 2),
        "png_p95_ms": round(png_p95, 2),
        "png_median_bytes": int(np.median(png_bytes)),
        "frames": frames,
        "width": width,
        "height": height,
        "shadow_size": shadow_size,
        "offsamples": offsamples,
        "labels": labels,
        "warmup_ms": round(1e3 * warmup_s, 2),
        "build_ms": round(1e3 * build_s, 2),
        "mujoco_gl": os.environ.get("MUJOCO_GL", ""),
        "cpu_count": os.cpu_count(),
    }
