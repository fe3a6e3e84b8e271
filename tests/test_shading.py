"""Closed-form checks of direct illumination: Lambert, Phong, Blinn-Phong, ambient, each light."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer.scene import types as T


def probe(material, lights, *, integrator="whitted", extra=(), ambient=(0, 0, 0), spp=1, point=(0, 0, 0),
          normal=(0, 0, 1), **kw):
    """Render one pixel looking straight down the normal at `point` on a plane."""
    p, n = np.array(point, float), np.array(normal, float)
    up = (0, 1, 0) if abs(n[2]) > 0.9 else (0, 0, 1)
    cam = T.OrthographicCamera(position=tuple(p + 5 * n), look_at=tuple(p), up=up, size=1e-7)
    s = T.Scene(camera=cam, ambient=ambient, lights=list(lights),
                objects=[T.Object(shape=T.Plane(point=tuple(p), normal=tuple(n)), material=material), *extra],
                render=T.RenderSettings(width=1, height=1, spp=spp, integrator=integrator, **kw))
    r = tracer.render(s)
    return r.image[0, 0].astype(float), r


C = np.array([0.5, 0.6, 0.7])
LC = np.array([1.0, 0.5, 0.25])


def test_lambert_point_light_closed_form():
    m = T.PhongMaterial(color=tuple(C), diffuse=0.8)
    light = T.PointLight(position=(1, 0, 2), color=tuple(LC), intensity=3.0)
    # E = I / r^2 = 3 / 5, cos = 2 / sqrt(5):  L = kd c E cos
    expect = 0.8 * C * LC * 3.0 / 5.0 * (2 / math.sqrt(5))
    for integ in ("raycast", "whitted"):
        got, _ = probe(m, [light], integrator=integ)
        assert np.allclose(got, expect, rtol=1e-6), integ


def test_phong_and_blinn_phong_specular_closed_form():
    light = T.PointLight(position=(1, 0, 2), color=tuple(LC), intensity=3.0)
    E = LC * 3.0 / 5.0
    l = np.array([1, 0, 2]) / math.sqrt(5)
    wo = np.array([0, 0, 1.0])
    ks = np.array([0.4, 0.3, 0.2])
    r = np.array([-1, 0, 2]) / math.sqrt(5)              # reflect(-l, n)
    phong = T.PhongMaterial(color=tuple(C), diffuse=0.0, specular=tuple(ks), shininess=10.0)
    got, _ = probe(phong, [light])
    assert np.allclose(got, ks * E * (r @ wo) ** 10, rtol=1e-6)
    h = (l + wo) / np.linalg.norm(l + wo)
    blinn = T.PhongMaterial(type="blinn_phong", color=tuple(C), diffuse=0.0, specular=tuple(ks), shininess=10.0)
    got, _ = probe(blinn, [light])
    assert np.allclose(got, ks * E * h[2] ** 10, rtol=1e-6)


def test_ambient_and_emission_are_unshadowed():
    m = T.PhongMaterial(color=tuple(C), ambient=0.3, diffuse=0.5, emission=(0.01, 0.02, 0.03))
    # the blocker sits on the way to the light, off the camera's ray (the camera looks down z)
    blocker = T.Object(shape=T.Sphere(center=(1, 0, 1), radius=0.2), material=T.PhongMaterial())
    got, _ = probe(m, [T.PointLight(position=(2, 0, 2))], ambient=(0.1, 0.2, 0.3), extra=[blocker])
    assert np.allclose(got, 0.3 * C * np.array([0.1, 0.2, 0.3]) + [0.01, 0.02, 0.03], rtol=1e-6)


def test_shadow_ray_blocks_whitted_not_raycast():
    m = T.PhongMaterial(color=tuple(C))
    light = T.PointLight(position=(0.5, 0, 3), intensity=2.0)
    blocker = T.Object(shape=T.Sphere(center=(0.25, 0, 1.5), radius=0.2), material=T.PhongMaterial())
    lit, _ = probe(m, [light], integrator="raycast", extra=[blocker])
    assert lit.min() > 0
    shadowed, _ = probe(m, [light], integrator="whitted", extra=[blocker])
    assert np.all(shadowed == 0)


def test_light_behind_the_surface_contributes_nothing():
    got, _ = probe(T.PhongMaterial(), [T.PointLight(position=(0, 0, -2))], integrator="raycast")
    assert np.all(got == 0)


def test_falloff_none_and_directional():
    m = T.PhongMaterial(color=(1, 1, 1))
    got, _ = probe(m, [T.PointLight(position=(0, 3, 4), intensity=2.0, falloff="none")])
    assert np.allclose(got, 2.0 * 4 / 5)
    got, _ = probe(m, [T.DirectionalLight(direction=(0, -1, -1), irradiance=3.0)])
    assert np.allclose(got, 3.0 / math.sqrt(2))


@pytest.mark.parametrize("angle,expect", [(0.0, 1.0), (10.0, 1.0), (15.0, 0.5), (19.9, 0.01), (25.0, 0.0)])
def test_spot_light_linear_falloff_in_angle(angle, expect):
    # cutoff 20 deg, beam 10 deg: full inside 10, linear to 0 at 20 (Mitsuba's falloff curve)
    th = math.radians(angle)
    pos = (3 * math.sin(th), 0, 3 * math.cos(th))
    spot = T.SpotLight(position=pos, look_at=(pos[0], 0, 0), cutoff_angle=20.0, beam_width=10.0, intensity=9.0)
    got, _ = probe(T.PhongMaterial(color=(1, 1, 1)), [spot])
    cos_surface = math.cos(th)
    assert np.allclose(got, 9.0 / 9.0 * cos_surface * expect, atol=1e-9)


def test_rect_area_light_matches_numerical_integral():
    # soft shadows the business card's way: the average over uniform points of the rectangle
    light = T.RectLight(corner=(-0.5, 0.5, 1.0), edge_u=(1.0, 0, 0), edge_v=(0, 1.0, 0), intensity=2.0)
    got, r = probe(T.PhongMaterial(color=(1, 1, 1)), [light], spp=4096)
    u, v = np.meshgrid((np.arange(400) + 0.5) / 400, (np.arange(400) + 0.5) / 400)
    q = np.stack([-0.5 + u, 0.5 + v, np.ones_like(u)], -1)
    d2 = (q ** 2).sum(-1)
    expect = (2.0 * q[..., 2] / np.sqrt(d2) / d2).mean()
    se = math.sqrt(r.variance_of_mean[0, 0, 0])
    assert abs(got[0] - expect) < 4 * se + 1e-6, (got[0], expect, se)


def test_sphere_light_matches_numerical_integral():
    light = T.SphereLight(center=(0, 0, 2.0), radius=0.8, intensity=1.0, falloff="none")
    got, r = probe(T.PhongMaterial(color=(1, 1, 1)), [light], spp=1024)
    # uniform disk of radius 0.8 facing the point: the light sample q = (x, y, 2)
    n = 200000
    rng = np.random.default_rng(3)
    rad, phi = 0.8 * np.sqrt(rng.random(n)), 2 * np.pi * rng.random(n)
    q = np.stack([rad * np.cos(phi), rad * np.sin(phi), np.full(n, 2.0)], -1)
    expect = (q[:, 2] / np.linalg.norm(q, axis=1)).mean()
    se = math.sqrt(r.variance_of_mean[0, 0, 0])
    assert abs(got[0] - expect) < 4 * se + 1e-3


def test_checker_texture_on_plane():
    m = T.PhongMaterial(color=T.CheckerTexture(color0=(1, 0, 0), color1=(0, 0, 1), scale=(0.5, 0.5)), ambient=1, diffuse=0)
    even, _ = probe(m, [], ambient=(1, 1, 1), point=(0.5, 0.5, 0))   # floor(.25)+floor(.25) = 0
    odd, _ = probe(m, [], ambient=(1, 1, 1), point=(2.5, 0.5, 0))    # floor(1.25) + 0 = 1
    assert np.allclose(even, (1, 0, 0)) and np.allclose(odd, (0, 0, 1))


def test_image_texture_bilinear_lookup():
    px = np.zeros((2, 2, 3), np.float32)
    px[0, 0] = (1, 0, 0)   # top-left
    px[1, 1] = (0, 1, 0)   # bottom-right
    m = T.PhongMaterial(color=T.ImageTexture(pixels=px), ambient=1, diffuse=0)
    # plane uv = (x, y): the centre of the bottom-right texel is (0.75, 0.25)
    got, _ = probe(m, [], ambient=(1, 1, 1), point=(0.75, 0.25, 0))
    assert np.allclose(got, (0, 1, 0), atol=1e-6)
    got, _ = probe(m, [], ambient=(1, 1, 1), point=(0.5, 0.5, 0))
    assert np.allclose(got, (0.25, 0.25, 0), atol=1e-6)
