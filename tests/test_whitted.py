"""Whitted recursion: depth and contribution cut-offs, refraction, TIR, index matching."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer.scene import types as T


def mirrors_value(depth, threshold, a=0.2, r=0.8):
    s = tracer.builtin("mirrors")
    img = tracer.render(s, width=8, height=8, spp=1, max_depth=depth, min_contribution=threshold).image
    assert np.ptp(img) < 1e-6
    return float(img[0, 0, 0])


@pytest.mark.parametrize("depth", [0, 1, 2, 5, 8, 20])
def test_facing_mirrors_depth_cutoff_is_the_truncated_series(depth):
    # each hit adds ka La = 0.2 and reflects 0.8:  L = 0.2 sum_{k=0}^{D} 0.8^k
    expect = 0.2 * sum(0.8 ** k for k in range(depth + 1))
    assert mirrors_value(depth, 0.0) == pytest.approx(expect, rel=1e-6)


@pytest.mark.parametrize("threshold", [0.9, 0.5, 0.3, 0.05, 1e-3])
def test_facing_mirrors_contribution_cutoff(threshold):
    # a branch of weight 0.8^k is traced while 0.8^k > threshold
    k_max = max(k for k in range(200) if 0.8 ** k > threshold)
    expect = 0.2 * sum(0.8 ** k for k in range(k_max + 1))
    assert mirrors_value(1000, threshold) == pytest.approx(expect, rel=1e-6)


def test_recursion_terminates_with_perfect_mirrors():
    mirror = T.PhongMaterial(color=(1, 1, 1), ambient=0.1, diffuse=0.0, reflectivity=(1, 1, 1))
    s = tracer.builtin("mirrors")
    s.materials["mirror"] = mirror
    # weight stays 1: only max_depth stops it
    v = tracer.render(s, width=4, height=4, spp=1, max_depth=1024, min_contribution=0.5).image[0, 0, 0]
    assert v == pytest.approx(0.1 * 1025, rel=1e-6)


def interface_scene(theta_deg, fresnel="none", kr=0.0):
    """Camera inside glass (below the plane z = 0) looking up at angle theta from the normal.
    Background: sky with exponent 1, so a direction d sees c (1 - d.z)."""
    th = math.radians(theta_deg)
    d = np.array([math.sin(th), 0.0, math.cos(th)])
    glass = T.PhongMaterial(color=(0, 0, 0), diffuse=0.0, transmissivity=(1, 1, 1), reflectivity=(kr, kr, kr),
                            ior=1.5, fresnel=fresnel)
    cam_pos = -2 * d
    cam = T.OrthographicCamera(position=tuple(cam_pos), look_at=(0, 0, 0), up=(0, 1, 0), size=1e-7)
    return T.Scene(camera=cam, background=T.SkyBackground(color=(1, 1, 1), exponent=1.0),
                   objects=[T.Object(shape=T.Plane(point=(0, 0, 0), normal=(0, 0, 1)), material=glass)],
                   render=T.RenderSettings(width=1, height=1, spp=1, max_depth=4, min_contribution=0.0))


@pytest.mark.parametrize("theta", [0.0, 20.0, 41.0])
def test_refraction_leaving_glass_follows_snell(theta):
    th = math.radians(theta)
    sin_t = 1.5 * math.sin(th)
    expect = 1 - math.sqrt(1 - sin_t ** 2)      # refracted ray's d.z = cos(theta_t)
    v = tracer.render(interface_scene(theta)).image[0, 0, 0]
    assert v == pytest.approx(expect, rel=1e-6)  # float32 image


@pytest.mark.parametrize("theta", [42.5, 60.0, 85.0])
def test_total_internal_reflection_sends_kt_to_reflection(theta):
    expect = 1 + math.cos(math.radians(theta))   # reflected ray's d.z = -cos(theta)
    v = tracer.render(interface_scene(theta)).image[0, 0, 0]
    assert v == pytest.approx(expect, rel=1e-6)  # float32 image


@pytest.mark.parametrize("theta", [0.0, 30.0, 40.0])
def test_exact_fresnel_splits_kt(theta):
    th = math.radians(theta)
    ct = math.sqrt(1 - (1.5 * math.sin(th)) ** 2)
    F = tracer._core.fresnel(math.cos(th), 1.5, 1.0, True)
    expect = F * (1 + math.cos(th)) + (1 - F) * (1 - ct)
    v = tracer.render(interface_scene(theta, fresnel="exact")).image[0, 0, 0]
    assert v == pytest.approx(expect, rel=1e-6)  # float32 image


def test_index_matched_sphere_is_invisible():
    floor = T.PhongMaterial(color=T.CheckerTexture(scale=(4, 4)), ambient=1.0)
    ghost = T.PhongMaterial(color=(0, 0, 0), diffuse=0.0, transmissivity=(1, 1, 1), ior=1.0, fresnel="exact")
    base = T.Scene(camera=T.PerspectiveCamera(position=(0, -3, 2), look_at=(0, 0, 0), fov=40),
                   ambient=(1, 1, 1), background=T.SkyBackground(),
                   objects=[T.Object(shape=T.Plane(), material=floor)],
                   render=T.RenderSettings(width=48, height=36, spp=4, max_depth=8, min_contribution=0.0))
    with_ghost = T.Scene(**{**base.__dict__, "objects": base.objects + [
        T.Object(shape=T.Sphere(center=(0, 0, 0.5), radius=0.5), material=ghost)]})
    a = tracer.render(base).image
    b = tracer.render(with_ghost).image
    assert np.abs(a - b).max() < 1e-6


def test_glass_scene_has_no_nan():
    r = tracer.render(tracer.builtin("glass"), width=64, height=48, spp=2)
    assert np.isfinite(r.image).all()
