"""Offscreen pictures of the humanoid: ground grid, scene objects, axis arrows, orbit camera."""

from freemotion.render.camera import (
    CameraError,
    CameraPose,
    CameraState,
    camera_pose,
    orbit,
    project,
)
from freemotion.render.renderer import Renderer, RenderError, encode_png
from freemotion.render.scene import ArrowSpec

__all__ = ["ArrowSpec", "CameraError", "CameraPose", "CameraState", "RenderError", "Renderer",
           "camera_pose", "encode_png", "orbit", "project"]
