"""Test clips and pages for the viewer tests (real poses, real MuJoCo, real pictures)."""

from __future__ import annotations

import io
import math

import numpy as np
from PIL import Image

from freemotion.body.mjcf import ModelParts
from freemotion.body.pose import Pose
from freemotion.motion.clip import Clip
from freemotion.viewer import KeyframeInfo

FPS = 20.0


def bend(pose: Pose, joint: str, axis: str, delta_rad: float) -> None:
    """Add ``delta_rad`` to one hinge of ``pose`` (so the standing pose's arms stay down)."""
    pose.set_joint(joint, {axis: pose.joint_angles(joint)[axis] + delta_rad})


def waving_clip(seconds: float = 2.0, *, drift: float = 0.4) -> Clip:
    """Standing, the right arm waving and the left knee bending, the pelvis moving forward."""
    n = int(round(seconds * FPS)) + 1
    poses = []
    for i in range(n):
        t = i / FPS
        p = Pose.standing()
        bend(p, "right_shoulder", "x", -math.radians(70) * abs(math.sin(2 * t)))
        bend(p, "left_knee", "y", math.radians(50) * abs(math.sin(1.5 * t)))
        bend(p, "left_hip", "y", -math.radians(30) * abs(math.sin(1.5 * t)))
        p.root_pos = p.root_pos + np.array([drift * t, 0.0, 0.0])
        poses.append(p)
    return Clip.from_poses(poses, fps=FPS, meta={"source": "test"})


def standing_clip(frames: int = 3) -> Clip:
    return Clip.from_poses([Pose.standing() for _ in range(frames)], fps=FPS)


def png_bytes(rgb: tuple[int, int, int] = (200, 60, 50), size: tuple[int, int] = (96, 64)) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", size, rgb).save(buf, "PNG")
    return buf.getvalue()


def keyframes() -> list[KeyframeInfo]:
    return [
        KeyframeInfo(0.0, "Stand upright, arms relaxed.", {"commands": "none"}, png_bytes()),
        KeyframeInfo(1.0, "Raise the right arm </script> and bend the left knee.",
                     {"commands": "rotate right_shoulder x -70\nbend left_knee 50"},
                     png_bytes((40, 160, 70))),
        KeyframeInfo(1.8, "Hold.", {}, None),
    ]


def hfield_elevation(nrow: int = 12, ncol: int = 16) -> np.ndarray:
    """An asymmetric bump field in [0, 1] (row i at -y … +y after MuJoCo compiles it)."""
    y = np.linspace(0.0, 1.0, nrow)[:, None]
    x = np.linspace(0.0, 1.0, ncol)[None, :]
    return 0.5 + 0.5 * np.sin(5 * x + 0.3) * np.cos(3 * y) * (0.5 + x)


def scene_parts() -> ModelParts:
    """A plane, a height field and one object of each primitive type."""
    e = hfield_elevation()
    e = (e - e.min()) / (e.max() - e.min())
    asset = (f'<hfield name="terrain" nrow="{e.shape[0]}" ncol="{e.shape[1]}" '
             f'size="1.5 1.0 0.3 0.1" elevation="{" ".join(f"{v:.5f}" for v in e.ravel())}"/>')
    world = (
        '<geom name="floor" type="plane" size="0 0 0.5" rgba="0.8 0.8 0.78 1"/>'
        '<geom name="terrain" type="hfield" hfield="terrain" pos="4 0 0" rgba="0.55 0.7 0.5 1"/>'
        '<geom name="crate" type="box" size="0.3 0.2 0.25" pos="1.2 0.8 0.25" euler="0 0 0.5" '
        'rgba="0.8 0.3 0.3 1"/>'
        '<geom name="post" type="cylinder" size="0.2 0.4" pos="1.0 -0.9 0.4" rgba="0.3 0.7 0.3 1"/>'
        '<geom name="ball" type="sphere" size="0.25" pos="2 0 0.25" rgba="0.6 0.3 0.8 1"/>'
        '<geom name="rail" type="capsule" fromto="1.5 -0.5 0.1 2.0 -1.0 0.1" size="0.1" '
        'rgba="0.9 0.5 0.1 1"/>'
        '<geom name="egg" type="ellipsoid" size="0.3 0.15 0.1" pos="0.8 0 1.8" '
        'rgba="0.2 0.8 0.8 1"/>'
        '<body name="table" pos="-1 1 0"><geom name="table_top" type="box" size="0.4 0.3 0.02" '
        'pos="0 0 0.7" rgba="0.6 0.45 0.3 1"/></body>'
    )
    return ModelParts(asset_xml=asset, worldbody_xml=world)
