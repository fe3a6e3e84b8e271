"""Height fields: the lecture's ray marching and its optimisations against exact float64
intersections, the safe mode that cannot miss features, normals, image sources."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import tracer
from tracer.scene import types as T

A, F = 0.3, 2.0   # the sinusoidal field h = A sin(F x) sin(F y)


def field_scene(**kw):
    return tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Heightfield(size=(4.0, 4.0), **kw))]))


def rays(n, rng, z=(1.5, 3.0), steep=(0.4, 1.0)):
    o = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n), rng.uniform(*z, n)])
    phi = rng.uniform(0, 2 * np.pi, n)
    cz = -rng.uniform(*steep, n)
    sz = np.sqrt(1 - cz * cz)
    d = np.column_stack([sz * np.cos(phi), sz * np.sin(phi), cz])
    return o, d


def exact_sines(o, d):
    """First root of g(t) = o.z + t d.z - h(o + t d), float64: dense scan, then bisection."""
    ts = np.linspace(0, 8, 80001)
    p = o[:, None, :] + ts[None, :, None] * d[:, None, :]
    g = p[..., 2] - A * np.sin(F * p[..., 0]) * np.sin(F * p[..., 1])
    inside = (np.abs(p[..., 0]) <= 2) & (np.abs(p[..., 1]) <= 2)
    cross = (g[:, 1:] <= 0) & (g[:, :-1] > 0) & inside[:, 1:]
    out = np.full(len(o), np.inf)
    for i in range(len(o)):
        k = np.flatnonzero(cross[i])
        if len(k) == 0:
            continue
        lo, hi = ts[k[0]], ts[k[0] + 1]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            q = o[i] + mid * d[i]
            if q[2] - A * math.sin(F * q[0]) * math.sin(F * q[1]) > 0:
                lo = mid
            else:
                hi = mid
        out[i] = 0.5 * (lo + hi)
    return out


def test_flat_field_is_exact_for_every_method():
    rng = np.random.default_rng(1)
    o, d = rays(500, rng)
    t_exact = (0.3 - o[:, 2]) / d[:, 2]
    p = o + t_exact[:, None] * d
    inside = (np.abs(p[:, 0]) < 2) & (np.abs(p[:, 1]) < 2)
    for method in ("fixed", "adaptive", "safe"):
        got = tracer.intersect(field_scene(function="flat", offset=0.3, method=method), o, d)["t"]
        assert np.array_equal(np.isfinite(got), inside), method
        assert np.allclose(got[inside], t_exact[inside], rtol=1e-9), method


@pytest.fixture(scope="module")
def sine_rays():
    rng = np.random.default_rng(2)
    o, d = rays(300, rng)
    return o, d, exact_sines(o, d)


@pytest.mark.parametrize("method,interpolate,tol", [
    ("safe", True, 1e-7),           # converges to the root, then secant refinement
    ("fixed", True, 2e-4),          # linear interpolation: error O(delt^2 h'')
    ("adaptive", True, 2e-4),
    ("fixed", False, 0.5 * 0.01 + 1e-9),   # the lecture's t - delt/2: at most half a step (in t)
])
def test_sinusoidal_field_against_exact_intersections(sine_rays, method, interpolate, tol):
    o, d, t_exact = sine_rays
    got = tracer.intersect(field_scene(function="sines", height=A, frequency=F, method=method,
                                       interpolate=interpolate, delt=0.01, adaptive=0.002), o, d)["t"]
    hit = np.isfinite(t_exact)
    assert hit.sum() > 100
    assert np.array_equal(np.isfinite(got), hit), method
    err = np.abs(got[hit] - t_exact[hit])
    assert err.max() <= tol, (method, err.max())


def test_interpolation_beats_the_midpoint(sine_rays):
    o, d, t_exact = sine_rays
    hit = np.isfinite(t_exact)
    errs = {}
    for interp in (False, True):
        got = tracer.intersect(field_scene(function="sines", height=A, frequency=F, method="fixed",
                                           interpolate=interp, delt=0.02), o, d)["t"]
        errs[interp] = np.abs(got[hit] - t_exact[hit]).mean()
    assert errs[True] < 0.05 * errs[False]


def spike_scene(method, delt):
    grid = np.zeros((201, 201), np.float32)
    grid[100, 100] = 1.0     # one sample: a narrow pyramid, 0.04 m wide at its base
    return tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Heightfield(
        size=(4.0, 4.0), data=grid, height=1.0, method=method, delt=delt))]))


def test_safe_mode_cannot_miss_a_thin_feature():
    ys = np.linspace(-0.015, 0.015, 31)
    o = np.column_stack([np.full(31, -1.9), ys, np.full(31, 0.5)])
    d = np.tile([1.0, 0.0, 0.0], (31, 1))
    coarse = tracer.intersect(spike_scene("fixed", 0.1), o, d)["t"]
    safe = tracer.intersect(spike_scene("safe", 0.1), o, d)["t"]
    # the pyramid's cross-section at height 0.5 is 0.02 wide: |y| <= 0.01 hits
    expect = np.abs(ys) <= 0.01 - 1e-9
    assert np.array_equal(np.isfinite(safe), expect | (np.abs(ys) <= 0.01 + 1e-9) & np.isfinite(safe))
    assert np.isfinite(safe[expect]).all()
    assert np.isfinite(coarse).sum() < np.isfinite(safe).sum()   # the plain march steps over it


def test_normals_are_the_lectures_central_differences(sine_rays):
    o, d, t_exact = sine_rays
    r = tracer.intersect(field_scene(function="sines", height=A, frequency=F, method="safe",
                                     normal_epsilon=1e-4), o, d)
    hit = np.isfinite(r["t"])
    p = o[hit] + r["t"][hit, None] * d[hit]
    dx = A * F * np.cos(F * p[:, 0]) * np.sin(F * p[:, 1])
    dy = A * F * np.sin(F * p[:, 0]) * np.cos(F * p[:, 1])
    n = np.column_stack([-dx, -dy, np.ones_like(dx)])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", n, r["normal"][hit]).min() > 1 - 1e-6


def test_rays_from_below_hit_the_underside_and_transforms_apply():
    s = tracer.compile_scene(T.Scene(objects=[T.Object(
        shape=T.Heightfield(size=(2.0, 2.0), function="flat", offset=0.0),
        transform=(1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1))]))
    r = tracer.intersect(s, np.array([[5.0, 0.0, -1.0], [5.0, 0.0, 3.0], [0.0, 0.0, 3.0]]),
                         np.array([[0, 0, 1.0], [0, 0, -1.0], [0, 0, -1.0]]))
    assert np.allclose(r["t"][:2], [2.0, 2.0]) and np.isinf(r["t"][2])


def test_image_heightfield_loads_and_matches_the_grid(tmp_path):
    grid = np.linspace(0, 1, 5)[None, :].repeat(3, 0).astype(np.float32)   # a ramp in x
    tracer.write_exr(str(tmp_path / "ramp.exr"), np.repeat(grid[..., None], 3, 2))
    doc = {"format": "tracer-scene", "version": 1,
           "objects": [{"shape": {"type": "heightfield", "file": "ramp.exr", "size": [4, 2], "height": 2.0,
                                  "method": "safe"}}]}
    (tmp_path / "s.json").write_text(json.dumps(doc))
    s = tracer.load_scene(str(tmp_path / "s.json"))
    xs = np.array([-2.0, -1.0, 0.5, 1.9])
    r = tracer.intersect(s, np.column_stack([xs, np.zeros(4), np.full(4, 5.0)]), np.tile([0, 0, -1.0], (4, 1)))
    assert np.allclose(5.0 - r["t"], 2.0 * (xs + 2) / 4, atol=1e-6)     # h = height * ramp(x)
    tracer.save_scene(s, str(tmp_path / "copy.json"))
    back = tracer.load_scene(str(tmp_path / "copy.json"))
    assert np.allclose(back.objects[0].shape.data, grid)


def test_terrain_renders_without_nan():
    r = tracer.render(tracer.builtin("terrain"), width=48, height=32, spp=1)
    assert np.isfinite(r.image).all() and r.image.std() > 0.01
