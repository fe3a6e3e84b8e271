"""Eye rays against the lecture's formulas (perspective, orthographic, thin lens) and Cycles' panoramic
projections' definitions."""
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


def _pano(projection, **kw):
    return T.PanoramicCamera(position=(1, 2, 3), look_at=(1, 5, 3), up=(0, 0, 1), projection=projection, **kw)


def _in_frame(cam, d):
    """d's components along (forward w, right u, up v)."""
    u, v, w = basis(cam)
    return np.array([np.dot(d, w), np.dot(d, u), np.dot(d, v)])


def test_equirectangular_rays_follow_longitude_and_latitude():
    """s = (x + 1) / 2 spans the longitude range left to right, t = (y + 1) / 2 the latitude range
    bottom to top: d = cos lat (cos lon w + sin lon u) + sin lat v."""
    cam = _pano("equirectangular", longitude=(-60.0, 120.0), latitude=(-30.0, 75.0), near_clip=0.25)
    row = pack_camera(cam, 200, 100)
    for x, y in [(0, 0), (-1, -1), (1, 1), (0.4, -0.3), (-0.8, 0.9)]:
        o, d, tmin = _core.camera_ray(row, x, y, 0.5, 0.5)
        lon = math.radians(-60 + (x + 1) / 2 * 180)
        lat = math.radians(-30 + (y + 1) / 2 * 105)
        want = [math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)]
        assert np.allclose(_in_frame(cam, d), want, atol=1e-12)
        assert np.allclose(o, cam.position) and tmin == 0.25      # clipped along the ray


@pytest.mark.parametrize("fov", [90.0, 180.0, 270.0])
def test_equidistant_fisheye_angle_grows_linearly_and_stops_at_its_ellipse(fov):
    cam = _pano("fisheye_equidistant", fisheye_fov=fov)
    row = pack_camera(cam, 160, 90)
    for x, y in [(0.0, 0.0), (0.5, 0.0), (0.0, -0.7), (0.6, 0.6), (-0.3, 0.2)]:
        _, d, _ = _core.camera_ray(row, x, y, 0.5, 0.5)
        f = _in_frame(cam, d)
        r = math.hypot(x, y)
        assert math.degrees(math.acos(np.clip(f[0], -1, 1))) == pytest.approx(r * fov / 2, abs=1e-9)
        if r > 0:   # the ray leans toward the image point's own direction
            assert np.allclose(f[1:] / np.linalg.norm(f[1:]), [x / r, y / r], atol=1e-9)
    _, d, _ = _core.camera_ray(row, 0.8, 0.8, 0.5, 0.5)       # outside the image circle: no ray
    assert d == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("fit, w, h", [("larger", 160, 90), ("y", 160, 90), ("x", 90, 160)])
def test_equisolid_fisheye_maps_sensor_radius_to_angle(fit, w, h):
    """r = 2 f sin(theta / 2) on the sensor (mm), sensor_size along the fitted axis; past fisheye_fov no ray."""
    cam = _pano("fisheye_equisolid", fisheye_lens=8.0, fisheye_fov=200.0, sensor_size=30.0, fov_axis=fit)
    row = pack_camera(cam, w, h)
    sw, sh = T.half_extents(fit, w, h, 30.0)
    for x, y in [(0.1, 0.0), (0.0, 0.3), (-0.4, -0.2), (0.3, 0.5)]:
        a, b = x / 2 * sw, y / 2 * sh
        r = math.hypot(a, b)
        _, d, _ = _core.camera_ray(row, x, y, 0.5, 0.5)
        if r > 2 * 8.0 * math.sin(math.radians(200) / 4):
            assert d == (0.0, 0.0, 0.0)
            continue
        theta = 2 * math.asin(r / 16.0)
        assert math.acos(np.clip(_in_frame(cam, d)[0], -1, 1)) == pytest.approx(theta, abs=1e-9)
    _, d, _ = _core.camera_ray(row, 1.0, 1.0, 0.5, 0.5)
    assert d == (0.0, 0.0, 0.0)


