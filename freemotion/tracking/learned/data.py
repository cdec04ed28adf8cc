"""Training data: clips at the control rate in scenes ("tasks"), their reference states.

A :class:`Task` is one clip in one scene. Its reference is the clip resampled at the control rate
(20 Hz), padded with its last frame to at least ``min_frames`` frames (the paper pads clips
shorter than the rollout), with per-frame body states (:func:`reference_states`: the clip's pose
with finite-difference velocities, as :meth:`Simulation.set_from_clip` sets them) and height
maps in the task's scene.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from freemotion.errors import InputError
from freemotion.motion.clip import Clip
from freemotion.motion.io import CLIP_SUFFIXES
from freemotion.physics.character import CONTROL_HZ
from freemotion.physics.scene import Scene
from freemotion.tracking.learned.features import pack_state, state_height_maps

if TYPE_CHECKING:
    from freemotion.physics.sim import Simulation


class TrackingDataError(InputError):
    """Clips that cannot be used for training (no such file or folder, not a clip file); an
    unreadable clip raises :class:`freemotion.motion.io.ClipReadError`."""


def control_rate(clip: Clip) -> Clip:
    """The clip at the control rate (20 fps)."""
    from freemotion.motion.interpolate import resample

    return resample(clip, CONTROL_HZ)


def pad_clip(clip: Clip, min_frames: int) -> Clip:
    """The clip padded with copies of its last frame to at least ``min_frames`` frames."""
    n = clip.num_frames
    if n >= min_frames:
        return clip
    k = min_frames - n
    return Clip(clip.fps, np.concatenate([clip.root_pos, np.repeat(clip.root_pos[-1:], k, 0)]),
                np.concatenate([clip.root_quat, np.repeat(clip.root_quat[-1:], k, 0)]),
                np.concatenate([clip.angles, np.repeat(clip.angles[-1:], k, 0)]),
                {**clip.meta, "padded_frames": k})


def reference_states(clip: Clip, sim: Simulation) -> np.ndarray:
    """(T, 24, 13) world body states of every frame (finite-difference velocities)."""
    out = np.empty((clip.num_frames, 24, 13), dtype=np.float32)
    for i in range(clip.num_frames):
        sim.set_from_clip(clip, i)
        out[i] = pack_state(sim.state())
    if clip.meta.get("padded_frames"):
        last = clip.num_frames - int(clip.meta["padded_frames"])
        out[last:, :, 7:] = 0.0  # the padding holds still
    return out


def clip_hash(clip: Clip) -> str:
    """sha256 (first 16 hex digits) of the clip's arrays and frame rate."""
    h = hashlib.sha256()
    h.update(np.float64(clip.fps).tobytes())
    for a in (clip.root_pos, clip.root_quat, clip.angles):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


@dataclass
class Task:
    """One clip (at 20 fps, padded) in one scene, with reference states and height maps."""

    name: str
    clip: Clip
    scene: Scene
    ref_states: np.ndarray  # (T, 24, 13) float32
    ref_hm: np.ndarray  # (T, 121) float32
    ref_angles: np.ndarray  # (T, 69) float32, PD targets of each frame
    frames: int  # frames of the unpadded clip
    #: (T, 69) float32 inverse-dynamics PD target offsets (rad) of the control window ending at
    #: each frame (:func:`window_feedforward`), the base of the ``feedforward`` action mode.
    ref_ff: np.ndarray | None = None

    def action_base(self, mode: str) -> np.ndarray:
        """(T, 69) PD targets (rad) the policy's output is added to in action ``mode``:
        nothing (zeros) for ``absolute``, the reference for ``residual``, the reference plus
        the feed-forward offsets for ``feedforward``."""
        if mode == "absolute":
            return np.zeros_like(self.ref_angles)
        if mode == "feedforward":
            if self.ref_ff is None:
                raise TrackingDataError(f"task {self.name!r} has no feed-forward offsets")
            return self.ref_angles + self.ref_ff
        return self.ref_angles

    @property
    def num_frames(self) -> int:
        return self.clip.num_frames

    @classmethod
    def build(cls, clip: Clip, scene: Scene | None = None, *, min_frames: int = 1,
              name: str = "", sim: Simulation | None = None) -> Task:
        from freemotion.physics.sim import Simulation

        scene = scene if scene is not None else Scene.flat()
        c20 = control_rate(clip)
        frames = c20.num_frames
        c20 = pad_clip(c20, min_frames)
        sim = sim or Simulation(scene)
        states = reference_states(c20, sim)
        return cls(name=name or str(clip.meta.get("name", "clip")), clip=c20, scene=scene,
                   ref_states=states, ref_hm=state_height_maps(scene, states),
                   ref_angles=c20.angles.reshape(c20.num_frames, -1).astype(np.float32),
                   frames=frames, ref_ff=window_feedforward(sim, c20, scene))

    def spec(self) -> dict:
        """Picklable description for worker processes (rebuilt with :meth:`from_spec`)."""
        c = self.clip
        return {"name": self.name, "fps": c.fps, "root_pos": c.root_pos, "root_quat": c.root_quat,
                "angles": c.angles, "meta": c.meta, "scene": self.scene.to_dict(),
                "ref_states": self.ref_states, "ref_hm": self.ref_hm,
                "ref_angles": self.ref_angles, "frames": self.frames, "ref_ff": self.ref_ff}

    @classmethod
    def from_spec(cls, d: dict) -> Task:
        clip = Clip(d["fps"], d["root_pos"], d["root_quat"], d["angles"], d["meta"])
        return cls(d["name"], clip, Scene.from_dict(d["scene"]), d["ref_states"], d["ref_hm"],
                   d["ref_angles"], d["frames"], d.get("ref_ff"))


def window_feedforward(sim: Simulation, clip: Clip, scene: Scene) -> np.ndarray:
    """(T, 69) float32 feed-forward offsets (rad) of the window ending at each frame of the
    control-rate ``clip``: the mean of the offsets at its two ends, as the sampling tracker
    takes them at the window's middle
    (:func:`freemotion.tracking.feedforward.feedforward_offsets`)."""
    from freemotion.tracking.feedforward import feedforward_offsets

    off = feedforward_offsets(sim, clip, scene).reshape(clip.num_frames, -1)
    prev = np.concatenate([off[:1], off[:-1]])
    return (0.5 * (off + prev)).astype(np.float32)


def find_clips(paths: Sequence[str | Path]) -> list[Path]:
    """Clip files (``.npz``, ``.bvh``) named or inside the named folders (sorted, recursive)."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(f for f in p.rglob("*") if f.suffix.lower() in CLIP_SUFFIXES)
            if not found:
                raise TrackingDataError(f"no clips (.npz, .bvh) in folder {p}")
            out += found
        elif p.is_file():
            if p.suffix.lower() not in CLIP_SUFFIXES:
                raise TrackingDataError(f"{p}: not a clip; allowed: {', '.join(CLIP_SUFFIXES)}")
            out.append(p)
        else:
            raise TrackingDataError(f"no such clip file or folder: {p}")
    return out
