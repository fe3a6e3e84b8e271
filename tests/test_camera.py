"""Eye rays against the lecture's formulas (perspective, orthographic, thin lens)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tracer import _core
from tracer.scene import types as T
from tracer.scene.pack import pack_camera


def basis(cam):
    return T.camera_basis(cam.position, cam.look_at, cam.up)


@pytest.mark.parametrize("axis,w,h", [("x", 640, 480), ("y", 640, 480), ("larger", 300, 600), ("smaller", 300, 600)])
def test_perspective_eye_ray_is_the_lectures(axis, w, h):
    cam = T.PerspectiveCamera(position=(1, -4, 2), look_at=(0.5, 0, 0.7), up=(0, 0, 1), fov=50.0, fov_axis=axis)
    row = pack_camera(cam, w, h)
    u, v, wv = basis(cam)
    t = math.tan(math.radians(50) / 2)
    spans_x = {"x": True, "y": False, "larger": w >= h, "smaller": w <= h}[axis]
    sx, sy = (t, t * h / w) if spans_x else (t * w / h, t)
    for x, y in [(0, 0), (1, 1), (-1, 0.5), (0.3, -0.7)]:
        o, d, tmin = _core.camera_ray(row, x, y, 0.5, 0.5)
        r = x * sx * u + y * sy * v + wv       # r = (x u, aspect y v, D w), normalised
        assert np.allclose(o, cam.position)
        assert np.allclose(d, r / np.linalg.norm(r), atol=1e-14)
        assert tmin == 0.0


def test_fov_spans_the_named_axis():
    cam = T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 1, 0), fov=90.0, fov_axis="x")
    _, d, _ = _core.camera_ray(pack_camera(cam, 200, 100), 1.0, 0.0, 0.5, 0.5)
    assert math.degrees(math.acos(d[1])) == pytest.approx(45.0)   # half of 90
    _, d, _ = _core.camera_ray(pack_camera(cam, 200, 100), 0.0, 1.0, 0.5, 0.5)
    assert math.tan(math.acos(d[1])) == pytest.approx(0.5)       # aspect 1/2 of tan 45


def test_orthographic_ray_is_the_lectures():
    cam = T.OrthographicCamera(position=(0, -3, 1), look_at=(0, 0, 1), size=2.0)
    row = pack_camera(cam, 400, 200)
    u, v, w = basis(cam)
    for x, y in [(0, 0), (1, -1), (-0.25, 0.5)]:
        o, d, _ = _core.camera_ray(row, x, y, 0.5, 0.5)
        assert np.allclose(o, np.array(cam.position) + x * 2.0 * u + y * 1.0 * v)  # o = e + x size u + y size v
        assert np.allclose(d, w)


def test_thin_lens_rays_meet_on_the_focus_plane():
    cam = T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 1, 0), fov=40, aperture_radius=0.1, focus_distance=3.0)
    row = pack_camera(cam, 100, 100)
    _, d0, _ = _core.camera_ray(pack_camera(T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 1, 0), fov=40), 100, 100),
                                0.3, -0.2, 0.5, 0.5)
    target = np.array(d0) * 3.0 / d0[1]       # the pinhole ray's point on the plane y = 3
    origins = []
    for lu, lv in [(0.1, 0.9), (0.5, 0.5), (0.99, 0.01), (0.7, 0.2)]:
        o, d, _ = _core.camera_ray(row, 0.3, -0.2, lu, lv)
        o, d = np.array(o), np.array(d)
        p = o + d * (3.0 - o[1]) / d[1]
        assert np.allclose(p, target, atol=1e-12)
        assert np.hypot(o[0], o[2]) <= 0.1 + 1e-12 and o[1] == pytest.approx(0)
        origins.append(o)
    assert np.ptp(np.array(origins), axis=0).max() > 0.05


def test_square_aperture_covers_the_square():
    cam = T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 1, 0), aperture_radius=0.1, aperture_shape="square")
    o, _, _ = _core.camera_ray(pack_camera(cam, 10, 10), 0, 0, 0.0, 1.0)
    assert np.allclose(o, (-0.1, 0, 0.1))   # the corner: u = right, v = up


def test_degenerate_look_at_is_rejected():
    with pytest.raises(ValueError, match="parallel"):
        T.camera_basis((0, 0, 0), (0, 0, 5), (0, 0, 1))