def test_lens_polynomial_fisheye_angle_is_the_polynomial_of_the_sensor_radius():
    k = (0.001, -0.03, 0.0002, -1e-5, 2e-7)
    cam = _pano("fisheye_lens_polynomial", polynomial=k, fisheye_fov=120.0, sensor_size=36.0, fov_axis="x")
    row = pack_camera(cam, 100, 100)
    for x, y in [(0.2, 0.1), (-0.5, 0.3), (0.0, -0.6)]:
        r = math.hypot(x * 18, y * 18)
        theta = -(k[0] + k[1] * r + k[2] * r ** 2 + k[3] * r ** 3 + k[4] * r ** 4)
        _, d, _ = _core.camera_ray(row, x, y, 0.5, 0.5)
        if abs(theta) > math.radians(60):
            assert d == (0.0, 0.0, 0.0)
        else:
            assert math.acos(np.clip(_in_frame(cam, d)[0], -1, 1)) == pytest.approx(abs(theta), abs=1e-9)


def test_mirror_ball_sees_forward_at_its_centre_and_behind_at_its_rim():
    cam = _pano("mirrorball")
    row = pack_camera(cam, 64, 64)
    _, d, _ = _core.camera_ray(row, 0.0, 0.0, 0.5, 0.5)
    assert np.allclose(_in_frame(cam, d), [1, 0, 0], atol=1e-12)
    _, d, _ = _core.camera_ray(row, 0.0, 0.999999, 0.5, 0.5)
    assert _in_frame(cam, d)[0] < -0.999
    # a mirror's law: the ball's normal at radius rho in the disk leans asin(rho) from the axis, so
    # the reflected ray leans twice that from forward, toward the point's own direction in the image
    for a, b in [(0.3, -0.4), (-0.6, 0.1), (0.05, 0.9)]:
        _, d, _ = _core.camera_ray(row, a, b, 0.5, 0.5)
        rho = math.hypot(a, b)
        th = 2 * math.asin(rho)
        assert np.allclose(_in_frame(cam, d), [math.cos(th), math.sin(th) * a / rho, math.sin(th) * b / rho], atol=1e-12)
    _, d, _ = _core.camera_ray(row, 0.8, 0.7, 0.5, 0.5)
    assert d == (0.0, 0.0, 0.0)


def test_cube_map_face_and_central_cylinder():
    cam = _pano("equiangular_cubemap_face")
    row = pack_camera(cam, 64, 64)
    _, d, _ = _core.camera_ray(row, 1.0, 0.0, 0.5, 0.5)          # the face's edge is 45 degrees off the axis
    assert np.allclose(_in_frame(cam, d), [math.sqrt(0.5), math.sqrt(0.5), 0], atol=1e-12)
    _, d, _ = _core.camera_ray(row, 0.5, -0.5, 0.5, 0.5)         # equal angles: tan(22.5 deg) each way
    t = math.tan(math.radians(22.5))
    assert np.allclose(_in_frame(cam, d), np.array([1, t, -t]) / math.sqrt(1 + 2 * t * t), atol=1e-12)
    cam = _pano("central_cylindrical", cylinder_angle=(-90.0, 30.0), cylinder_height=(-1.0, 3.0), cylinder_radius=2.0)
    row = pack_camera(cam, 120, 60)
    for x, y in [(0, 0), (-1, 1), (0.5, -0.25)]:
        a = math.radians(-90 + (x + 1) / 2 * 120)
        h = (-1 + (y + 1) / 2 * 4) / 2.0
        want = np.array([math.cos(a), math.sin(a), h])
        _, d, _ = _core.camera_ray(row, x, y, 0.5, 0.5)
        assert np.allclose(_in_frame(cam, d), want / np.linalg.norm(want), atol=1e-12)


