"""Image environment maps: both layouts' lookups, importance sampling (chi-square against
its own pdf), and what the path tracer makes of it."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.scene import types as T
from validation.chi2 import chi2_directions, light_probe


def env_image(w=64, h=32, seed=0):
    """A sky with a bright sun and a blue band: strongly non-uniform, but smooth over a few
    texels, so that the chi-square test's midpoint integration of the (piecewise-constant)
    pdf over its own cells stays accurate."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w]
    sun = 60.0 * np.exp(-((x - w / 3) ** 2 + (y - h / 4) ** 2) / (2 * 2.5 ** 2))
    band = np.exp(-((y - (h / 2 + 4)) ** 2) / (2 * 2.0 ** 2))
    img = 0.05 + 0.05 * rng.random((h, w, 3)) + sun[..., None] * (1.0, 0.8, 0.6) + band[..., None] * (0.0, 0.3, 1.0)
    return img.astype(np.float32)


def rot(axis, deg):
    a = np.radians(deg)
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    R = np.eye(4)
    R[:3, :3] = np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K
    return tuple(R.ravel())


def scene_with(bg):
    return T.Scene(objects=[T.Object(shape=T.Sphere(radius=0.1), material=T.DiffuseMaterial())], background=bg)


CASES = {"blender": dict(layout="blender", rotation=30.0), "mitsuba": dict(layout="mitsuba"),
         "mitsuba rotated": dict(layout="mitsuba", to_world=rot((1, 2, 0.5), 70))}


def env_samples(compiled, n, seed):
    """n directions drawn by the scene's environment importance sampling, and their pdfs."""
    u = np.random.default_rng(seed).random((n, 2))
    wi, pdf = np.empty((n, 3)), np.empty(n)
    _core.envmap_probe(compiled.handle, u, wi, pdf, np.zeros((0, 3)), np.empty(0))
    return wi, pdf


def env_pdf(compiled):
    """The environment sampling's pdf as a function of directions."""
    def pdf_at(dirs):
        out = np.empty(len(dirs))
        _core.envmap_probe(compiled.handle, np.zeros((0, 2)), np.empty((0, 3)), np.empty(0),
                           np.ascontiguousarray(dirs), out)
        return out
    return pdf_at


@pytest.mark.parametrize("case", list(CASES))
def test_importance_sampling_matches_its_pdf(case):
    c = tracer.compile_scene(scene_with(T.EnvmapBackground(pixels=env_image(), **CASES[case])))
    n = 1_000_000
    wi, pdf = env_samples(c, n, 5)
    pdf_at = env_pdf(c)
    assert np.allclose(pdf_at(wi[:2000]), pdf[:2000], rtol=1e-6)    # the sampler's pdf is the pdf function's
    p, frac = chi2_directions(wi[pdf > 0], pdf_at, n)
    assert frac > 0.999 and p > 0.01 / len(CASES), p


@pytest.mark.parametrize("layout", ["blender", "mitsuba"])
def test_the_sampling_follows_a_sun_within_its_texels(layout):
    """A sun 1.5 texels wide on a dim sky (the validation's envmap-spheres map): L / pdf of the
    environment's light samples is nearly constant, as for Mitsuba's piecewise-bilinear warp,
    because the table splits each texel into sub-cells weighed by the map as it is looked up
    (background.c).  A table constant over each texel (the earlier one) gives a relative variance
    of 0.05 (blender layout) and 0.07 (mitsuba); this one 0.003."""
    h, w = 64, 128
    y, x = np.mgrid[0:h, 0:w]
    img = 0.3 + 400.0 * np.exp(-((x - 40) ** 2 + (y - 14) ** 2) / (2 * 1.5 ** 2))
    img = np.repeat(img[..., None], 3, axis=2).astype(np.float32)
    s = T.Scene(objects=[T.Object(shape=T.Sphere(center=(0, 0, -10), radius=0.01), material=T.DiffuseMaterial())],
                background=T.EnvmapBackground(pixels=img, layout=layout), render=T.RenderSettings(integrator="path"))
    wi, pdf, L, _ = light_probe(tracer.compile_scene(s), (0, 0, 0), 100000, seed=2)
    g = L.mean(axis=1) / pdf
    # its mean is the map's integral over the sphere (within the samples' error)
    area = np.sin(np.pi * (np.arange(h) + 0.5) / h)[:, None] * (2 * np.pi / w) * (np.pi / h)
    assert g.mean() == pytest.approx((img[..., 0] * area).sum(), rel=0.01)
    assert g.var() / g.mean() ** 2 < 0.01


def test_the_chi2_test_rejects_a_sampler_of_another_map():
    a = tracer.compile_scene(scene_with(T.EnvmapBackground(pixels=env_image(seed=0), layout="mitsuba")))
    b = tracer.compile_scene(scene_with(T.EnvmapBackground(pixels=env_image(seed=0), layout="mitsuba", rotation=8.0)))
    n = 300_000
    wi, pdf = env_samples(a, n, 6)
    with pytest.raises(AssertionError):    # b's pdf is zero nowhere a's is not, so it fails on the statistic
        p, _ = chi2_directions(wi[pdf > 0], env_pdf(b), n)
        assert p > 0.01, p


def test_blender_layout_lookup_is_unchanged():
    """The blender layout's convention: +X is the image centre column, +Z the top row."""
    img = np.zeros((8, 16, 3), np.float32)
    img[:, 8] = (1, 0, 0)     # u = 0.53 column: direction -atan2(y, x) = 2 pi (0.5 - 0.53) ~ +x
    img[0] = (0, 0, 1)        # top row: the zenith
    s = T.Scene(objects=[], background=T.EnvmapBackground(pixels=img), lights=[],
                camera=T.PerspectiveCamera(position=(0, 0, 0), look_at=(1, 0, 0), up=(0, 0, 1), fov=1))
    r = tracer.render(s, width=3, height=3, spp=1, integrator="raycast")
    assert r.image[1, 1, 0] > 0.4 and r.image[1, 1, 2] == 0
    s.camera = T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 0, 1), up=(0, 1, 0), fov=1)
    assert tracer.render(s, width=3, height=3, spp=1, integrator="raycast").image[1, 1, 2] > 0.9


def test_path_renders_under_an_image_map_agree_across_seeds():
    """Consistency: two independent renders agree within their estimated noise.  Bias is
    checked against Mitsuba: validation/run.py's envmap scene and Mitsuba's own
    infinite_mirrors test render this map type."""
    s = T.Scene(objects=[T.Object(shape=T.Sphere(radius=1.0), material=T.DiffuseMaterial(reflectance=(0.7, 0.7, 0.7)))],
                background=T.EnvmapBackground(pixels=env_image(), layout="mitsuba"),
                camera=T.PerspectiveCamera(position=(0, -4, 0), look_at=(0, 0, 0), up=(0, 0, 1), fov=35))
    s.render.integrator, s.render.sampler, s.render.max_depth = "path", "independent", 2
    a = tracer.render(s, width=12, height=12, spp=1024, seed=1)
    b = tracer.render(s, width=12, height=12, spp=256, seed=2)
    z = (b.image - a.image) / np.sqrt(b.variance_of_mean + a.variance_of_mean + 1e-12)
    assert np.mean(np.abs(z) < 4) > 0.99
