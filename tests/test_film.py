"""The film (tracer/csrc/film.h): pixel filters against Mitsuba's, filter importance sampling,
splatting against the filter's analytic image, splats merged across tiles, threads, regions
and sample ranges, and the variance estimate's calibration."""
import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.render import pixel_filter
from tracer.scene import types as T

# every filter with non-default parameters where it has any
FILTERS = {
    "box": {},
    "tent": {"filter_radius": 1.25},
    "gaussian": {"filter_stddev": 0.4},
    "mitchell": {"filter_b": 0.25, "filter_c": 0.55},
    "catmullrom": {},
    "lanczos": {"filter_lobes": 2},
    "blackman_harris": {"filter_radius": 1.5},
}


def settings(name, **kw):
    return T.RenderSettings(pixel_filter=name, **FILTERS[name], **kw)


def f_of(name):
    spec, radius, _ = pixel_filter(settings(name))

    def f(x):
        x = np.ascontiguousarray(x, np.float64)
        out = np.empty_like(x)
        _core.filter_probe(spec, x, out)
        return out
    return f, radius


def mitsuba_filter(name):
    """Mitsuba's rfilter plugin in the validation's variant (convert.variant: the tests' other
    Mitsuba renders rely on it staying the one set) and f evaluated by it over an array."""
    mi = pytest.importorskip("mitsuba")
    from validation.mitsuba.convert import rfilter_dict, variant
    variant()
    f = mi.load_dict(rfilter_dict(settings(name)))
    return f, lambda xs: np.array(f.eval(mi.Float(np.asarray(xs, np.float32))), np.float64)


@pytest.mark.parametrize("name", [n for n in FILTERS if n != "blackman_harris"])
def test_filter_weights_are_mitsubas(name):
    """Our f(x) against Mitsuba 3's own rfilter plugin, evaluated through its Python API (float32:
    4e-6 of the peak).  The Gaussian: Mitsuba's CPU variants evaluate a Remez polynomial
    fit of exp (up to 4.1e-4 of the peak off), its CUDA variants exp(-x^2 / 2 s^2) minus its value
    at the radius, which is ours to rounding; so against the CPU plugin within 5e-4, and against
    the formula exactly."""
    mf, mitsuba_eval = mitsuba_filter(name)
    f, radius = f_of(name)
    assert radius == pytest.approx(mf.radius(), rel=1e-6)
    xs = np.linspace(-radius - 0.25, radius + 0.25, 2001).astype(np.float32).astype(np.float64)
    ours = f(xs)
    theirs = mitsuba_eval(xs)
    peak = np.abs(theirs).max()
    inside = np.abs(xs) < radius - 1e-4         # the box: Mitsuba's is 1 on [-0.5, 0.5), ours on (-0.5, 0.5)
    tol = 5e-4 if name == "gaussian" else 4e-6      # float32: a few ulps of the terms (up to 8)
    assert np.abs(ours - theirs)[inside].max() <= tol * peak, name
    if name == "gaussian":
        sd = FILTERS[name]["filter_stddev"]
        exact = np.maximum(0.0, np.exp(-xs ** 2 / (2 * sd * sd)) - math.exp(-8.0)) * (np.abs(xs) < radius)
        assert np.abs(ours - exact).max() < 1e-12
    assert np.all(ours[np.abs(xs) >= radius] == 0.0)


def test_blackman_harris_is_cycles_window():
    """Cycles' filter_func_blackman_harris(v, 2 w) over [-w, w] (Blender's width w = 1.5)."""
    f, radius = f_of("blackman_harris")
    assert radius == 1.5
    x = np.linspace(-1.49, 1.49, 301)
    t = 2 * np.pi * (x / 3.0 + 0.5)
    want = 0.35875 - 0.48829 * np.cos(t) + 0.14128 * np.cos(2 * t) - 0.01168 * np.cos(3 * t)
    assert np.allclose(f(x), want, atol=1e-12)
    assert f(np.array([0.0]))[0] == pytest.approx(1.0, abs=1e-4)