def test_a_panorama_outside_its_image_renders_black_and_transparent():
    """Pixels outside a fisheye's circle have no ray: black, alpha 0 (Cycles leaves them empty),
    even in front of a bright background; inside, the background."""
    import tracer
    s = T.Scene(camera=_pano("fisheye_equidistant"), background=T.ConstantBackground(color=(0.5, 0.5, 0.5)),
                render=T.RenderSettings(width=32, height=16, spp=4, integrator="path"))
    r = tracer.render(s, aovs=["alpha"])
    assert np.allclose(r.image[0, 0], 0.0) and r.aovs["alpha"][0, 0] == 0.0
    assert np.allclose(r.image[8, 16], 0.5)


def test_the_near_clip_applies_once_before_a_surface_hidden_from_the_camera():
    """A camera ray passing through a surface hidden from the camera goes on from it without the
    near clip again: with the clip at 0.5 m, a hidden plane at 1 m and a red wall 0.2 m behind it,
    the camera sees the wall (it saw the background when the clip was re-applied past the hidden
    plane), and a wall nearer than the clip is not seen."""
    import tracer
    red = T.DiffuseMaterial(reflectance=(0.9, 0.1, 0.1))
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 1, 0), fov=30, near_clip=0.5),
                objects=[T.Object(shape=T.Plane(point=(0, 1.0, 0), normal=(0, -1, 0)), camera_visible=False, material=red),
                         T.Object(shape=T.Plane(point=(0, 1.2, 0), normal=(0, -1, 0)), material=red)],
                background=T.ConstantBackground(color=(0, 0, 1)), lights=[T.PointLight(position=(0, 0, 0), intensity=1.0)],
                render=T.RenderSettings(width=8, height=8, spp=1, integrator="raycast"))
    r = tracer.render(s, aovs=["depth"])
    assert np.all(r.image[..., 0] > r.image[..., 2]), r.image[4, 4]
    assert np.allclose(r.aovs["depth"][4, 4], 1.2, rtol=0.02)
    s.objects[1].shape.point = (0, 0.3, 0)                       # nearer than the clip: not seen
    r = tracer.render(s)
    assert np.allclose(r.image[..., :3], (0, 0, 1))


@pytest.mark.parametrize("kind", ["perspective", "orthographic", "panoramic"])
def test_the_far_clip_ends_eye_rays_at_its_plane(kind):
    """far_clip (Blender's Clip End, Mitsuba's far_clip, both honoured by their renderers; it was
    ignored): a wall 3 m ahead is seen with the clip at 3.5 m and not behind a clip at 2.5 m (the
    background instead).  A perspective view's clip is a plane, as Cycles' and Mitsuba's are: with it at
    3.1 m the image's corner still sees the wall, 3.37 m away along its ray."""
    import tracer
    common = dict(position=(0, 0, 0), look_at=(0, 1, 0), up=(0, 0, 1))
    make = {"perspective": lambda fc: T.PerspectiveCamera(fov=40, far_clip=fc, **common),
            "orthographic": lambda fc: T.OrthographicCamera(size=1.0, far_clip=fc, **common),
            "panoramic": lambda fc: T.PanoramicCamera(projection="fisheye_equidistant", fisheye_fov=30.0,
                                                      far_clip=fc, **common)}[kind]
    wall = T.Object(shape=T.Plane(point=(0, 3.0, 0), normal=(0, -1, 0)),
                    material=T.DiffuseMaterial(reflectance=(0.8, 0.1, 0.1)))
    scene = lambda fc: T.Scene(camera=make(fc), objects=[wall], background=T.ConstantBackground(color=(0, 0, 1)),
                               lights=[T.PointLight(position=(0, 0, 0), intensity=5.0)],
                               render=T.RenderSettings(width=9, height=9, spp=1, integrator="raycast"))
    red = lambda px: px[0] > px[2]
    assert red(tracer.render(scene(3.5)).image[4, 4])
    assert np.allclose(tracer.render(scene(2.5)).image[4, 4], (0, 0, 1))
    if kind == "perspective":
        img = tracer.render(scene(3.1)).image
        assert red(img[4, 4]) and red(img[0, 0])
