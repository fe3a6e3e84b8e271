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


def field_scene(size=(4.0, 4.0), **kw):
    return tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Heightfield(size=size, **kw))]))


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


def spike_scene(method, delt, **kw):
    grid = np.zeros((201, 201), np.float32)
    grid[100, 100] = 1.0     # one sample: a narrow pyramid, 0.04 m wide at its base
    return tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Heightfield(
        size=(4.0, 4.0), data=grid, height=1.0, method=method, delt=delt, **kw))]))


# the safe march with its min-max pyramid and checked stretched steps, each alone, and plain
@pytest.mark.parametrize("skip,omega", [(True, 4.0), (False, 4.0), (True, 1.0), (False, 1.0)])
def test_safe_mode_cannot_miss_a_thin_feature(skip, omega):
    ys = np.linspace(-0.015, 0.015, 31)
    o = np.column_stack([np.full(31, -1.9), ys, np.full(31, 0.5)])
    d = np.tile([1.0, 0.0, 0.0], (31, 1))
    coarse = tracer.intersect(spike_scene("fixed", 0.1), o, d)["t"]
    safe = tracer.intersect(spike_scene("safe", 0.1, skip_empty=skip, over_relaxation=omega), o, d)["t"]
    # the pyramid's cross-section at height 0.5 is 0.02 wide: |y| <= 0.01 hits
    expect = np.abs(ys) <= 0.01 - 1e-9
    assert np.array_equal(np.isfinite(safe), expect | (np.abs(ys) <= 0.01 + 1e-9) & np.isfinite(safe))
    assert np.isfinite(safe[expect]).all()
    assert np.isfinite(coarse).sum() < np.isfinite(safe).sum()   # the plain march steps over it


@pytest.mark.parametrize("skip", [True, False])
def test_stretched_steps_do_not_jump_over_a_needle(skip):
    """Rays rising slowly over the flat field (the gap grows: the steps are stretched) meet the
    spike near its tip, only a few mm across there; a stretched step would jump it, and the
    check on the two ends' safe intervals must catch that."""
    ys, x0 = np.meshgrid(np.linspace(-0.0005, 0.0005, 3), -1.9 + np.linspace(0.0, 0.03, 64))
    n = ys.size   # starts spread over more than a stretched step, so none lands on the tip by luck
    o = np.column_stack([x0.ravel(), ys.ravel(), np.full(n, 0.93)])
    d = np.tile([1.0, 0.0, 0.005], (n, 1))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t = tracer.intersect(spike_scene("safe", 0.1, skip_empty=skip, over_relaxation=4.0), o, d)["t"]
    assert np.isfinite(t).all()
    x_hit = o[:, 0] + t * d[:, 0]
    assert np.all(np.abs(x_hit) <= 0.002)   # at h ~ 0.94 the tip is about 2 mm across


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


# --------------------------------------------------------------------------- skipping empty space

