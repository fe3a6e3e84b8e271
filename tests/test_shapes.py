"""Analytic checks of every intersection routine (through the batch ray-query API)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G

from conftest import hit, scene_of


# ---------------------------------------------------------------- plane: t = -(D + o.n) / (d.n)

def test_plane_hit_distance_and_normal():
    s = scene_of(T.Object(shape=T.Plane(point=(0, 0, 1.5), normal=(0, 0, 2))))
    h = hit(s, (0.3, -0.2, 4.0), (0, 0, -1))
    assert h["t"] == pytest.approx(2.5, abs=1e-12)
    assert np.allclose(h["normal"], (0, 0, 1))
    # oblique ray: t = 2.5 / cos
    d = np.array([1.0, 0.0, -1.0]) / math.sqrt(2)
    assert hit(s, (0, 0, 4.0), d)["t"] == pytest.approx(2.5 * math.sqrt(2), rel=1e-12)


def test_plane_parallel_and_behind_miss():
    s = scene_of(T.Object(shape=T.Plane(point=(0, 0, 0), normal=(0, 0, 1))))
    assert hit(s, (0, 0, 1), (1, 0, 0))["t"] == np.inf          # parallel above
    assert hit(s, (0, 0, 0), (1, 0, 0))["t"] == np.inf          # parallel, inside the plane
    assert hit(s, (0, 0, 1), (0, 0, 1))["t"] == np.inf          # pointing away
    assert hit(s, (0, 0, -1), (0, 0, 1))["t"] == pytest.approx(1.0)  # from below: two-sided


def test_plane_tmin_tmax():
    s = scene_of(T.Object(shape=T.Plane(point=(0, 0, 0))))
    assert hit(s, (0, 0, 2), (0, 0, -1), tmax=1.9)["t"] == np.inf
    assert hit(s, (0, 0, 2), (0, 0, -1), tmin=2.1)["t"] == np.inf
    assert hit(s, (0, 0, 2), (0, 0, -1), tmin=1.9, tmax=2.1)["t"] == pytest.approx(2.0)


def test_plane_texture_coordinates_are_in_plane_metres():
    s = scene_of(T.Object(shape=T.Plane(point=(0, 0, 0))))
    h = hit(s, (1.25, -3.5, 1), (0, 0, -1))
    assert np.allclose(h["uv"], (1.25, -3.5))


# ---------------------------------------------------------------- sphere: the stable quadratic

def test_sphere_hit_distance_and_normal():
    s = scene_of(T.Object(shape=T.Sphere(center=(1, 2, 3), radius=0.5)))
    h = hit(s, (1, 2, 10), (0, 0, -1))
    assert h["t"] == pytest.approx(6.5, abs=1e-12)
    assert np.allclose(h["normal"], (0, 0, 1))
    # off-centre ray at lateral offset b: t = L - sqrt(r^2 - b^2)
    b = 0.3
    h = hit(s, (1 + b, 2, 10), (0, 0, -1))
    assert h["t"] == pytest.approx(7 - math.sqrt(0.25 - b * b), abs=1e-12)
    p = np.array([1 + b, 2, 10 - h["t"]])
    assert np.allclose(h["normal"], (p - (1, 2, 3)) / 0.5)


def test_sphere_miss_and_tangent():
    s = scene_of(T.Object(shape=T.Sphere(center=(0, 0, 0), radius=1.0)))
    assert hit(s, (1.0001, 0, 5), (0, 0, -1))["t"] == np.inf
    assert hit(s, (0, 0, 5), (0, 0, 1))["t"] == np.inf          # sphere behind the ray
    assert hit(s, (0.9999, 0, 5), (0, 0, -1))["t"] < np.inf


def test_ray_starting_inside_sphere_hits_far_side():
    s = scene_of(T.Object(shape=T.Sphere(center=(0, 0, 0), radius=2.0)))
    h = hit(s, (0, 0, 0.5), (0, 0, 1))
    assert h["t"] == pytest.approx(1.5, abs=1e-12)
    assert np.allclose(h["normal"], (0, 0, 1))  # the outward normal, as the shape defines it


def test_sphere_tmin_tmax_select_root():
    s = scene_of(T.Object(shape=T.Sphere(center=(0, 0, 0), radius=1.0)))
    assert hit(s, (0, 0, 5), (0, 0, -1), tmin=4.5)["t"] == pytest.approx(6.0)
    assert hit(s, (0, 0, 5), (0, 0, -1), tmax=3.9)["t"] == np.inf


def test_small_distant_sphere_is_precise():
    # radius / distance = 1e-10: the naive discriminant b^2 - c cancels completely
    r, L = 1e-3, 1e7
    s = scene_of(T.Object(shape=T.Sphere(center=(0, 0, 0), radius=r)))
    h = hit(s, (0, 0, L), (0, 0, -1))
    assert h["t"] == pytest.approx(L - r, rel=1e-15, abs=1e-8)
    assert hit(s, (0.5 * r, 0, L), (0, 0, -1))["t"] < np.inf
    assert hit(s, (1.01 * r, 0, L), (0, 0, -1))["t"] == np.inf


# ---------------------------------------------------------------- triangles (Möller–Trumbore)

TRI = [[(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]]


def quad_scene(**kw):
    return scene_of(T.Object(shape=T.Mesh(data=G.quads(TRI), smooth=False), **kw))


def test_triangle_hit_distance_normal_and_barycentrics():
    m = T.TriangleMesh(positions=np.array([(0, 0, 0), (2, 0, 0), (0, 2, 0)], np.float32),
                       faces=np.array([(0, 1, 2)], np.uint32))
    s = scene_of(T.Object(shape=T.Mesh(data=m, smooth=False)))
    h = hit(s, (0.5, 0.25, 3), (0, 0, -1))
    assert h["t"] == pytest.approx(3.0, abs=1e-12)
    assert np.allclose(h["normal"], (0, 0, 1))
    # without texture coordinates uv are the barycentrics (b1, b2) of vertices 1 and 2
    assert np.allclose(h["uv"], (0.25, 0.125))
    assert h["prim"] == 0


def test_triangle_miss_outside_and_parallel():
    s = quad_scene()
    assert hit(s, (1.5, 0.5, 1), (0, 0, -1))["t"] == np.inf
    assert hit(s, (-0.5, 0.5, 0), (1, 0, 0))["t"] == np.inf     # parallel in the plane
    assert hit(s, (0.5, 0.5, 1), (1, 0, 0))["t"] == np.inf      # parallel above
    assert hit(s, (0.5, 0.5, -1), (0, 0, -1))["t"] == np.inf    # behind


def test_triangle_tmin_tmax():
    s = quad_scene()
    assert hit(s, (0.5, 0.5, 1), (0, 0, -1), tmax=0.99)["t"] == np.inf
    assert hit(s, (0.5, 0.5, 1), (0, 0, -1), tmin=1.01)["t"] == np.inf


def test_smooth_normals_interpolate():
    pos = np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0)], np.float32)
    nrm = np.array([(0, 0, 1), (1, 0, 1), (0, 1, 1)], np.float32)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    m = T.TriangleMesh(positions=pos, faces=np.array([(0, 1, 2)], np.uint32), normals=nrm)
    s = scene_of(T.Object(shape=T.Mesh(data=m, smooth=True)))
    h = hit(s, (0.25, 0.25, 1), (0, 0, -1))
    n = 0.5 * nrm[0] + 0.25 * nrm[1] + 0.25 * nrm[2]
    assert np.allclose(h["normal"], n / np.linalg.norm(n), atol=1e-6)
    flat = scene_of(T.Object(shape=T.Mesh(data=m, smooth=False)))
    assert np.allclose(hit(flat, (0.25, 0.25, 1), (0, 0, -1))["normal"], (0, 0, 1))


def test_instance_transform_moves_mesh_and_keeps_t():
    # scale by 2 and translate by (10, 0, 0): the quad covers [10, 12]^2 at z = 0
    M = (2, 0, 0, 10, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1)
    s = quad_scene(transform=M)
    h = hit(s, (11.5, 1.5, 4), (0, 0, -1))
    assert h["t"] == pytest.approx(4.0, abs=1e-12)
    assert hit(s, (0.5, 0.5, 4), (0, 0, -1))["t"] == np.inf
    # rotated 90 degrees about X: the quad now stands in the XZ plane, normal -Y
    R = (1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1)
    s = quad_scene(transform=R)
    h = hit(s, (0.5, -3, 0.5), (0, 1, 0))
    assert h["t"] == pytest.approx(3.0)
    assert abs(h["normal"][1]) == pytest.approx(1.0)


def brute_force(tris: np.ndarray, o: np.ndarray, d: np.ndarray):
    """Closest Möller–Trumbore hit of each ray against every triangle, in numpy float64."""
    n = len(tris) // 3
    p0, p1, p2 = (tris.reshape(n, 3, 3)[:, i].astype(float) for i in range(3))
    e1, e2 = p1 - p0, p2 - p0
    best_t, best_p = np.full(len(o), np.inf), np.full(len(o), -1)
    for i in range(len(o)):
        pv = np.cross(d[i], e2)
        det = np.einsum("ij,ij->i", e1, pv)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1 / det
            tv = o[i] - p0
            u = np.einsum("ij,ij->i", tv, pv) * inv
            qv = np.cross(tv, e1)
            v = (qv @ d[i]) * inv
            t = np.einsum("ij,ij->i", e2, qv) * inv
        ok = (det != 0) & (u >= 0) & (u <= 1) & (v >= 0) & (u + v <= 1) & (t > 0)
        if ok.any():
            best_t[i] = t[ok].min()
            best_p[i] = np.flatnonzero(ok)[np.argmin(t[ok])]
    return best_t, best_p


def soup_scene(tris: np.ndarray, intersection: str = "watertight"):
    n = len(tris) // 3
    m = T.TriangleMesh(positions=tris, faces=np.arange(3 * n, dtype=np.uint32).reshape(-1, 3))
    return scene_of(T.Object(shape=T.Mesh(data=m, smooth=False, intersection=intersection)))


def test_bvh_agrees_with_brute_force(rng):
    n = 3000
    centers = rng.uniform(-5, 5, (n, 1, 3))
    tris = (centers + rng.normal(0, 0.3, (n, 3, 3))).reshape(-1, 3).astype(np.float32)
    k = 400
    o = rng.uniform(-8, 8, (k, 3))
    d = rng.normal(size=(k, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    got = tracer.intersect(soup_scene(tris), o, d)
    best_t, best_p = brute_force(tris, o, d)
    assert np.isfinite(best_t).sum() > 100
    for i in range(k):
        assert got["t"][i] == pytest.approx(best_t[i], rel=1e-12), i
        assert got["prim"][i] == best_p[i], i


def test_a_bvh_built_on_threads_agrees_with_brute_force(rng):
    """A mesh large enough that bvh.c builds subtrees on threads of their own (where a core is
    idle and both sides of a split hold TR_BVH_THREAD_MIN = 16384 triangles or more): every
    ray's closest hit is the brute-force one, so no subtree was lost or overwritten by another's."""
    n = 300_000
    centers = rng.uniform(-50, 50, (n, 1, 3))
    tris = (centers + rng.normal(0, 0.5, (n, 3, 3))).reshape(-1, 3).astype(np.float32)
    k = 48
    o = rng.uniform(-60, 60, (k, 3))
    d = rng.uniform(-30, 30, (k, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    got = tracer.intersect(soup_scene(tris), o, d)
    best_t, best_p = brute_force(tris, o, d)
    assert np.isfinite(best_t).sum() > k // 2
    np.testing.assert_allclose(got["t"], best_t, rtol=1e-12)
    np.testing.assert_array_equal(got["prim"], best_p)


@pytest.mark.parametrize("offset, size", [(0.1, 1e-3), (3.7e4, 0.5)])
def test_bvh_float_slabs_never_lose_a_hit(rng, offset, size):
    """The BVH's slab test runs in float; it must never cull a box the double-precision ray
    hits.  Flat boxes (triangles in the planes z = offset + k/7, none of them a float), rays
    from far away aimed just inside the triangles' corners and edges (a few float ulps inside
    their boxes, far from the triangle test's own rounding), axis-parallel rays (1/d = inf)
    with origins on box planes: every hit the brute force finds, the BVH finds."""
    n = 400
    z = (offset + rng.integers(0, 8, n) / 7.0)[:, None]
    base = rng.uniform(-1, 1, (n, 1, 2)) * 0.5 + offset
    xy = base + rng.uniform(-size, size, (n, 3, 2))
    tris64 = np.concatenate([xy, np.repeat(z[:, :, None], 3, 1)], axis=2)
    tris = tris64.reshape(-1, 3).astype(np.float32)
    T3 = tris.astype(float).reshape(n, 3, 3)
    k = 300
    pick = rng.integers(0, n, k)
    eps = 1e-6
    w = rng.dirichlet([1, 1, 1], k)
    w[: k // 3] = np.eye(3)[rng.integers(0, 3, k // 3)] * (1 - 3 * eps) + eps   # corners
    edge = slice(k // 3, 2 * k // 3)
    w[edge, 2] = eps                                                            # edges
    w[edge, :2] *= (1 - eps) / w[edge, :2].sum(1, keepdims=True)
    target = np.einsum("kj,kjc->kc", w, T3[pick])
    d = rng.normal(size=(k, 3))
    d[:, 2] = -np.abs(d[:, 2]) - 0.05
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = target - d * rng.uniform(1.0, 50.0, (k, 1))
    # axis-parallel rays straight down just inside a corner: x and y on (or next to) box planes
    o2 = target[: k // 3] + np.array([0, 0, 2.0])
    o2[::2, :2] = T3[pick[: k // 3:2], 0, :2]            # exactly on a vertex: on two box planes
    d2 = np.repeat([[0.0, 0.0, -1.0]], len(o2), 0)
    o, d = np.concatenate([o, o2]), np.concatenate([d, d2])
    got = tracer.intersect(soup_scene(tris), o, d)
    best_t, best_p = brute_force(tris, o, d)
    inside = np.isfinite(best_t)
    assert inside.sum() > k
    lost = inside & ~np.isfinite(got["t"])
    assert not lost.any(), f"{lost.sum()} hits lost, first rays {np.flatnonzero(lost)[:5]}"
    np.testing.assert_allclose(got["t"][inside], best_t[inside], rtol=1e-9)


def test_occlusion_query(rng):
    s = scene_of(T.Object(shape=T.Sphere(center=(0, 0, 0), radius=1.0)))
    o = np.array([(0, 0, 5), (3, 0, 5), (0, 0, 5)], float)
    d = np.array([(0, 0, -1), (0, 0, -1), (0, 0, -1)], float)
    assert list(tracer.occluded(s, o, d)) == [True, False, True]
    assert list(tracer.occluded(s, o, d, tmax=3.9)) == [False, False, False]


def test_million_triangle_mesh_loads_and_renders():
    knot = G.knot_for_triangles(1_000_000)
    assert len(knot.faces) >= 1_000_000
    s = scene_of(T.Object(shape=T.Mesh(data=knot)), lights=[T.PointLight(position=(0, -3, 3), intensity=9)],
                 camera=T.PerspectiveCamera(position=(0, -4, 2), look_at=(0, 0, 0), fov=40))
    c = tracer.compile_scene(s)
    assert c.stats()["triangles"] == len(knot.faces)
    r = tracer.render(c, width=64, height=48, spp=1)
    assert np.isfinite(r.image).all() and r.image.max() > 0.05


def test_world_mesh_flattening_agrees_with_per_mesh_bvhs(rng):
    """Mesh objects that are the only users of their mesh go into one world-space BVH (their
    vertices rounded to float in the world); the hits agree with the per-mesh BVHs under a
    top-level tree to that rounding.  Instanced meshes and Möller–Trumbore meshes keep their own
    BVH."""
    def rot(axis, deg, scale, move):
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        R = {"x": [[1, 0, 0], [0, c, -s], [0, s, c]], "z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[axis]
        M = np.eye(4)
        M[:3, :3] = np.array(R) * scale
        M[:3, 3] = move
        return tuple(M.ravel())
    knot = G.knot_for_triangles(2000)
    sphere = G.icosphere(2)
    shared = G.icosphere(1)
    objects = [T.Object(shape=T.Mesh(data=knot), transform=rot("x", 30, 0.5, (0, 0, 0))),
               T.Object(shape=T.Mesh(data=sphere, smooth=False), transform=rot("z", 10, 0.3, (1.2, 0.2, 0.1))),
               T.Object(shape=T.Mesh(data=shared), transform=rot("z", 0, 0.2, (-1.2, 0, 0))),
               T.Object(shape=T.Mesh(data=shared), transform=rot("z", 45, 0.2, (-1.2, 0.6, 0))),
               T.Object(shape=T.Mesh(data=G.icosphere(1), intersection="moller_trumbore"),
                        transform=rot("z", 0, 0.2, (0, 1.2, 0))),
               T.Object(shape=T.Mesh(data=G.icosphere(1)), transform=rot("z", 0, 0.1, (0, -1.2, 0.5)),
                        material=T.DiffuseMaterial(), emitter=T.AreaEmitter(radiance=(1, 1, 1)))]
    scene = T.Scene(objects=objects)
    flat = tracer.compile_scene(scene)
    split = tracer.compile_scene(scene, flatten=False)
    st = flat.stats()
    emitter = objects[5].shape.data
    assert st["world_triangles"] == len(knot.faces) + len(sphere.faces) + len(emitter.faces)
    assert st["world_objects"] == 3 and st["bounded_objects"] == 3 and not st["top_level_bvh"]
    assert split.stats()["world_triangles"] == 0 and split.stats()["top_level_bvh"]
    # only the meshes an object walks on its own get a BVH (the shared one and the Möller–Trumbore
    # one); the flattened ones live in the world mesh's alone
    assert st["mesh_bvhs"] == 2 and split.stats()["mesh_bvhs"] == st["meshes"] == 5
    o = rng.normal(size=(20000, 3))
    o *= 4 / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.uniform(-1.4, 1.4, (20000, 3)) * (1, 1, 0.5) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    a, b = tracer.intersect(flat, o, d, detail=True), tracer.intersect(split, o, d, detail=True)
    hit = np.isfinite(b["t"])
    assert hit.sum() > 3000 and set(np.unique(b["object"][hit])) == set(range(6))
    same = (a["object"] == b["object"]) & (a["prim"] == b["prim"])
    assert same[hit].mean() > 0.999                   # rays through edges may pick the neighbour
    both = hit & same
    np.testing.assert_allclose(a["t"][both], b["t"][both], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(a["p"][both], b["p"][both], atol=1e-5)
    assert (np.einsum("ij,ij->i", a["ng"][both], b["ng"][both]) > 1 - 1e-6).all()
    np.testing.assert_allclose(a["uv"][both], b["uv"][both], atol=1e-4)
    assert (np.isfinite(a["t"]) == hit).mean() > 0.999


def test_a_lone_small_mesh_is_flattened_and_a_lone_big_one_keeps_its_own_space(rng):
    """A scene's only mesh goes into the world mesh up to 65536 triangles (shape.c, mark_flat):
    the hits agree with its object-space BVH to the rounding of its world vertices; a bigger
    lone mesh stays in object space."""
    M = (0.5, 0, 0, 0.2, 0, 0.4, -0.3, 0, 0, 0.3, 0.4, 0.1, 0, 0, 0, 1)
    small = T.Scene(objects=[T.Object(shape=T.Mesh(data=G.knot_for_triangles(4000)), transform=M),
                             T.Object(shape=T.Sphere(center=(1.5, 0, 0), radius=0.3))])
    flat, split = tracer.compile_scene(small), tracer.compile_scene(small, flatten=False)
    assert flat.stats()["world_objects"] == 1 and split.stats()["world_objects"] == 0
    o = rng.normal(size=(20000, 3))
    o *= 4 / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.uniform(-1, 1, (20000, 3)) * (1.5, 0.5, 0.5) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    a, b = tracer.intersect(flat, o, d, detail=True), tracer.intersect(split, o, d, detail=True)
    hit = np.isfinite(b["t"])
    assert hit.sum() > 3000 and set(np.unique(b["object"][hit])) == {0, 1}
    same = (a["object"] == b["object"]) & (a["prim"] == b["prim"])
    assert same[hit].mean() > 0.999
    np.testing.assert_allclose(a["t"][hit & same], b["t"][hit & same], rtol=1e-5, atol=1e-6)
    big = T.Scene(objects=[T.Object(shape=T.Mesh(data=G.knot_for_triangles(70000)))])
    st = tracer.compile_scene(big).stats()
    assert st["world_objects"] == 0 and st["bounded_objects"] == 1


def test_spheres_whose_material_reads_no_uv_skip_it_and_change_nothing(rng):
    """A sphere whose material and emission read no texture coordinates or tangents skips their
    atan2 and acos at its hits (tr_object.uv); a checker, an anisotropic lobe, a blend weight
    texture or a mask's opacity texture keeps them.  The render is bit-identical to computing them
    everywhere, and `intersect` returns the same uv either way."""
    checker = T.CheckerTexture(scale=(8, 4))
    diffuse = T.DiffuseMaterial()
    mats = [diffuse,
            T.DiffuseMaterial(reflectance=checker),
            T.RoughConductorMaterial(alpha=0.1, alpha_v=0.3),
            T.BlendMaterial(weight=checker, a=diffuse, b=T.ConductorMaterial()),
            T.BlendMaterial(weight=0.3, a=diffuse, b=T.RoughConductorMaterial(alpha=0.2)),
            diffuse]
    objects = [T.Object(shape=T.Sphere(center=(1.1 * i - 2.75, 0, 0), radius=0.5), material=m)
               for i, m in enumerate(mats)]
    objects[-1] = T.Object(shape=objects[-1].shape, material=T.MaskMaterial(opacity=checker, material=diffuse))
    objects.append(T.Object(shape=T.Sphere(center=(0, 0, 3), radius=0.5), material=diffuse,
                            emitter=T.AreaEmitter(radiance=(5, 5, 5))))
    scene = T.Scene(objects=objects, camera=T.PerspectiveCamera(position=(0, -6, 1), look_at=(0, 0, 0), fov=60))
    skip, full = tracer.compile_scene(scene), tracer.compile_scene(scene, skip_uv=False)
    # the plain diffuse sphere, the untextured blend and the emitter skip it
    assert skip.stats()["uv_skipped"] == 3 and full.stats()["uv_skipped"] == 0
    o = rng.uniform(-4, 4, (6000, 3))
    d = rng.uniform(-0.6, 0.6, (6000, 3)) * (4, 1, 1) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    a, b = tracer.intersect(skip, o, d), tracer.intersect(full, o, d)
    assert len(set(np.unique(a["object"])) - {-1}) == len(objects)
    assert (a["uv"][a["object"] == 0] != 0).all(axis=1).mean() > 0.99  # the skipped sphere still answers uv
    for k in ("t", "object", "uv", "normal"):
        np.testing.assert_array_equal(a[k], b[k])
    img = lambda c: tracer.render(c, width=48, height=24, spp=4, integrator="path", threads=1).image
    a_img = img(skip)
    assert a_img.max() > 0
    np.testing.assert_array_equal(a_img, img(full))


def test_a_handful_of_objects_tested_directly_hit_as_the_top_level_tree_does(rng):
    """Four or fewer bounded objects skip the top-level BVH (each is tested one by one); the
    hits are the same ones, bit for bit, as walking the tree."""
    objects = [T.Object(shape=T.Sphere(center=(x, 0, 0), radius=0.4)) for x in (-1.0, 0.0, 1.0)]
    objects.append(T.Object(shape=T.Mesh(data=G.icosphere(2)), transform=(0.3, 0, 0, 0, 0, 0.3, 0, 1, 0, 0, 0.3, 0, 0, 0, 0, 1)))
    scene = T.Scene(objects=objects)
    # flatten=False: the lone mesh stays a bounded object (flattened, it would leave the list)
    direct, tree = tracer.compile_scene(scene, flatten=False), tracer.compile_scene(scene, flatten=False, direct_limit=0)
    assert not direct.stats()["top_level_bvh"] and tree.stats()["top_level_bvh"]
    assert direct.stats()["bounded_objects"] == 4
    o = rng.uniform(-3, 3, (5000, 3))
    d = rng.uniform(-1, 1, (5000, 3)) * (1.5, 0.6, 0.5) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    a, b = tracer.intersect(direct, o, d), tracer.intersect(tree, o, d)
    assert np.isfinite(a["t"]).sum() > 1000
    for k in ("t", "object", "prim", "uv", "normal"):
        np.testing.assert_array_equal(a[k], b[k])
    np.testing.assert_array_equal(tracer.occluded(direct, o, d), tracer.occluded(tree, o, d))


@pytest.mark.parametrize("flatten, direct_limit", [(True, 4), (False, 8), (True, 0), (False, 0)])
def test_batch_queries_walk_rays_side_by_side_with_the_same_hits_bit_for_bit(rng, flatten, direct_limit):
    """tracer.intersect and tracer.occluded with interleave=True walk up to eight rays through a mesh
    BVH side by side (bvh_traverse.h, tr_bvh_traverse_many); every ray must take the steps it takes
    alone, so every output is the same bits as the one-at-a-time walk (the default): through a plane (unbounded), the world mesh,
    bounded objects tested directly or under the top-level tree, an instanced mesh, a
    Möller-Trumbore mesh and a light (a transparent emitter, which casts no shadow), with finite tmin and tmax, and batch
    sizes that are not multiples of the batch (64) or of the lanes (8), and runs of rays from one
    origin (which walk one at a time) beside rays from many."""
    shared = G.icosphere(2)
    def move(x, y, z, s=0.4):
        return (s, 0, 0, x, 0, s, 0, y, 0, 0, s, z, 0, 0, 0, 1)
    objects = [T.Object(shape=T.Plane(point=(0, 0, -1.0), normal=(0, 0, 1))),
               T.Object(shape=T.Mesh(data=G.knot_for_triangles(4000)), transform=move(0, 0, 0, 0.6)),
               T.Object(shape=T.Mesh(data=G.icosphere(3), smooth=False), transform=move(1.3, 0.2, 0.1)),
               T.Object(shape=T.Mesh(data=shared), transform=move(-1.3, 0, 0)),
               T.Object(shape=T.Mesh(data=shared), transform=move(-1.3, 0.9, 0)),
               T.Object(shape=T.Mesh(data=G.icosphere(2), intersection="moller_trumbore"), transform=move(0, 1.3, 0)),
               T.Object(shape=T.Sphere(center=(0, -1.3, 0.2), radius=0.35)),
               T.Object(shape=T.Mesh(data=G.icosphere(1)), transform=move(0.3, -0.4, 1.1, 0.3),
                        material=T.DiffuseMaterial(), emitter=T.AreaEmitter(radiance=(1, 1, 1), transparent=True))]
    c = tracer.compile_scene(T.Scene(objects=objects), flatten=flatten, direct_limit=direct_limit)
    assert c.stats()["top_level_bvh"] == (direct_limit == 0)
    assert (c.stats()["world_objects"] > 0) == flatten
    for n in (1, 7, 63, 64, 65, 5000, 300):
        o = rng.normal(size=(n, 3))
        o *= 4 / np.linalg.norm(o, axis=1, keepdims=True)
        if n == 300:                     # runs of rays from one origin walk one at a time
            o[:200] = o[0]
        d = rng.uniform(-1.5, 1.5, (n, 3)) - o
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        for tmin, tmax in ((0.0, np.inf), (2.5, 4.5)):
            a = tracer.intersect(c, o, d, tmin, tmax, detail=True, interleave=True)
            b = tracer.intersect(c, o, d, tmin, tmax, detail=True)   # one at a time, the default
            if n == 5000 and tmin == 0.0:
                closest = b
                hit = np.isfinite(b["t"])
                assert hit.sum() > 1000 and len(np.unique(b["object"][hit])) >= 6
            for k in b:
                np.testing.assert_array_equal(a[k], b[k], err_msg=f"{k}, {n} rays, t in ({tmin}, {tmax})")
            occ = tracer.occluded(c, o, d, tmin, tmax, interleave=True)
            np.testing.assert_array_equal(occ, tracer.occluded(c, o, d, tmin, tmax))
        if n == 5000:
            # the emitter stops closest-hit rays but not shadow rays: up to just past its hit,
            # nothing occludes them
            emit = np.flatnonzero(closest["object"] == 7)[:40]
            assert len(emit) > 20
            for i in emit:
                for il in (True, False):
                    assert not tracer.occluded(c, o[i:i + 1], d[i:i + 1], 0.0, closest["t"][i] * (1 + 1e-9),
                                               interleave=il)[0]
                assert tracer.occluded(c, o[i:i + 1], d[i:i + 1], interleave=True)[0] == tracer.occluded(c, o[i:i + 1], d[i:i + 1])[0]


def test_world_mesh_with_identity_transforms_hits_bit_for_bit_as_per_mesh_bvhs(rng):
    """With identity transforms the world mesh's rounded world vertices are the object-space ones,
    so one world BVH over both meshes and the per-mesh BVHs under a top-level tree run the same
    watertight test on the same floats: the hits must be the same to the bit, on rays aimed within
    a few ulps of vertices and edges, near and far from the origin, where a hole or a double hit
    from the traversal's conservative float slabs would show."""
    knot = G.knot_for_triangles(3000, radius=1.0, tube=0.3)
    ico = G.icosphere(3)
    pos = ico.positions * 0.7 + np.array([2.5, 0.0, 0.0], np.float32)
    ico = type(ico)(positions=pos.astype(np.float32), faces=ico.faces)
    scene = T.Scene(objects=[T.Object(shape=T.Mesh(data=knot, smooth=False)),
                             T.Object(shape=T.Mesh(data=ico, smooth=False))])
    flat, split = tracer.compile_scene(scene), tracer.compile_scene(scene, flatten=False)
    assert flat.stats()["world_objects"] == 2 and split.stats()["world_objects"] == 0
    P = np.concatenate([knot.positions, ico.positions]).astype(np.float64)
    F = np.concatenate([knot.faces, ico.faces + len(knot.positions)])
    n = 40000
    tri = F[rng.integers(0, len(F), n)]
    w = rng.uniform(0, 1, (n, 3))
    w[: n // 3, 1:] = 0.0                                # vertices
    w[n // 3: 2 * n // 3, 2] = 0.0                       # edges
    w /= w.sum(1, keepdims=True)
    target = np.einsum("ij,ijk->ik", w, P[tri])
    target *= 1 + rng.choice([-1, 1], (n, 1)) * rng.integers(0, 4, (n, 1)) * 2.0 ** -24
    for dist in (4.0, 300.0, 2e4):
        o = rng.normal(size=(n, 3))
        o *= dist / np.linalg.norm(o, axis=1, keepdims=True)
        d = target - o
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        a, b = tracer.intersect(flat, o, d), tracer.intersect(split, o, d)
        hit = np.isfinite(b["t"])
        assert hit.mean() > 0.5
        np.testing.assert_array_equal(np.isfinite(a["t"]), hit)
        np.testing.assert_array_equal(a["t"][hit], b["t"][hit])


def test_rays_that_are_not_rays_get_a_clear_error():
    """The query API refuses non-finite or out-of-range components and zero directions, naming the
    first such ray, instead of answering for a ray that is not one."""
    s = scene_of(T.Object(shape=T.Sphere(center=(0, 0, 0), radius=1.0)))
    o = np.array([(0, 0, 5.0)] * 4)
    d = np.array([(0, 0, -1.0)] * 4)
    for arr, name in ((o, "origins"), (d, "directions")):
        for bad in (np.nan, np.inf, -np.inf, 2 * tracer.RAY_LIMIT):
            a = arr.copy()
            a[2, 1] = bad
            args = (a, d) if name == "origins" else (o, a)
            for query in (tracer.intersect, tracer.occluded):
                with pytest.raises(ValueError, match=rf"{name}\[2\]"):
                    query(s, *args)
    dz = d.copy()
    dz[3] = 0.0
    with pytest.raises(ValueError, match=r"directions\[3\] is zero"):
        tracer.intersect(s, o, dz)
    # at the limit: accepted, and answered
    far = np.array([(0, 0, tracer.RAY_LIMIT)])
    assert tracer.intersect(s, far, np.array([(0, 0, -1.0)]))["t"][0] == pytest.approx(tracer.RAY_LIMIT - 1, rel=1e-12)


@pytest.mark.parametrize("flatten", [True, False])
def test_the_core_walks_no_bvh_with_a_ray_that_is_not_one(rng, flatten):
    """Below the API's check, the C core must survive any ray: a NaN or infinite direction taken
    through an instance's transform turned its slab distances to NaN, which made an empty slot of
    a node look hit and sent the walk to child index -1 (a crash).  Such rays now hit no BVH, one
    at a time and side by side; the finite rays beside them hit as before."""
    from tracer import _core
    def move(x, s):
        return (s, 0, 0, x, 0, s, 0, 0, 0, 0, s, 0, 0, 0, 0, 1)
    objects = [T.Object(shape=T.Mesh(data=G.knot_for_triangles(3000)), transform=move(0, 0.8)),
               T.Object(shape=T.Mesh(data=G.icosphere(2)), transform=move(1.5, 0.3)),
               T.Object(shape=T.Mesh(data=G.icosphere(1)), transform=move(-1.5, 0.3))]
    c = tracer.compile_scene(T.Scene(objects=objects), flatten=flatten)
    n = 600
    o = rng.normal(size=(n, 3)) * 3
    d = -o + rng.normal(size=(n, 3)) * 0.3
    bad = np.zeros(n, bool)
    values = [np.nan, np.inf, -np.inf, 1e300, -1e300, 1e46]
    for k in range(0, n, 5):
        (o if k % 2 else d)[k, k % 3] = values[(k // 5) % len(values)]
        bad[k] = True
    good = tracer.intersect(c, o[~bad], d[~bad])
    for il in (1, 0):
        t, obj, prim = np.empty(n), np.empty(n, np.int32), np.empty(n, np.int32)
        _core.intersect(c.handle, o, d, 0.0, np.inf, t, obj, prim, np.empty((n, 2)), np.empty((n, 3)), None, None,
                        None, il)
        occ = np.zeros(n, np.uint8)
        _core.occluded(c.handle, o, d, 0.0, np.inf, occ, il)
        nonfinite = bad & ~(np.isfinite(o).all(1) & np.isfinite(d).all(1))
        assert not np.isfinite(t[nonfinite]).any() and not occ[nonfinite].any()
        np.testing.assert_array_equal(t[~bad], good["t"])
        np.testing.assert_array_equal(prim[~bad], good["prim"])
        assert np.isfinite(good["t"]).sum() > 100


@pytest.mark.parametrize("method", ["watertight", "moller_trumbore"])
def test_triangle_tests_have_no_absolute_epsilon(method):
    # a triangle of size 1e-8 .. 1e8 (its determinant scales with its area) is hit at its centroid, with t
    # to rounding, by both tests: an absolute epsilon on the determinant would lose the small ones
    for scale in (1e-8, 1e-4, 1.0, 1e4, 1e8):
        tri = scale * np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], np.float32)
        mesh = T.TriangleMesh(positions=tri, faces=np.array([(0, 1, 2)], np.uint32))
        sc = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Mesh(data=mesh, intersection=method))]))
        c = tri.astype(np.float64).mean(axis=0)
        r = tracer.intersect(sc, np.array([c + (0, 0, 2 * scale)]), np.array([(0.0, 0.0, -1.0)]))
        assert np.isfinite(r["t"][0]), f"{method} misses a triangle of size {scale:g}"
        assert abs(r["t"][0] - 2 * scale) <= 1e-12 * scale
