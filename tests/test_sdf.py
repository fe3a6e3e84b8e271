"""Implicit surfaces: primitive distances, operations, sphere tracing against analytic shapes,
the Lipschitz safeguard, fixed-step vs sphere tracing, SDFs as first-class shapes."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer import sdf as S
from tracer.scene import types as T
from tracer.scene.sdf_program import compile_sdf, sdf_settings
from validation.stress import twist_scene   # the same twisted box the stress suite checks


@pytest.fixture(scope="module")
def pts():
    rng = np.random.default_rng(7)
    return rng.uniform(-1.2, 1.2, (4000, 3))


def seg2(px, py, ax, ay, bx, by):
    """Distance from 2-D points to the segment a-b."""
    vx, vy = bx - ax, by - ay
    h = np.clip(((px - ax) * vx + (py - ay) * vy) / (vx * vx + vy * vy), 0, 1)
    return np.hypot(px - ax - h * vx, py - ay - h * vy)


def poly2_sdf(px, py, poly):
    """Exact signed distance to a closed 2-D polygon (negative inside)."""
    d = np.full(px.shape, np.inf)
    inside = np.zeros(px.shape, bool)
    n = len(poly)
    for i in range(n):
        (ax, ay), (bx, by) = poly[i], poly[(i + 1) % n]
        d = np.minimum(d, seg2(px, py, ax, ay, bx, by))
        cond = ((ay > py) != (by > py)) & (px < (bx - ax) * (py - ay) / (by - ay + 1e-300) + ax)
        inside ^= cond
    return np.where(inside, -d, d)


def extrude(d2, pz, h):
    """Exact SDF of a 2-D shape (signed distance d2) extruded over |z| <= h."""
    wx, wy = d2, np.abs(pz) - h
    return np.minimum(np.maximum(wx, wy), 0) + np.hypot(np.maximum(wx, 0), np.maximum(wy, 0))


def ref_box(p, b):
    q = np.abs(p) - b
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(1), 0)


EXACT = [
    (S.sphere(0.6), lambda p: np.linalg.norm(p, axis=1) - 0.6),
    (S.box((0.5, 0.3, 0.7)), lambda p: ref_box(p, np.array([0.5, 0.3, 0.7]))),
    (S.round_box((0.4, 0.3, 0.2), 0.15), lambda p: ref_box(p, np.array([0.4, 0.3, 0.2])) - 0.15),
    (S.torus(0.6, 0.2), lambda p: np.hypot(np.hypot(p[:, 0], p[:, 1]) - 0.6, p[:, 2]) - 0.2),
    (S.plane((0, 0, 2), -0.25), lambda p: p[:, 2] - 0.25),
    (S.capsule((-0.3, 0.1, 0), (0.4, -0.2, 0.3), 0.2),
     lambda p: np.linalg.norm(p - np.array([-0.3, 0.1, 0]) - np.clip(
         ((p - [-0.3, 0.1, 0]) @ np.array([0.7, -0.3, 0.3])) / 0.67, 0, 1)[:, None] * np.array([0.7, -0.3, 0.3]),
         axis=1) - 0.2),
    (S.cylinder(0.5, 0.4), lambda p: extrude(np.hypot(p[:, 0], p[:, 1]) - 0.5, p[:, 2], 0.4)),
    (S.hex_prism(0.4, 0.5), lambda p: extrude(poly2_sdf(p[:, 0], p[:, 1], [
        (0.4 / math.cos(math.pi / 6) * math.cos(a), 0.4 / math.cos(math.pi / 6) * math.sin(a))
        for a in np.arange(6) * math.pi / 3]), p[:, 2], 0.5)),
]


@pytest.mark.parametrize("node,ref", EXACT, ids=[n.type for n, _ in EXACT])
def test_exact_primitives_equal_their_analytic_distance(node, ref, pts):
    assert np.allclose(S.evaluate(node, pts), ref(pts), atol=1e-12)


def test_capped_cone_is_exact(pts):
    # a frustum is a solid of revolution: the 2-D SDF of the trapezoid in (r, z), mirrored
    got = S.evaluate(S.capped_cone(0.5, 0.6, 0.2), pts)
    r, z = np.hypot(pts[:, 0], pts[:, 1]), pts[:, 2]
    trap = [(-0.6, -0.5), (0.6, -0.5), (0.2, 0.5), (-0.2, 0.5)]
    assert np.allclose(got, poly2_sdf(r, z, trap), atol=1e-12)


def surface_min_distance(p, surf):
    """min over dense surface samples: an upper bound of the true distance."""
    out = np.empty(len(p))
    for i in range(0, len(p), 256):
        d = np.linalg.norm(p[i:i + 256, None, :] - surf[None], axis=2)
        out[i:i + 256] = d.min(1)
    return out


@pytest.mark.parametrize("name", ["ellipsoid", "octahedron", "cone"])
def test_bound_primitives_never_exceed_the_true_distance(name, pts):
    pts = pts[:1500]
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 240), np.linspace(0, np.pi, 120))
    u, v = u.ravel(), v.ravel()
    if name == "ellipsoid":
        node = S.ellipsoid((0.7, 0.4, 0.25))
        surf = np.stack([0.7 * np.cos(u) * np.sin(v), 0.4 * np.sin(u) * np.sin(v), 0.25 * np.cos(v)], 1)
        inside = ((pts / [0.7, 0.4, 0.25]) ** 2).sum(1) < 1
    elif name == "octahedron":
        node = S.octahedron(0.6)
        d = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], 1)
        surf = 0.6 * d / np.abs(d).sum(1, keepdims=True)   # radial projection onto |x|+|y|+|z| = 0.6
        inside = np.abs(pts).sum(1) < 0.6
    else:
        node = S.cone(30.0)
        h = np.linspace(0, 3, 300)
        hh, uu = np.meshgrid(h, np.linspace(0, 2 * np.pi, 120))
        surf = np.stack([hh.ravel() * math.tan(math.radians(30)) * np.cos(uu.ravel()),
                         hh.ravel() * math.tan(math.radians(30)) * np.sin(uu.ravel()), hh.ravel()], 1)
        inside = (np.hypot(pts[:, 0], pts[:, 1]) < pts[:, 2] * math.tan(math.radians(30)))
    got = S.evaluate(node, pts)
    upper = surface_min_distance(pts, surf)
    assert np.all(np.abs(got) <= upper + 1e-9)          # |bound| <= true distance <= sampled distance
    assert np.median(np.abs(got) / np.maximum(upper, 1e-9)) > 0.5   # and not a uselessly small bound
    assert np.all((got < 0) == inside)                  # and the sign says inside / outside
    on = S.evaluate(node, surf[:: 97])
    assert np.abs(on).max() < 1e-9                      # zero on the surface


def test_distance_operations(pts):
    a, b = S.sphere(0.5), S.box((0.3, 0.6, 0.2)).translate(0.3, 0, 0)
    da, db = S.evaluate(a, pts), S.evaluate(b, pts)
    assert np.allclose(S.evaluate(a | b, pts), np.minimum(da, db))
    assert np.allclose(S.evaluate(a & b, pts), np.maximum(da, db))
    assert np.allclose(S.evaluate(a - b, pts), np.maximum(da, -db))        # the lecture's opS(b, a)
    k = 0.2
    h = np.clip(0.5 + 0.5 * (db - da) / k, 0, 1)
    smin = db + (da - db) * h - k * h * (1 - h)                                # the lecture's smin
    assert np.allclose(S.evaluate(S.smooth_union(a, b, k=k), pts), smin)
    assert np.all(S.evaluate(S.smooth_union(a, b, k=k), pts) <= np.minimum(da, db) + 1e-12)


def test_domain_operations(pts):
    base = S.box((0.2, 0.1, 0.3))
    # scale: primitive(p / s) * s
    assert np.allclose(S.evaluate(S.scale(base, 2.0), pts), S.evaluate(base, pts / 2.0) * 2.0)
    # transform: primitive(inverse(m) p), exact for a rotation + translation
    m = np.eye(4)
    m[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    m[:3, 3] = (0.1, 0.2, 0.3)
    q = (pts - m[:3, 3]) @ m[:3, :3]
    assert np.allclose(S.evaluate(S.transform(base, m), pts), S.evaluate(base, q))
    # repetition: cells centred on multiples of the period
    c = np.array([0.7, 0.9, 0.0])
    rq = pts.copy()
    rq[:, :2] -= c[:2] * np.round(pts[:, :2] / c[:2])
    assert np.allclose(S.evaluate(S.repeat(base, c), pts), S.evaluate(base, rq))
    # finite repetition leaves copies only for |k| <= n
    far = np.array([[7.0, 0.0, 0.0]])
    assert S.evaluate(S.repeat(base, (0.7, 0, 0), (2, 0, 0)), far)[0] == pytest.approx(7.0 - 1.4 - 0.2)


@pytest.mark.parametrize("node", [
    S.twist(S.box((0.3, 0.15, 0.6)), 5.0),
    S.bend(S.box((0.6, 0.15, 0.1)), 2.0),
    S.displace(S.sphere(0.5), 0.1, 15.0),
    S.displace(S.sphere(0.5), 0.08, 4.0, function="noise", octaves=4),
], ids=["twist", "bend", "displace_sines", "displace_noise"])
def test_deformed_fields_are_lipschitz_bounds(node):
    # |f(p) - f(q)| <= |p - q| for random pairs: the field can be sphere traced safely
    rng = np.random.default_rng(3)
    p = rng.uniform(-1, 1, (20000, 3))
    q = p + rng.normal(size=p.shape) * 0.05
    fp, fq = S.evaluate(node, p), S.evaluate(node, q)
    ratio = np.abs(fp - fq) / np.linalg.norm(p - q, axis=1)
    assert ratio.max() <= 1.0 + 1e-9, ratio.max()
    raw_p, raw_q = S.evaluate(node, p, lipschitz=False), S.evaluate(node, q, lipschitz=False)
    raw = np.abs(raw_p - raw_q) / np.linalg.norm(p - q, axis=1)
    assert raw.max() > 1.2   # without the correction the field is not a distance bound


def test_malformed_programs_are_rejected():
    ops, params, box = compile_sdf(S.sphere(0.5))
    st = sdf_settings(T.Sdf(root=S.sphere(0.5)), box)
    out = np.empty(1)
    with pytest.raises(ValueError, match="malformed"):
        _core.sdf_eval(np.array([[32, 0]], np.int32), params, st, np.zeros((1, 3)), out)   # union of nothing
    with pytest.raises(ValueError, match="malformed"):
        _core.sdf_eval(np.array([[1, 5]], np.int32), params, st, np.zeros((1, 3)), out)    # params out of range
    with pytest.raises(ValueError, match="malformed"):
        _core.sdf_eval(np.array([[999, 0]], np.int32), params, st, np.zeros((1, 3)), out)  # unknown opcode
    deep = S.sphere(0.1)
    for _ in range(40):
        deep = S.translate(deep, 0.01)
    with pytest.raises(ValueError, match="too deep"):
        compile_sdf(deep)


def random_rays_at(center, radius, n, rng, spread=1.2):
    o = rng.normal(size=(n, 3))
    o = center + 4 * o / np.linalg.norm(o, axis=1, keepdims=True)
    target = center + rng.uniform(-spread, spread, (n, 3)) * radius
    d = target - o
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("method,tol", [("sphere_tracing", 1e-4), ("fixed_step", 1e-4)])
def test_sphere_traced_sdf_sphere_matches_analytic_sphere(method, tol):
    rng = np.random.default_rng(11)
    c = np.array([0.3, -0.2, 0.5])
    sdf_scene = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Sdf(root=S.sphere(0.7), method=method,
                                                                           step=0.002),
                                                               transform=(1, 0, 0, c[0], 0, 1, 0, c[1], 0, 0, 1, c[2], 0, 0, 0, 1))]))
    ana = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Sphere(center=tuple(c), radius=0.7))]))
    o, d = random_rays_at(c, 0.7, 3000, rng, spread=0.95)   # aimed inside the silhouette
    # leave out rays passing within 1e-3 of the silhouette, where the relative hit threshold
    # (1e-4 t) legitimately decides differently from the exact quadratic
    miss_dist = np.linalg.norm(np.cross(c - o, d), axis=1)
    keep = np.abs(miss_dist - 0.7) > 1e-3
    o, d = o[keep], d[keep]
    a, b = tracer.intersect(sdf_scene, o, d), tracer.intersect(ana, o, d)
    hit = np.isfinite(b["t"])
    assert hit.mean() > 0.5
    assert np.array_equal(np.isfinite(a["t"]), hit)
    assert np.all(np.abs(a["t"][hit] - b["t"][hit]) <= tol * b["t"][hit])
    cos = np.einsum("ij,ij->i", a["normal"][hit], b["normal"][hit])
    assert cos.min() > 1 - 1e-6


def test_over_relaxation_hits_the_same_points_with_fewer_steps():
    # rays grazing a slab, the case where plain sphere tracing crawls (step = height above it)
    node = S.union(S.box((5.0, 5.0, 0.1)), S.sphere(0.4).translate(4.0, 0.0, 0.5))
    ops, params, box = compile_sdf(node)
    plain = sdf_settings(T.Sdf(root=node), box)
    relaxed = sdf_settings(T.Sdf(root=node, over_relaxation=1.6), box)
    n_plain = n_relax = hits = 0
    for y in np.linspace(-0.2, 0.2, 21):
        for z in (0.13, 0.2, 0.35, 0.5):
            o = (-4.5, y, z)
            d = np.array([8.5, -y, 0.5 - z])
            d = tuple(d / np.linalg.norm(d))
            h1, t1, e1 = _core.sdf_march(ops, params, plain, o, d, 0.0, 20.0)
            h2, t2, e2 = _core.sdf_march(ops, params, relaxed, o, d, 0.0, 20.0)
            assert h1 == h2
            if h1:
                hits += 1
                assert abs(t1 - t2) < 2e-4 * t1
            n_plain += e1
            n_relax += e2
    assert hits > 40
    assert n_relax < 0.8 * n_plain, (n_relax, n_plain)


def test_lipschitz_factor_prevents_holes_in_the_twist():
    # reference: the lecture's fixed-step march with a small step (cannot overshoot a crossing
    # wider than the step); holes = pixels the reference hits and sphere tracing misses
    ref = tracer.render(twist_scene(True, "fixed_step", step=0.003), aovs=["object"]).aovs["object"] >= 0
    safe = tracer.render(twist_scene(True), aovs=["object"]).aovs["object"] >= 0
    unsafe = tracer.render(twist_scene(False), aovs=["object"]).aovs["object"] >= 0
    holes_safe = int((ref & ~safe).sum())
    holes_unsafe = int((ref & ~unsafe).sum())
    assert ref.sum() > 500
    assert holes_safe == 0, holes_safe
    assert holes_unsafe > 20, holes_unsafe   # the failure the correction guards against


def test_fixed_step_and_sphere_tracing_agree_on_hits():
    from tracer.builtin_scenes import sdf_gallery_items
    node = S.union(*[S.translate(n, (i % 4 - 1.5) * 1.1, (i // 4 - 1) * 1.1, 0)
                     for i, (_, n) in enumerate(sdf_gallery_items()[:8])])
    def scene(method):
        return T.Scene(camera=T.PerspectiveCamera(position=(0, -1, 7), look_at=(0, 0, 0), fov=40),
                       objects=[T.Object(shape=T.Sdf(root=node, method=method, step=0.003, max_steps=100000))],
                       render=T.RenderSettings(width=56, height=56, spp=1))
    a = tracer.render(scene("sphere_tracing"), aovs=["depth"]).aovs["depth"]
    b = tracer.render(scene("fixed_step"), aovs=["depth"]).aovs["depth"]
    ha, hb = np.isfinite(a), np.isfinite(b)
    assert (ha != hb).mean() < 0.01        # silhouettes may differ by the step
    both = ha & hb
    assert np.median(np.abs(a[both] - b[both])) < 3e-3


def test_sdf_is_a_first_class_shape_shadows_reflections_aovs():
    def scene(shape, mirror=False):
        mat = T.PhongMaterial(color=(0.8, 0.8, 0.8), reflectivity=(0.8, 0.8, 0.8) if mirror else (0, 0, 0),
                              diffuse=0.0 if mirror else 1.0)
        return T.Scene(camera=T.PerspectiveCamera(position=(0, -4, 2.5), look_at=(0, 0, 0.5), fov=40),
                       objects=[T.Object(shape=T.Plane(), material=T.PhongMaterial(color=T.CheckerTexture())),
                                T.Object(shape=shape, material=mat)],
                       lights=[T.PointLight(position=(1, -1, 4), intensity=20)], background=T.SkyBackground(),
                       render=T.RenderSettings(width=64, height=48, spp=4))
    ana = T.Sphere(center=(0, 0, 0.6), radius=0.5)
    imp = T.Sdf(root=S.sphere(0.5).translate(0, 0, 0.6))
    for mirror in (False, True):
        a = tracer.render(scene(ana, mirror), aovs=["object", "depth", "normal"])
        b = tracer.render(scene(imp, mirror), aovs=["object", "depth", "normal"])
        same = a.aovs["object"] == b.aovs["object"]
        assert same.mean() > 0.99
        close = np.abs(a.image - b.image).max(-1) < 0.02
        assert close.mean() > 0.98, close.mean()   # shadows and reflections agree off the silhouette
    assert np.isfinite(b.image).all()