def mixed_rays(n, rng):
    """From above (steep and grazing), from below, and from points inside the field's box
    in every direction: the cases the min-max pyramid must get right."""
    o1, d1 = rays(n, rng, z=(0.8, 3.0), steep=(0.02, 1.0))
    o2, d2 = rays(n // 4, rng, z=(0.8, 3.0), steep=(0.4, 1.0))
    o2[:, 2] *= -1.0
    d2[:, 2] *= -1.0
    o3 = np.column_stack([rng.uniform(-2.4, 2.4, n), rng.uniform(-1.9, 1.9, n), rng.uniform(-0.7, 0.7, n)])
    d3 = rng.normal(size=(n, 3))
    d3 /= np.linalg.norm(d3, axis=1, keepdims=True)
    return np.vstack([o1, o2, o3]), np.vstack([d1, d2, d3])


@pytest.mark.parametrize("method", ["fixed", "adaptive"])
def test_skipping_empty_space_leaves_the_lectures_marches_bit_identical(method):
    """The fixed and adaptive marches step through the skipped samples without evaluating h,
    so every hit is the one the lecture's loop finds, bit for bit, on a procedural field and on
    a grid (whose pyramid cells are blocks of grid cells)."""
    rng = np.random.default_rng(7)
    o, d = mixed_rays(400, rng)
    grid = rng.random((700, 600)).astype(np.float32) ** 3
    # the third field has detail finer than the pyramid's cells (256 across 5 m), where the
    # bounds rest on the Lipschitz reach beyond the sampled corners
    for kw in (dict(function="fbm", height=0.35, frequency=0.7, octaves=4),
               dict(data=grid, height=0.5),
               dict(function="fbm", height=0.05, frequency=80.0, octaves=2)):
        got = {}
        for skip in (False, True):
            s = field_scene(size=(5.0, 4.0), method=method, delt=0.01, adaptive=0.005, skip_empty=skip, **kw)
            got[skip] = tracer.intersect(s, o, d)
        assert np.isfinite(got[False]["t"]).sum() > 300
        assert np.array_equal(got[False]["t"], got[True]["t"]), kw.keys()
        assert np.array_equal(got[False]["normal"], got[True]["normal"])


def test_safe_march_with_skipping_and_stretched_steps_finds_the_same_surface():
    """Safe marching with the pyramid and the checked stretched steps against plain Lipschitz
    steps and against a dense fixed-step scan (the first crossing, to 1e-4 m): every ray hits or
    misses as before and lands within the convergence threshold; secondary rays leaving the
    surface too.  And the two do what they are for: fewer evaluations of h."""
    from dataclasses import replace
    from tracer import _core
    from tracer.scene.pack import pack_heightfield
    rng = np.random.default_rng(8)
    o, d = mixed_rays(500, rng)
    kw = dict(size=(5.0, 4.0), function="fbm", height=0.35, frequency=0.7, octaves=4, method="safe")
    # a rough grid too: its cells' own slope bounds set the steps there
    grid = rng.random((128, 160)).astype(np.float32)
    gkw = dict(size=(5.0, 4.0), data=grid, height=0.3, method="safe")
    def plain_and_fast(k):
        plain = tracer.intersect(field_scene(skip_empty=False, over_relaxation=1.0, **k), o, d)["t"]
        fast = tracer.intersect(field_scene(**k), o, d)["t"]
        hit = np.isfinite(plain)
        assert hit.sum() > 400
        assert np.array_equal(hit, np.isfinite(fast))
        thr = 1e-6 + 1e-4 * np.where(hit, plain, 0.0)
        assert np.all(np.abs(fast[hit] - plain[hit]) <= 2 * thr[hit] + 1e-9)
        return plain, fast, hit, thr

    plain_and_fast(gkw)
    plain, fast, hit, thr = plain_and_fast(kw)
    scan = tracer.intersect(field_scene(**dict(kw, method="fixed", delt=1e-4, interpolate=True,
                                               max_steps=10_000_000, skip_empty=False)), o, d)["t"]
    both = hit & np.isfinite(scan)
    assert both.sum() > 0.99 * hit.sum()
    assert np.all(np.abs(fast[both] - scan[both]) <= 2 * thr[both] + 1e-6)

    # secondary rays from the hits, upward, counted through the core's batch march
    p = o[hit] + plain[hit, None] * d[hit]
    w = rng.normal(size=p.shape)
    w[:, 2] = np.abs(w[:, 2])
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    field = T.Heightfield(**kw)
    res = {}
    for name, f in (("plain", replace(field, skip_empty=False, over_relaxation=1.0)), ("fast", field)):
        grid, row = pack_heightfield(f)
        lo, hi = np.array([-2.5, -2.0, row[12]]), np.array([2.5, 2.0, row[13]])
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = np.nanmin(np.maximum((lo - p) / w, (hi - p) / w), axis=1)
        rays_ = np.ascontiguousarray(np.column_stack([p, w, np.zeros(len(p)), t1]))
        out = np.empty((len(p), 3))
        _core.heightfield_march(grid, row, rays_, out)
        res[name] = out
    assert np.array_equal(res["plain"][:, 0], res["fast"][:, 0])
    again = res["plain"][:, 0] > 0
    tol = 2 * (1e-6 + 1e-4 * res["plain"][again, 1]) + 1e-9
    assert np.all(np.abs(res["plain"][again, 1] - res["fast"][again, 1]) <= tol)
    assert res["fast"][:, 2].sum() < 0.8 * res["plain"][:, 2].sum()


@pytest.mark.parametrize("scale,shift", [(1e-4, 0.0), (1e4, 0.0), (1.0, 1e6), (1e-3, 1e3)])
def test_skipping_empty_space_at_extreme_scales_and_far_from_the_origin(scale, shift):
    """The pyramid's cell walls, nudges and margins are relative to the cells, so a tiny, a huge
    and a far-away field skip as the unit one does: the lecture's march bit for bit, the safe
    march to within its threshold, no lost hits."""
    rng = np.random.default_rng(11)
    o, d = mixed_rays(150, rng)
    size = (5.0 * scale, 4.0 * scale)
    xf = (1, 0, 0, shift, 0, 1, 0, -shift, 0, 0, 1, 0.5 * shift, 0, 0, 0, 1)
    o = o * scale + np.array([shift, -shift, 0.5 * shift])
    base = dict(size=size, function="fbm", height=0.35 * scale, frequency=0.7 / scale, octaves=4)
    for method, kw in (("adaptive", dict(delt=0.01 * scale, adaptive=0.005, mint=1e-3 * scale)),
                       ("safe", dict(epsilon_abs=1e-6 * scale, mint=1e-3 * scale))):
        got = {}
        for skip in (False, True):
            sc = tracer.compile_scene(T.Scene(objects=[T.Object(
                shape=T.Heightfield(method=method, skip_empty=skip, over_relaxation=4.0 if skip else 1.0,
                                    **base, **kw), transform=xf)]))
            got[skip] = tracer.intersect(sc, o, d)["t"]
        hit = np.isfinite(got[False])
        assert hit.sum() > 100, (scale, shift, method)
        assert np.array_equal(hit, np.isfinite(got[True])), (scale, shift, method)
        if method == "adaptive":
            assert np.array_equal(got[False], got[True])
        else:
            tol = 2 * (1e-6 * scale + 1e-4 * got[False][hit]) + 1e-9 * scale
            assert np.all(np.abs(got[True][hit] - got[False][hit]) <= tol), (scale, shift)