@pytest.mark.parametrize("name", [n for n in FILTERS if n != "box"])
def test_filter_importance_sampling_is_consistent(name):
    """Offsets drawn from the table over [lo, hi], weighted by f / p: the weighted mean of a test
    function is its f-weighted mean over [lo, hi] (what a pixel at the image's edge needs)."""
    spec, radius, _ = pixel_filter(settings(name, film="importance"))
    f, _ = f_of(name)
    n = 400_000
    u = (np.arange(n) + 0.5) / n
    for lo, hi in ((-radius, radius), (-0.5, radius), (-radius, -0.2 * radius)):
        x, w = np.empty(n), np.empty(n)
        _core.filter_probe(spec, x, w, u, np.tile([lo, hi], (n, 1)))
        assert x.min() >= lo and x.max() <= hi

        def g(t):
            return np.cos(2 * t) + t
        xs = np.linspace(lo, hi, 400_001)
        fx = f(xs)
        want = np.trapz(fx * g(xs), xs) / np.trapz(fx, xs)
        assert (w * g(x)).mean() / w.mean() == pytest.approx(want, abs=2e-4), (name, lo, hi)


def step_scene(name, film, spp=4000, sampler="independent"):
    """An emitter filling the left half of an 8 x 2 orthographic view: each pixel's value is the
    filter-weighted fraction of its neighbourhood inside the image that sees the emitter."""
    quad = T.TriangleMesh(positions=np.array([(-5, -5, 0), (0, -5, 0), (0, 5, 0), (-5, 5, 0)], np.float32),
                          faces=np.array([(0, 1, 2), (0, 2, 3)], np.uint32))
    s = T.Scene(objects=[T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                                  emitter=T.AreaEmitter(radiance=(1.0, 1.0, 1.0)))],
                camera=T.OrthographicCamera(position=(0, 0, 3), look_at=(0, 0, 0), up=(0, 1, 0), size=2.0, fov_axis="x"),
                background=T.ConstantBackground(color=(0, 0, 0)))
    s.render = settings(name, width=8, height=2, spp=spp, integrator="path", sampler=sampler, max_depth=1, film=film)
    return s


@pytest.mark.parametrize("film", ["splat", "importance"])
@pytest.mark.parametrize("name", list(FILTERS))
def test_a_step_edge_renders_as_the_filter_says(name, film):
    r = tracer.render(step_scene(name, film), seed=3)
    img = r.image[..., 0].mean(0)
    f, radius = f_of(name)
    xs = np.linspace(0, 8, 160_001)
    want = []
    for px in range(8):
        w = f(xs - (px + 0.5))
        want.append(np.trapz(w * (xs <= 4.0), xs) / np.trapz(w, xs))
    # the z-test's noise: the variance estimate of each pixel (the two rows are one estimate each)
    sd = np.sqrt(r.variance_of_mean[..., 0].mean(0) / 2) + 1e-4
    z = (img - np.array(want)) / sd
    assert np.abs(z).max() < 4.5, (name, film, img, want)


def splat_scene(size=(24, 16)):
    s = tracer.builtin("cornell-pbr")
    s.render.width, s.render.height = size
    s.render.pixel_filter, s.render.filter_stddev = "gaussian", 0.5
    return tracer.compile_scene(s)


def test_splats_are_the_same_for_any_thread_count_and_merge_across_tiles_ranges_and_regions():
    c = splat_scene()
    full = tracer.render(c, spp=8, threads=2)
    one = tracer.render(c, spp=8, threads=1)
    assert np.array_equal(full.film, one.film)                 # one order of additions per pixel
    small = tracer.render(c, spp=8, tile_size=4)               # other tiles: the same sums to rounding
    assert np.allclose(small.film, full.film, rtol=1e-12, atol=1e-12)
    assert not np.array_equal(small.image, tracer.render(c, spp=8, tile_size=4, film="importance").image)
    a = tracer.render(c, spp=8, sample_range=(0, 3))
    b = tracer.render(c, spp=8, sample_range=(3, 8))
    for m in (tracer.merge(a, b), tracer.merge(b, a)):
        assert np.allclose(m.film, full.film, rtol=1e-12, atol=1e-12)
        assert np.allclose(m.image, full.image, rtol=1e-5, atol=1e-7)
        assert np.allclose(m.m2, full.m2, rtol=1e-4, atol=1e-7)
    # a region renders the pixels whose splats reach it too: its pixels are the full render's
    for region in ((5, 3, 13, 11), (0, 0, 7, 16), (17, 9, 24, 16)):
        x0, y0, x1, y1 = region
        part = tracer.render(c, spp=8, region=region)
        assert np.array_equal(part.image, full.image[y0:y1, x0:x1]), region
        assert np.array_equal(part.film, full.film[y0:y1, x0:x1])
    parts = [tracer.render(c, spp=8, region=w) for w in ((0, 0, 24, 5), (0, 5, 11, 16), (11, 5, 24, 16))]
    assert np.array_equal(tracer.assemble(parts, 24, 16).image, full.image)


