"""`Clip`: a motion of the humanoid, T frames at a fixed frame rate, and its ``.npz`` form.

A clip stores exactly what a :class:`~freemotion.body.pose.Pose` stores, per frame: the root
position (metres) and orientation (w, x, y, z) in the MuJoCo world frame and the (23, 3) hinge
angles (radians, each row in its joint's ``hinge_order``). Joint positions are derived by MuJoCo
forward kinematics and cached.

File format ``freemotion.clip/1`` (``numpy.savez``):

=================  ===============  ==========================================================
key                shape / dtype    meaning
=================  ===============  ==========================================================
``format``         str              ``"freemotion.clip/1"``
``fps``            float            frames per second
``root_pos``       (T, 3) float64   pelvis position, MuJoCo world frame (Z up), metres
``root_quat``      (T, 4) float64   pelvis orientation, unit quaternion w, x, y, z
``angles``         (T, 23, 3) f64   hinge angles (rad) of joints 1..23 in SMPL order
``joint_names``    (24,) str        the skeleton's joint names (checked on load)
``joint_pos``      (T, 24, 3) f64   joint positions, MuJoCo world frame (derived; for readers
                                    without FreeMotion)
``meta``           str              JSON object: source, instruction, notes
=================  ===============  ==========================================================
"""

from __future__ import annotations

import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from freemotion.atomic import atomic_path
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.errors import InputError

if TYPE_CHECKING:
    from freemotion.body.kinematics import KinematicModel

CLIP_FORMAT = "freemotion.clip/1"


class ClipError(InputError):
    """A clip that cannot be built or read."""


@dataclass
class Clip:
    fps: float
    root_pos: np.ndarray
    root_quat: np.ndarray
    angles: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.root_pos = np.asarray(self.root_pos, dtype=float)
        self.root_quat = np.asarray(self.root_quat, dtype=float)
        self.angles = np.asarray(self.angles, dtype=float)
        t = len(self.root_pos)
        n = len(SKELETON.joints) - 1
        if (self.root_pos.shape != (t, 3) or self.root_quat.shape != (t, 4)
                or self.angles.shape != (t, n, 3)):
            raise ClipError(
                f"clip arrays disagree: root_pos {self.root_pos.shape}, root_quat "
                f"{self.root_quat.shape}, angles {self.angles.shape}; "
                f"expected (T,3), (T,4), (T,{n},3)")
        if t == 0:
            raise ClipError("a clip needs at least one frame")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise ClipError(f"fps must be a positive number, got {self.fps!r}")
        for name in ("root_pos", "root_quat", "angles"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ClipError(f"clip {name} contains NaN or infinite values")
        norms = np.linalg.norm(self.root_quat, axis=1, keepdims=True)
        if np.any(norms < 1e-9):
            raise ClipError("clip root_quat has a zero-length quaternion")
        self.root_quat = self.root_quat / norms
        self._joint_pos: np.ndarray | None = None

    # --- frames -------------------------------------------------------------------------
    @property
    def num_frames(self) -> int:
        return len(self.root_pos)

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return (self.num_frames - 1) / self.fps

    def pose(self, i: int) -> Pose:
        return Pose(self.root_pos[i].copy(), self.root_quat[i].copy(), self.angles[i].copy())

    def poses(self) -> list[Pose]:
        return [self.pose(i) for i in range(self.num_frames)]

    @classmethod
    def from_poses(cls, poses: list[Pose], fps: float, meta: dict | None = None) -> Clip:
        if not poses:
            raise ClipError("a clip needs at least one pose")
        return cls(fps, np.stack([p.root_pos for p in poses]),
                   np.stack([p.root_quat for p in poses]),
                   np.stack([p.angles for p in poses]), dict(meta or {}))

    def slice(self, start: int, stop: int | None = None) -> Clip:
        s = slice(start, stop)
        return Clip(self.fps, self.root_pos[s], self.root_quat[s], self.angles[s], dict(self.meta))

    def joint_positions(self) -> np.ndarray:
        """(T, 24, 3) joint positions, MuJoCo world frame (metres); computed once by MuJoCo FK."""
        if self._joint_pos is None:
            km = shared_kinematics()
            self._joint_pos = np.stack([km.joint_positions(self.pose(i))
                                        for i in range(self.num_frames)])
        return self._joint_pos

    # --- files --------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            np.savez(f, format=np.array(CLIP_FORMAT), fps=np.array(float(self.fps)),
                     root_pos=self.root_pos, root_quat=self.root_quat, angles=self.angles,
                     joint_names=np.array(SKELETON.names), joint_pos=self.joint_positions(),
                     meta=np.array(json.dumps(self.meta)))
        return path

    @classmethod
    def load(cls, path: str | Path) -> Clip:
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                fmt = str(z["format"]) if "format" in z else None
                if fmt != CLIP_FORMAT:
                    raise ClipError(f"{path}: not a FreeMotion clip (format {fmt!r}, expected "
                                    f"{CLIP_FORMAT!r})")
                names = tuple(str(n) for n in z["joint_names"])
                if names != SKELETON.names:
                    raise ClipError(f"{path}: joint names differ from this skeleton")
                meta = json.loads(str(z["meta"])) if "meta" in z else {}
                return cls(float(z["fps"]), z["root_pos"], z["root_quat"], z["angles"], meta)
        except ClipError:
            raise
        # A damaged file fails in the zip, zlib or npy layer: each is one message here.
        except (OSError, ValueError, KeyError, EOFError, RuntimeError, NotImplementedError,
                zipfile.BadZipFile, zlib.error) as e:  # zipfile: RuntimeError for 'encrypted'
            raise ClipError(f"{path}: cannot read clip: {e}") from None


_KM: KinematicModel | None = None  # built on first use: it loads MuJoCo


def shared_kinematics() -> KinematicModel:
    """The process's one :class:`~freemotion.body.kinematics.KinematicModel` (built on first
    use; forward kinematics of clips and their metrics share it)."""
    global _KM
    if _KM is None:
        from freemotion.body.kinematics import KinematicModel

        _KM = KinematicModel()
    return _KM
