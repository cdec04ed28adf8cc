"""The orbit camera's convention, pure math (no rendering)."""

import math

import numpy as np
import pytest

from freemotion.render.camera import CameraError, CameraState, camera_pose, orbit, project


def test_default_is_front_left():
    off = CameraState().offset()
    assert off[0] > 0 and off[1] > 0  # +X forward, +Y the humanoid's left
    assert off[2] == pytest.approx(0.6)


def test_clockwise_from_above_goes_left_to_front_to_right():
    s = CameraState()  # front left, 45 deg
    right = orbit(s, 90.0)  # clockwise seen from above: +Y -> +X -> -Y
    assert right.azimuth_deg == pytest.approx(-45.0)
    off = right.offset()
    assert off[0] > 0 and off[1] < 0  # front right
    front = orbit(s, 45.0).offset()
    assert front[0] == pytest.approx(3.2) and front[1] == pytest.approx(0.0, abs=1e-12)
    # the turn is clockwise seen from above: the z-component of old x new (offsets) is negative
    a, b = s.offset(), right.offset()
    assert a[0] * b[1] - a[1] * b[0] < 0


def test_orbit_keeps_circle_and_height():
    s = CameraState(azimuth_deg=10.0, distance_m=2.5, height_m=-0.3)
    for w in (17.0, -123.0, 400.0):
        t = orbit(s, w)
        assert np.hypot(*t.offset()[:2]) == pytest.approx(2.5)
        assert t.height_m == s.height_m and t.distance_m == s.distance_m
    assert orbit(orbit(s, 250.0), 110.0).azimuth_deg == pytest.approx(s.azimuth_deg)
    assert orbit(s, 360.0) == s


def test_bad_camera_values():
    with pytest.raises(CameraError, match="distance_m"):
        CameraState(distance_m=0.0)
    with pytest.raises(CameraError, match="finite"):
        CameraState(azimuth_deg=math.nan)
    with pytest.raises(CameraError, match="finite"):
        orbit(CameraState(), math.inf)


def test_camera_looks_at_lookat_and_projects_it_to_the_centre():
    look = np.array([1.0, -2.0, 0.9])
    cam = camera_pose(CameraState(), look)
    assert np.allclose(cam.position, look + CameraState().offset())
    uv, depth = project(look, cam, 640, 480)
    assert np.allclose(uv[0], [320.0, 240.0]) and depth[0] > 0
    # the humanoid's left (+Y) is on the picture's right when seen from the front
    cam = camera_pose(CameraState(azimuth_deg=0.0), np.zeros(3))
    uv, _ = project(np.array([[0, 0.5, 0.0], [0, -0.5, 0.0], [0, 0, 1.0]]), cam, 100, 100)
    assert uv[0, 0] > 50 > uv[1, 0]
    assert uv[2, 1] < 50  # up is up