def test_the_core_develops_a_film_as_numpy_does():
    from tracer.result import develop, develop_numpy
    rng = np.random.default_rng(5)
    film = rng.random((9, 7, _core.FILM_CHANNELS))
    film[..., 0] *= 50.0
    film[2, 3] = 0.0                                  # no sample reached it
    film[4, 4, 4] = film[4, 4, 0] ** 2                # one sample decides it: no variance estimate
    for n in (16, rng.integers(2, 40, (9, 7))):
        for a, b in zip(develop(film, n, alpha=True), develop_numpy(film, n, alpha=True)):
            assert np.allclose(a, b, rtol=1e-6, atol=1e-9)


def test_the_box_film_is_the_plain_mean_and_welford_m2():
    c = splat_scene((6, 4))
    c.scene.render.pixel_filter = "box"
    r = tracer.render(c, spp=5, threads=1)
    samples = []
    for i in range(5):
        samples.append(tracer.render(c, spp=5, sample_range=(i, i + 1), threads=1).image.astype(np.float64))
    samples = np.array(samples)
    assert np.allclose(r.image, samples.mean(0), rtol=1e-6, atol=1e-7)
    assert np.allclose(r.m2, ((samples - samples.mean(0)) ** 2).sum(0), rtol=1e-4, atol=1e-7)


@pytest.mark.parametrize("film", ["splat", "importance"])
def test_the_variance_estimate_is_calibrated(film):
    """Two renders with different seeds, the independent sampler: z = (a - b) / sqrt(va + vb)
    over the pixels of a smooth image (a diffuse floor lit by a sphere emitter the camera does
    not see, under a grey sky) is standard normal if the variance estimate is honest: E z^2 = 1
    and 1 % of |z| beyond 2.576."""
    s = T.Scene(objects=[T.Object(shape=T.Plane(), material=T.DiffuseMaterial(reflectance=(0.6, 0.5, 0.4))),
                         T.Object(shape=T.Sphere(center=(1.5, 0.5, 0.8), radius=0.3), camera_visible=False,
                                  material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                                  emitter=T.AreaEmitter(radiance=(20.0, 20.0, 20.0)))],
                camera=T.PerspectiveCamera(position=(0, 0, 3), look_at=(0, 0, 0), up=(0, 1, 0), fov=40.0),
                background=T.ConstantBackground(color=(0.3, 0.3, 0.3)))
    s.render = T.RenderSettings(width=48, height=36, integrator="path", max_depth=3, sampler="independent",
                                pixel_filter="gaussian", filter_stddev=0.5, film=film)
    c = tracer.compile_scene(s)
    a = tracer.render(c, spp=64, seed=1)
    b = tracer.render(c, spp=64, seed=2)
    sd = np.sqrt(a.variance_of_mean + b.variance_of_mean)
    z = (a.image - b.image) / sd
    assert float(a.image.min()) > 0.0
    assert 0.9 < float(np.mean(z ** 2)) < 1.12, float(np.mean(z ** 2))
    assert 0.004 < float(np.mean(np.abs(z) > 2.576)) < 0.02, float(np.mean(np.abs(z) > 2.576))
    assert float(np.mean(np.abs(a.image * 1.03 - b.image) / sd > 2.576)) > 0.1


def test_adaptive_sampling_draws_places_from_the_filter():
    c = splat_scene((12, 8))
    r = tracer.render_adaptive(c, threshold=0.05, min_spp=4, max_spp=16)
    assert r.film is not None and r.counts.min() >= 4
    with pytest.raises(ValueError, match="importance"):
        tracer.render_adaptive(c, min_spp=4, max_spp=8, film="splat")


def test_a_splat_wider_than_the_film_allows_is_refused():
    s = tracer.builtin("cornell-pbr")
    s.render.pixel_filter, s.render.filter_radius = "tent", 16.0
    assert pixel_filter(s.render)[2] == 16
    s.render.filter_radius = 40.0
    with pytest.raises(ValueError, match="wider"):
        pixel_filter(s.render)
    assert math.isfinite(pixel_filter(s.render, film="importance")[1])
