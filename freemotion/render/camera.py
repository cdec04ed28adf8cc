"""The orbit camera: where it sits relative to the pelvis, how it rotates, how it projects.

Convention (MuJoCo world frame: +Z up, the humanoid starts facing +X with its left on +Y):

* ``azimuth_deg`` is the direction *from the pelvis to the camera* in the horizontal plane,
  in degrees, counter-clockwise seen from above, measured from +X (the humanoid's initial
  forward) toward +Y (its initial left). 0 = in front, 90 = on its left, 180 = behind,
  -90 = on its right. The default 45 is "in the front left of him", as the paper's prompts say.
* ``distance_m`` is the radius of the horizontal circle the camera moves on (metres).
* ``height_m`` is the camera's height above the pelvis (metres); it never changes when orbiting.

The camera always looks at the current pelvis position (it follows the humanoid).
:func:`orbit` is the paper's camera-rotation command: "rotate the camera ω degrees clockwise
from a top-down perspective". Seen from above, clockwise runs +Y → +X → -Y, so the azimuth
*decreases* by ω: from the front left (45°) a 90° clockwise turn ends at the front right (-45°).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from freemotion.body.frames import UP_MJ
from freemotion.errors import InputError

DEFAULT_AZIMUTH_DEG = 45.0
DEFAULT_DISTANCE_M = 3.2
DEFAULT_HEIGHT_M = 0.6
#: Vertical field of view (degrees), written into the model's ``<visual><global fovy>``.
DEFAULT_FOVY_DEG = 45.0


class CameraError(InputError):
    """A camera state that cannot be used (non-finite values, a non-positive distance)."""


def _wrap_deg(a: float) -> float:
    """Angle in degrees wrapped to [-180, 180)."""
    return (a + 180.0) % 360.0 - 180.0


@dataclass(frozen=True)
class CameraState:
    """Orbit camera around the pelvis; see the module docstring for the convention.

    ``azimuth_deg``: degrees counter-clockwise from above, from +X toward +Y (MuJoCo frame),
    direction pelvis → camera. ``distance_m``: horizontal radius (m, > 0). ``height_m``: camera
    height above the pelvis (m)."""

    azimuth_deg: float = DEFAULT_AZIMUTH_DEG
    distance_m: float = DEFAULT_DISTANCE_M
    height_m: float = DEFAULT_HEIGHT_M

    def __post_init__(self) -> None:
        for name in ("azimuth_deg", "distance_m", "height_m"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise CameraError(f"camera {name} must be a finite number, got {v!r}")
        if self.distance_m <= 0.0:
            raise CameraError(f"camera distance_m must be > 0 metres, got {self.distance_m}")
        object.__setattr__(self, "azimuth_deg", _wrap_deg(float(self.azimuth_deg)))

    def offset(self) -> np.ndarray:
        """Camera position minus pelvis position (3,), MuJoCo frame, metres."""
        a = math.radians(self.azimuth_deg)
        return np.array([self.distance_m * math.cos(a), self.distance_m * math.sin(a),
                         self.height_m])

    def mjv_params(self) -> tuple[float, float, float]:
        """``(azimuth, elevation, distance)`` for a free ``mjvCamera`` looking at the pelvis.

        MuJoCo's azimuth is the direction the camera *looks* (ours + 180°), its elevation is
        negative when looking down, and its distance is the 3-D distance to ``lookat``."""
        return (_wrap_deg(self.azimuth_deg + 180.0),
                -math.degrees(math.atan2(self.height_m, self.distance_m)),
                math.hypot(self.distance_m, self.height_m))


def orbit(state: CameraState, degrees_clockwise_from_above: float) -> CameraState:
    """The camera-rotation command: move the camera ``degrees_clockwise_from_above`` degrees
    clockwise (seen from above) on its horizontal circle around the pelvis. Distance and height
    above the pelvis are unchanged; negative values turn counter-clockwise."""
    if not math.isfinite(degrees_clockwise_from_above):
        raise CameraError(f"rotation must be a finite number of degrees, "
                          f"got {degrees_clockwise_from_above!r}")
    return replace(state, azimuth_deg=state.azimuth_deg - float(degrees_clockwise_from_above))


@dataclass(frozen=True)
class CameraPose:
    """A pinhole camera in the MuJoCo world frame: ``position`` (m), unit ``forward``, ``up``
    and ``right`` axes, vertical field of view ``fovy_deg``."""

    position: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    right: np.ndarray
    fovy_deg: float


def camera_pose(state: CameraState, lookat: np.ndarray,
                fovy_deg: float = DEFAULT_FOVY_DEG) -> CameraPose:
    """The pose of the orbit camera ``state`` looking at ``lookat`` (the pelvis, MuJoCo frame)."""
    lookat = np.asarray(lookat, dtype=float).reshape(3)
    pos = lookat + state.offset()
    fwd = lookat - pos
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, UP_MJ)
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return CameraPose(pos, fwd, up, right, float(fovy_deg))


def project(points: np.ndarray, cam: CameraPose, width: int,
            height: int) -> tuple[np.ndarray, np.ndarray]:
    """Project world points (N, 3) to pixel coordinates (N, 2) ``(u, v)`` with the origin at the
    image's top-left corner (u right, v down, pixel centres at +0.5), and return their depth
    along ``forward`` (N,) in metres; points with depth <= 0 are behind the camera."""
    d = np.atleast_2d(np.asarray(points, dtype=float)) - cam.position
    depth = d @ cam.forward
    x, y = d @ cam.right, d @ cam.up
    f = (height / 2.0) / math.tan(math.radians(cam.fovy_deg) / 2.0)  # focal length, pixels
    with np.errstate(divide="ignore", invalid="ignore"):
        u = width / 2.0 + f * x / depth
        v = height / 2.0 - f * y / depth
    return np.stack([u, v], axis=-1), depth
