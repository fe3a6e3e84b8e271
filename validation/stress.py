"""Numerical stability stress suite: python -m validation stress [--quick] [--out out/stress]

Each test prints its figure and its pass criterion and records both in
out/stress/summary.json and out/stress/summary.md; the command exits non-zero when a
test fails.  Several tests also measure the failure that a safeguard prevents by turning
the safeguard off (Möller–Trumbore instead of the watertight test, no spawn offset, no
Lipschitz correction, no interpolation, the classic sphere discriminant), so the table
shows what each one buys.  The recipes follow shared/research/validation-and-robustness.md
section 6 (pbrt-v4's Triangle.Watertight and Reintersect tests, Ray Tracing Gems ch. 6 and 7).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

import tracer
from tracer import _core
from tracer import sdf as S
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G


@dataclass
class Result:
    test: str
    figure: str
    criterion: str
    passed: bool
    safeguard: str = ""    # what the figure looks like with the safeguard off, when measured


TESTS: list[tuple[str, Callable[[bool], list[Result]]]] = []


def stress(name: str):
    def deco(fn):
        TESTS.append((name, fn))
        return fn
    return deco


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def mesh_scene(mesh: T.TriangleMesh, intersection: str = "watertight", transform=T.IDENTITY) -> tracer.CompiledScene:
    return tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Mesh(data=mesh, smooth=False,
                                                                      intersection=intersection),
                                                          transform=transform)]))


def uv_sphere(n: int, rng: np.random.Generator) -> T.TriangleMesh:
    """A closed n x n UV sphere with vertex radii 1 + 5 U (pbrt's watertight recipe)."""
    th = np.linspace(0, np.pi, n + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, n, endpoint=False)
    tt, pp = np.meshgrid(th, ph, indexing="ij")
    ring = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], -1).reshape(-1, 3)
    pts = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    pts *= (1 + 5 * rng.random(len(pts)))[:, None]
    faces = []
    rows = n - 1
    idx = lambda r, c: 1 + r * n + (c % n)
    for c in range(n):
        faces.append((0, idx(0, c), idx(0, c + 1)))
        faces.append((len(pts) - 1, idx(rows - 1, c + 1), idx(rows - 1, c)))
    for r in range(rows - 1):
        for c in range(n):
            faces.append((idx(r, c), idx(r + 1, c), idx(r + 1, c + 1)))
            faces.append((idx(r, c), idx(r + 1, c + 1), idx(r, c + 1)))
    return T.TriangleMesh(positions=pts.astype(np.float32), faces=np.array(faces, np.uint32))


# --------------------------------------------------------------------------- 1. watertight

@stress("watertight closed mesh")
def t_watertight(quick: bool) -> list[Result]:
    rng = np.random.default_rng(1)
    out = []
    for n in ((16, 64) if quick else (16, 256)):
        mesh = uv_sphere(n, rng)
        nrays = 100_000 if quick else 1_000_000
        pos = mesh.positions.astype(np.float64)
        f = mesh.faces
        # targets: vertices and midpoints of shared edges, exactly
        edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        k = rng.integers(0, 2, nrays)
        tv = pos[rng.integers(0, len(pos), nrays)]
        e = edges[rng.integers(0, len(edges), nrays)]
        te = 0.5 * (pos[e[:, 0]] + pos[e[:, 1]])
        target = np.where(k[:, None] == 0, tv, te)
        o = rng.normal(size=(nrays, 3))
        o = 0.5 * unit(o) * rng.random((nrays, 1))
        d = target - o
        leaks = {}
        for method in ("watertight", "moller_trumbore"):
            r = tracer.intersect(mesh_scene(mesh, method), o, d)
            leaks[method] = int(np.isinf(r["t"]).sum())
        out.append(Result(f"watertight closed mesh ({n}x{n} sphere)",
                          f"{leaks['watertight']} of {nrays} rays aimed at vertices and shared edges leak",
                          "0 leaked rays", leaks["watertight"] == 0,
                          f"Möller–Trumbore: {leaks['moller_trumbore']} leak ({leaks['moller_trumbore'] / nrays:.1e})"))
    return out


# --------------------------------------------------------------------------- 2. re-intersection

def reintersect_scene(tri: np.ndarray, centre: np.ndarray, flat: bool) -> tracer.CompiledScene:
    """One triangle.  flat: placed by a translation and flattened into the world mesh (its
    vertices rounded to float in the world, even where the triangle is too small for its distance
    from the origin for the precision rule to flatten it; a degenerate second mesh makes two
    objects qualify)."""
    if not flat:
        mesh = T.TriangleMesh(positions=tri.astype(np.float32), faces=np.array([(0, 1, 2)], np.uint32))
        return mesh_scene(mesh)
    local = T.TriangleMesh(positions=(tri - centre).astype(np.float32), faces=np.array([(0, 1, 2)], np.uint32))
    dummy = T.TriangleMesh(positions=np.zeros((3, 3), np.float32), faces=np.array([(0, 1, 2)], np.uint32))
    move = (1, 0, 0, centre[0], 0, 1, 0, centre[1], 0, 0, 1, centre[2], 0, 0, 0, 1)
    sc = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Mesh(data=local, smooth=False), transform=move),
                                               T.Object(shape=T.Mesh(data=dummy, smooth=False))]),
                             flatten="always")
    assert sc.stats()["world_triangles"] == 2
    return sc


@stress("self re-intersection")
def t_reintersect(quick: bool) -> list[Result]:
    out = []
    for flat in (False, True):
        rng = np.random.default_rng(2)
        ntri = 200 if quick else 1000
        nspawn = 100 if quick else 1000
        self_hits = no_offset_hits = total = spawned = 0
        for _ in range(ntri):
            scale = 10 ** rng.uniform(-8, 8)
            centre = (10 ** rng.uniform(-8, 8)) * unit(rng.normal(size=3))
            tri = centre + scale * rng.normal(size=(3, 3))
            sc = reintersect_scene(tri, centre, flat)
            # a point on the triangle, reached by a ray from a random origin
            b = rng.dirichlet([1, 1, 1])
            target = b @ tri.astype(np.float32).astype(np.float64)
            origin = target + 10 ** rng.uniform(-8, 8) * unit(rng.normal(size=3))
            h = tracer.intersect(sc, origin[None], (target - origin)[None], detail=True)
            if not np.isfinite(h["t"][0]):
                continue
            dirs = unit(rng.normal(size=(nspawn, 3)))
            p = np.repeat(h["p"], nspawn, 0)
            ng = np.repeat(h["ng"], nspawn, 0)
            err = np.repeat(h["err"], nspawn)
            o2 = tracer.spawn_origins(p, ng, dirs, err)
            r = tracer.intersect(sc, o2, dirs)
            self_hits += int(np.isfinite(r["t"]).sum())
            # spawn-to rays toward random points, stopping short of them; targets closer to the
            # surface's plane than the hit point's own error bound are left out (which side they
            # are on cannot be decided in floating point)
            q = p + dirs * (10 ** rng.uniform(-6, 6, (nspawn, 1)))
            decidable = np.abs(np.einsum("ij,ij->i", q - p, ng)) > 4 * err
            o3 = tracer.spawn_origins(p, ng, q - p, err)
            occ = tracer.occluded(sc, o3, q - o3, 0.0, 1.0 - 1e-9)
            self_hits += int((occ & decidable).sum())
            total -= int((~decidable).sum())
            r0 = tracer.intersect(sc, p, dirs)          # no offset at all
            no_offset_hits += int(np.isfinite(r0["t"]).sum())
            total += 2 * nspawn
            spawned += nspawn
        where = "flattened into the world mesh" if flat else "in its own BVH"
        out.append(Result(f"self re-intersection (coordinates 1e-8..1e8), mesh {where}",
                          f"{self_hits} self hits in {total} spawned and spawn-to rays",
                          "0 self hits", self_hits == 0, f"without the offset: {no_offset_hits} of {spawned} re-hit"))
    return out


# --------------------------------------------------------------------------- 3. acne

@stress("shadow acne under grazing light")
def t_acne(quick: bool) -> list[Result]:
    out = []
    res = 48 if quick else 96
    for elev in (0.1, 1.0, 10.0):
        worst = 0
        for shift in (0.0, 1e2, 1e4, 1e6, 1e8):
            c = np.array([shift, shift, 0.0])
            scene = T.Scene(
                camera=T.PerspectiveCamera(position=tuple(c + (0, -4, 3)), look_at=tuple(c), fov=30),
                objects=[T.Object(shape=T.Plane(point=tuple(c)), material=T.PhongMaterial(color=(1, 1, 1)))],
                lights=[T.DirectionalLight(direction=(0, math.cos(math.radians(elev)), -math.sin(math.radians(elev))))],
                render=T.RenderSettings(width=res, height=res, spp=1))
            img = tracer.render(scene).image[..., 0]
            expect = math.sin(math.radians(elev))
            acne = int((np.abs(img - expect) > 1e-4 * expect).sum())
            worst = max(worst, acne)
        out.append(Result(f"shadow acne, light at {elev:g} deg, scene moved by 0..1e8",
                          f"{worst} acne pixels of {res * res} (worst translation)", "0 acne pixels", worst == 0))
    # the safeguard off: shadow rays from the exact hit points with no offset
    rng = np.random.default_rng(3)
    sc = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Mesh(data=G.icosphere(3), smooth=False))]))
    o = 3 * unit(rng.normal(size=(20000, 3)))
    h = tracer.intersect(sc, o, -o, detail=True)
    ok = np.isfinite(h["t"])
    l = unit(rng.normal(size=(ok.sum(), 3)))
    l = np.where((np.einsum("ij,ij->i", l, h["ng"][ok]) < 0)[:, None], -l, l)   # toward the light side
    raw = tracer.occluded(sc, h["p"][ok], l).sum()
    fixed = tracer.occluded(sc, tracer.spawn_origins(h["p"][ok], h["ng"][ok], l, h["err"][ok]), l).sum()
    out.append(Result("shadow rays leaving a mesh toward the light", f"{fixed} of {ok.sum()} self-shadowed",
                      "0 self-shadowed", fixed == 0, f"without the offset: {raw} self-shadowed"))
    return out


# --------------------------------------------------------------------------- 4. thin gaps

@stress("thin gaps")
def t_thin_gaps(quick: bool) -> list[Result]:
    red = T.PhongMaterial(color=(1, 0, 0), ambient=1.0, diffuse=0.0)
    shell = T.PhongMaterial(color=(0, 0, 0), diffuse=0.0, transmissivity=(1, 1, 1), ior=1.0)
    cam = T.PerspectiveCamera(position=(0, -4, 0), look_at=(0, 0, 0), fov=20)
    resolved = []
    for delta in (1e-2, 1e-3, 1e-4, 4e-5, 1e-5, 1e-6, 1e-7, 1e-8):
        scene = T.Scene(camera=cam, ambient=(1, 1, 1),
                        objects=[T.Object(shape=T.Sphere(radius=1.0), material=red),
                                 T.Object(shape=T.Sphere(radius=1.0 + delta), material=shell)],
                        render=T.RenderSettings(width=32, height=32, spp=1, max_depth=4))
        img = tracer.render(scene).image
        centre = img[12:20, 12:20]
        if np.allclose(centre, (1, 0, 0)):
            resolved.append(delta)
    smallest = min(resolved) if resolved else None
    return [Result("thin gap between concentric spheres (r = 1, shell 1 + delta)",
                   f"smallest gap resolved: {smallest:g}" if smallest else "none resolved",
                   "every gap >= 1e-6 resolved (Mitsuba fails below about 9e-5 (1 + |p|))",
                   all(d in resolved for d in (1e-2, 1e-3, 1e-4, 4e-5, 1e-5, 1e-6)))]


# --------------------------------------------------------------------------- 5. sphere precision

@stress("ray-sphere precision")
def t_sphere(quick: bool) -> list[Result]:
    rng = np.random.default_rng(5)
    out = []
    worst_res = 0.0
    disagree = 0
    classic_disagree = 0
    n = 2000 if quick else 20000
    total = 0
    for r in (1e-3, 1.0, 1e3):
        for D in (10.0, 1e3, 1e5, 1e7):
            if r / D > 0.5:
                continue
            c = np.array([0.0, D, 0.0])
            sc = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Sphere(center=tuple(c), radius=r))]))
            b = r * rng.uniform(0.5, 1.5, n)                        # impact parameters across the silhouette
            phi = rng.uniform(0, 2 * np.pi, n)
            target = c + np.stack([b * np.cos(phi), np.zeros(n), b * np.sin(phi)], 1)
            d = unit(target)
            o = np.zeros((n, 3))
            h = tracer.intersect(sc, o, d, detail=True)
            # exact impact parameter of the ray actually cast: |c x d| computed in extended precision
            cl, dl = c.astype(np.longdouble), d.astype(np.longdouble)
            cross = np.stack([cl[1] * dl[:, 2] - cl[2] * dl[:, 1], cl[2] * dl[:, 0] - cl[0] * dl[:, 2],
                              cl[0] * dl[:, 1] - cl[1] * dl[:, 0]], 1)
            bb = np.sqrt((cross ** 2).sum(1)).astype(np.float64)
            clear = np.abs(bb - r) > 1e-6 * r
            exp_hit = bb < r
            disagree += int((np.isfinite(h["t"]) != exp_hit)[clear].sum())
            hit = np.isfinite(h["t"])
            if hit.any():
                # the residual in units of the hit point's own magnitude: double coordinates of
                # size |p| cannot place a point closer than ulp(|p|) ~ 1.1e-16 |p|
                pm = np.abs(h["p"][hit]).max(1)
                res = np.abs(np.linalg.norm(h["p"][hit] - c, axis=1) - r) / pm
                worst_res = max(worst_res, float(res.max()))
            # the classic discriminant b'^2 - (f.f - r^2), for comparison
            f = o - c
            bp = (f * d).sum(1)
            disc = bp * bp - ((f * f).sum(1) - r * r)
            classic_disagree += int(((disc >= 0) != exp_hit)[clear].sum())
            total += int(clear.sum())
    out.append(Result("ray-sphere hit/miss, r/D down to 1e-10",
                      f"{disagree} of {total} rays misclassified (impact parameter outside r(1 +- 1e-6))",
                      "0 misclassified", disagree == 0, f"classic discriminant: {classic_disagree} misclassified"))
    out.append(Result("ray-sphere hit-point residual (after re-projection)",
                      f"max ||p - c| - r| / max|p_i| = {worst_res:.1e}", "< 1e-15 (a few ulps of the coordinates)",
                      worst_res < 1e-15))
    return out


# --------------------------------------------------------------------------- 6/7. grazing, degenerate

@stress("grazing, parallel and degenerate cases")
def t_grazing(quick: bool) -> list[Result]:
    out = []
    plane = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Plane())]))
    quad = mesh_scene(G.quads([[(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]]))
    worst = 0.0
    nan = 0
    for theta in 10.0 ** -np.arange(1, 8):
        d = np.array([[math.cos(theta), 0.0, -math.sin(theta)]])
        o = np.array([[-0.5, 0.0, 0.5 * math.tan(theta)]])   # meets z = 0 at x = 0
        for sc in (plane, quad):
            t = tracer.intersect(sc, o, d)["t"][0]
            exact = 0.5 / math.cos(theta)
            if not np.isfinite(t):
                nan += 1
            else:
                worst = max(worst, abs(t - exact) / exact)
    inplane = [tracer.intersect(sc, np.array([[-2.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]))["t"][0]
               for sc in (plane, quad)]
    out.append(Result("grazing rays at 1e-1..1e-7 rad against a plane and a triangle",
                      f"max relative t error {worst:.1e}, {nan} misses; in-plane rays: "
                      f"{'no hit' if all(np.isinf(inplane)) else 'hit'}",
                      "error < 1e-6, 0 misses, in-plane rays miss", worst < 1e-6 and nan == 0 and all(np.isinf(inplane))))
    # pbrt's Triangle.BadCases sliver must miss
    sliver = T.TriangleMesh(positions=np.array([(-1113.45459, -79.049614, -56.2431908),
                                                (-1113.45459, -87.0922699, -56.2431908),
                                                (-1113.45459, -79.2090149, -56.2431908)], np.float32),
                            faces=np.array([(0, 1, 2)], np.uint32))
    o = np.array([[-1081.47925, 99.9999542, 87.7701111]])
    d = np.array([[-32.1072998, -183.355865, -144.607635]])
    hits = [np.isfinite(tracer.intersect(mesh_scene(sliver, m), o, d, 0.0, 0.9999)["t"][0])
            for m in ("watertight", "moller_trumbore")]
    out.append(Result("pbrt's Triangle.BadCases sliver", f"watertight {'hits' if hits[0] else 'misses'}, "
                      f"Möller–Trumbore {'hits' if hits[1] else 'misses'}", "misses", not any(hits)))
    # degenerate triangles never hit and never give NaN; needles hit in proportion to their area
    rng = np.random.default_rng(7)
    deg = T.TriangleMesh(positions=np.array([(0, 0, 0), (1, 1, 1), (2, 2, 2), (0, 0, 0), (0, 0, 0), (0, 0, 0)],
                                            np.float32), faces=np.array([(0, 1, 2), (3, 4, 5)], np.uint32))
    o = rng.uniform(-3, 3, (20000, 3))
    dd = unit(rng.normal(size=(20000, 3)))
    r = tracer.intersect(mesh_scene(deg), o, dd)
    deg_hits = int(np.isfinite(r["t"]).sum())
    out.append(Result("degenerate triangles (collinear, repeated vertices)", f"{deg_hits} hits, "
                      f"{int(np.isnan(r['normal']).sum())} NaN normals", "0 hits, 0 NaN",
                      deg_hits == 0 and not np.isnan(r["normal"]).any()))
    needle = T.TriangleMesh(positions=np.array([(-0.5, 0, 0), (0.5, 0, 0), (0.5, 1e-6, 0)], np.float32),
                            faces=np.array([(0, 1, 2)], np.uint32))
    n = 200_000 if quick else 2_000_000
    xy = rng.uniform([-0.5, 0.0], [0.5, 1e-6], (n, 2))
    o = np.column_stack([xy, np.ones(n)])
    hit = np.isfinite(tracer.intersect(mesh_scene(needle), o, np.tile([0, 0, -1.0], (n, 1)))["t"]).mean()
    sd = math.sqrt(0.25 / n)
    out.append(Result("needle triangle (aspect 1e6)", f"hit fraction {hit:.4f}, area ratio 0.5",
                      "within 4 standard errors (binomial)", abs(hit - 0.5) < 4 * sd))
    return out


# --------------------------------------------------------------------------- 8. recursion

@stress("recursion termination between facing mirrors")
def t_mirrors(quick: bool) -> list[Result]:
    out = []
    worst = 0.0
    for k in (0.5, 0.9, 0.99, 1.0):
        s = tracer.builtin("mirrors")
        s.materials["mirror"] = T.PhongMaterial(color=(1, 1, 1), ambient=0.2, diffuse=0.0, reflectivity=(k, k, k))
        for D in (0, 3, 50, 400):
            v = float(tracer.render(s, width=2, height=2, spp=1, max_depth=D, min_contribution=0.0).image[0, 0, 0])
            exact = 0.2 * sum(k ** n for n in range(D + 1))
            worst = max(worst, abs(v - exact) / exact)
    out.append(Result("facing mirrors, depth cut-off (k = 0.5, 0.9, 0.99, 1; D up to 400)",
                      f"max relative error vs the truncated series {worst:.1e}", "< 1e-6 (float32 image)",
                      worst < 1e-6))
    worst_bound = 0.0
    ok = True
    for k in (0.5, 0.9, 0.99):
        s = tracer.builtin("mirrors")
        s.materials["mirror"] = T.PhongMaterial(color=(1, 1, 1), ambient=0.2, diffuse=0.0, reflectivity=(k, k, k))
        for tau in (0.5, 0.1, 1e-3):
            v = float(tracer.render(s, width=2, height=2, spp=1, max_depth=1024, min_contribution=tau).image[0, 0, 0])
            full = 0.2 / (1 - k)
            bound = 0.2 * tau / (1 - k) + 0.2 * tau   # L_max tau / (1 - k), with the last term's slack
            worst_bound = max(worst_bound, (full - v) / bound)
            ok &= full - v <= bound * (1 + 1e-6)
    out.append(Result("facing mirrors, contribution cut-off", f"truncation error / bound <= {worst_bound:.3f}",
                      "error <= L_max tau / (1 - k)", ok))
    return out


# --------------------------------------------------------------------------- 9. refraction

@stress("refraction, TIR and index matching")
def t_refraction(quick: bool) -> list[Result]:
    out = []
    worst_norm = 0.0
    nan = 0
    rt = 0.0
    for eta in (1.0, 1.0001, 1.33, 1.5, 2.42):
        crit = math.asin(min(1.0, 1.0 / eta)) if eta > 1 else math.pi / 2
        for theta in np.concatenate([np.linspace(0, math.pi / 2 - 1e-9, 50), [crit - 1e-6, crit, crit + 1e-6]]):
            d = (math.sin(theta), 0.0, -math.cos(theta))
            for e in (1 / eta, eta):
                t = _core.refract(d, (0.0, 0.0, 1.0), e)
                if t is not None:
                    if not all(map(math.isfinite, t)):
                        nan += 1
                    worst_norm = max(worst_norm, abs(math.sqrt(sum(x * x for x in t)) - 1))
                n1, n2 = (1.0, eta) if e < 1 else (eta, 1.0)
                F = _core.fresnel(math.cos(theta), n1, n2, True)
                if not (0 <= F <= 1) or not math.isfinite(F):
                    nan += 1
                rt = max(rt, abs(F + (1 - F) - 1))
    out.append(Result("refraction near the critical angle (IOR 1 .. 2.42, +-1e-6 rad)",
                      f"max ||t| - 1| = {worst_norm:.1e}, {nan} NaN or out-of-range values",
                      "||t| - 1| < 1e-6, no NaN", worst_norm < 1e-6 and nan == 0))
    floor = T.PhongMaterial(color=T.CheckerTexture(scale=(4, 4)), ambient=1.0)
    ghost = T.PhongMaterial(color=(0, 0, 0), diffuse=0.0, transmissivity=(1, 1, 1), ior=1.0, fresnel="exact")
    base = T.Scene(camera=T.PerspectiveCamera(position=(0, -3, 2), look_at=(0, 0, 0), fov=40), ambient=(1, 1, 1),
                   background=T.SkyBackground(), objects=[T.Object(shape=T.Plane(), material=floor)],
                   render=T.RenderSettings(width=64, height=48, spp=2, max_depth=8, min_contribution=0.0))
    withg = replace(base, objects=base.objects + [T.Object(shape=T.Sphere(center=(0, 0, 0.5), radius=0.5), material=ghost),
                                                  T.Object(shape=T.Mesh(data=G.icosphere(2, 0.3)), material=ghost,
                                                           transform=(1, 0, 0, -0.8, 0, 1, 0, 0, 0, 0, 1, 0.3, 0, 0, 0, 1))])
    a, b = tracer.render(base).image, tracer.render(withg).image
    diff = float(np.abs(a - b).max() / max(a.max(), 1e-12))
    out.append(Result("index-matched glass (IOR 1.0) is invisible", f"max relative difference {diff:.1e}",
                      "< 1e-6", diff < 1e-6))
    return out


# --------------------------------------------------------------------------- 10/11/12. sphere tracing

def twist_scene(lipschitz: bool, method="sphere_tracing", node=None, step=0.003):
    node = node or S.twist(S.box((0.5, 0.1, 0.8)), 10.0)
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -3.5, 0.3), look_at=(0, 0, 0), fov=35),
                   objects=[T.Object(shape=T.Sdf(root=node, lipschitz_correction=lipschitz, method=method, step=step,
                                                 max_steps=200000))],
                   render=T.RenderSettings(width=64, height=64, spp=1))


@stress("sphere tracing under deformation")
def t_lipschitz(quick: bool) -> list[Result]:
    out = []
    rng = np.random.default_rng(10)
    nodes = {"twist": S.twist(S.box((0.5, 0.1, 0.8)), 10.0),
             "bend": S.bend(S.box((0.8, 0.15, 0.1)), 2.5),
             "displacement": S.displace(S.sphere(0.6), 0.15, 30.0)}
    npair = 100_000 if quick else 1_000_000
    for name, node in nodes.items():
        p = rng.uniform(-1, 1, (npair, 3))
        q = p + rng.normal(size=p.shape) * 0.02
        lam = float((np.abs(S.evaluate(node, p) - S.evaluate(node, q)) / np.linalg.norm(p - q, axis=1)).max())
        raw = float((np.abs(S.evaluate(node, p, False) - S.evaluate(node, q, False)) / np.linalg.norm(p - q, axis=1)).max())
        ref = tracer.render(twist_scene(True, "fixed_step", node), aovs=["object"]).aovs["object"] >= 0
        safe = tracer.render(twist_scene(True, node=node), aovs=["object"]).aovs["object"] >= 0
        unsafe = tracer.render(twist_scene(False, node=node), aovs=["object"]).aovs["object"] >= 0
        # holes outside a 1-pixel silhouette band of the reference
        band = ref.copy()
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                band &= np.roll(np.roll(ref, dy, 0), dx, 1)
        hs, hu = int((band & ~safe).sum()), int((band & ~unsafe).sum())
        out.append(Result(f"{name}: Lipschitz-corrected field and its holes",
                          f"empirical Lipschitz constant {lam:.3f}; {hs} hole pixels",
                          "constant <= 1 and 0 hole pixels", lam <= 1 + 1e-9 and hs == 0,
                          f"uncorrected: constant {raw:.2f}, {hu} hole pixels"))
    return out


@stress("over-relaxation")
def t_relax(quick: bool) -> list[Result]:
    from tracer.scene.sdf_program import compile_sdf, sdf_settings
    node = S.union(S.box((3.0, 3.0, 0.1)), S.smooth_union(S.sphere(0.4), S.torus(0.5, 0.1), k=0.1).translate(1.5, 0, 0.5),
                   S.repeat(S.sphere(0.1), (0.5, 0.5, 0), (2, 2, 0)).translate(-1.5, 0, 0.3))
    ops, params, box = compile_sdf(node)
    rng = np.random.default_rng(11)
    n = 300 if quick else 2000
    o = np.column_stack([rng.uniform(-3, 3, n), np.full(n, -5.0), rng.uniform(0.15, 1.5, n)])
    target = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-1, 1, n), rng.uniform(0.0, 0.8, n)])
    d = unit(target - o)
    base = [_core.sdf_march(ops, params, sdf_settings(T.Sdf(root=node), box), tuple(a), tuple(b), 0.0, 30.0)
            for a, b in zip(o, d)]
    rows = []
    same = True
    for omega in (1.2, 1.6, 1.9):
        st = sdf_settings(T.Sdf(root=node, over_relaxation=omega), box)
        res = [_core.sdf_march(ops, params, st, tuple(a), tuple(b), 0.0, 30.0) for a, b in zip(o, d)]
        for (h1, t1, _), (h2, t2, _) in zip(base, res):
            same &= h1 == h2 and (not h1 or abs(t1 - t2) <= 1e-3 * t1)
        rows.append((omega, np.mean([r[2] for r in res])))
    plain = np.mean([r[2] for r in base])
    return [Result("over-relaxed sphere tracing (omega 1.2, 1.6, 1.9)",
                   f"same hits as omega = 1: {same}; evaluations per ray {plain:.1f} -> "
                   + ", ".join(f"{e:.1f}" for _, e in rows),
                   "identical hit set, t within 1e-3 t", same)]


@stress("sphere tracing at grazing incidence")
def t_grazing_sdf(quick: bool) -> list[Result]:
    from tracer.scene.sdf_program import compile_sdf, sdf_settings
    ops, params, box = compile_sdf(S.sphere(1.0))
    st = sdf_settings(T.Sdf(root=S.sphere(1.0), max_steps=4096), box)
    wrong = 0
    worst_steps = 0
    total = 0
    for k in range(1, 7):
        for sgn in (-1, 1):
            b = 1.0 + sgn * 10.0 ** -k
            hit, t, ev = _core.sdf_march(ops, params, st, (-5.0, b, 0.0), (1.0, 0.0, 0.0), 0.0, 20.0)
            worst_steps = max(worst_steps, ev)
            eps = 1e-6 + 1e-4 * 5.0                # the hit threshold at this distance
            if abs(b - 1.0) > eps:
                wrong += hit != (b < 1.0)
                total += 1
    # a secondary ray leaving the surface does not stop on it
    hit, t, _ = _core.sdf_march(ops, params, st, (0.0, 0.0, 1.0), (0.0, 0.0, 1.0), 0.0, 20.0)
    return [Result("sphere tracing rays tangent to a sphere (b = r(1 +- 10^-k))",
                   f"{wrong} of {total} misclassified beyond the hit threshold; at most {worst_steps} evaluations; "
                   f"a ray leaving the surface {'stops on it' if hit else 'leaves'}",
                   "0 misclassified, step cap honoured, leaving rays leave",
                   wrong == 0 and worst_steps <= 4096 + 8 and not hit)]


@stress("silhouettes of marched shapes")
def t_silhouette(quick: bool) -> list[Result]:
    """The sphere-traced sphere's silhouette against the exact one, in pixels (pixel-centre rays)."""
    res = 128 if quick else 512
    cam = T.PerspectiveCamera(position=(0, -4, 0), look_at=(0, 0, 0), fov=30)
    from tracer.scene.pack import pack_camera
    row = pack_camera(cam, res, res)
    j, i = np.mgrid[0:res, 0:res]
    rays = [_core.camera_ray(row, 2 * (x + 0.5) / res - 1, 1 - 2 * (y + 0.5) / res, 0.5, 0.5)
            for y, x in zip(j.ravel(), i.ravel())]
    o = np.array([r[0] for r in rays])
    d = np.array([r[1] for r in rays])
    b = np.linalg.norm(np.cross(-o, d), axis=1)      # impact parameter of the ray about the centre
    pixel = 2 * math.tan(math.radians(15)) / res * math.sqrt(15.0)         # pixel size at the silhouette
    out = []
    for name, node in [("sphere", S.sphere(1.0)), ("sphere inside a smooth union far away",
                                                    S.smooth_union(S.sphere(1.0), S.sphere(0.2).translate(0, 0, 3.0), k=0.05))]:
        sc = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Sdf(root=node))]))
        mask = np.isfinite(tracer.intersect(sc, o, d)["t"])
        wrong = mask != (b < 1.0)
        worst = float((np.abs(b - 1.0) / pixel)[wrong].max()) if wrong.any() else 0.0
        out.append(Result(f"sphere-traced silhouette ({name}) against the exact sphere",
                          f"{int(wrong.sum())} of {res * res} pixels differ, the farthest {worst:.4f} px from it",
                          "every difference within 0.5 px", worst <= 0.5))
    return out


# --------------------------------------------------------------------------- 13. bounds

@stress("distance bounds of CSG, blends and repetition")
def t_bounds(quick: bool) -> list[Result]:
    rng = np.random.default_rng(13)
    n = 20_000 if quick else 1_000_000
    p = rng.uniform(-1.5, 1.5, (n, 3))
    out = []
    # CSG: the union is exact outside, the smooth union is below the union
    a, b = S.sphere(0.6), S.box((0.4, 0.4, 0.4)).translate(0.5, 0, 0)
    fu, fs = S.evaluate(a | b, p), S.evaluate(S.smooth_union(a, b, k=0.2), p)
    out.append(Result("smooth union never above the union", f"{int((fs > fu + 1e-12).sum())} of {n} points above",
                      "0", bool((fs <= fu + 1e-12).all())))
    # repetition with a radius near half the cell equals the brute-force min over neighbours
    r, c = 0.24, 0.5
    rep = S.evaluate(S.repeat(S.sphere(r), (c, c, c)), p)
    cell = np.round(p / c)
    brute = np.full(n, np.inf)
    for off in np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1])).reshape(3, -1).T:
        brute = np.minimum(brute, np.linalg.norm(p - (cell + off) * c, axis=1) - r)
    dev = float(np.abs(rep - brute).max())
    out.append(Result("repetition (radius 0.48 of the cell) against the 27-cell brute force",
                      f"max difference {dev:.1e}", "< 1e-12", dev < 1e-12))
    return out


# --------------------------------------------------------------------------- 14. height fields

@stress("height-field marching accuracy")
def t_heightfield(quick: bool) -> list[Result]:
    A, F = 0.3, 2.0
    rng = np.random.default_rng(14)
    n = 150 if quick else 600
    o = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n), rng.uniform(1.5, 3.0, n)])
    phi = rng.uniform(0, 2 * np.pi, n)
    cz = -rng.uniform(0.4, 1.0, n)
    d = np.column_stack([np.sqrt(1 - cz * cz) * np.cos(phi), np.sqrt(1 - cz * cz) * np.sin(phi), cz])

    def scene(**kw):
        return tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Heightfield(
            size=(4.0, 4.0), function="sines", height=A, frequency=F, **kw))]))
    ref = tracer.intersect(scene(method="safe", epsilon=0.0, epsilon_abs=1e-12, max_steps=10_000_000), o, d)["t"]
    hit = np.isfinite(ref)
    errs = []
    for delt in (0.04, 0.02, 0.01, 0.005):
        t = tracer.intersect(scene(method="fixed", delt=delt, interpolate=True), o, d)["t"]
        both = hit & np.isfinite(t)
        errs.append(float(np.abs(t[both] - ref[both]).mean()))
    ratios = [errs[i] / errs[i + 1] for i in range(len(errs) - 1)]
    misses_safe = int((hit & ~np.isfinite(tracer.intersect(scene(method="safe"), o, d)["t"])).sum())
    t_mid = tracer.intersect(scene(method="fixed", delt=0.01, interpolate=False), o, d)["t"]
    mid = float(np.abs(t_mid[hit] - ref[hit]).mean())
    return [Result("height field with interpolation: error per halving of the step",
                   "error ratios " + ", ".join(f"{x:.1f}" for x in ratios), "about 4 (second order): each >= 3",
                   all(x >= 3 for x in ratios), f"midpoint (no interpolation) at 0.01: error {mid:.1e} vs {errs[2]:.1e}"),
            Result("safe (Lipschitz) height-field marching", f"{misses_safe} missed hits of {int(hit.sum())}",
                   "0 missed", misses_safe == 0)]


# --------------------------------------------------------------------------- 15. normals, translation, NaN

@stress("normals, translation invariance and NaN hygiene")
def t_normals(quick: bool) -> list[Result]:
    out = []
    rng = np.random.default_rng(15)
    dirs = unit(rng.normal(size=(2000, 3)))
    worst = {}
    for mode in ("central", "tetrahedral"):
        sc = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Sdf(root=S.sphere(1.0), normal=mode))]))
        r = tracer.intersect(sc, 3 * dirs, -dirs)
        cos = np.clip(np.einsum("ij,ij->i", r["normal"], dirs), -1, 1)
        worst[mode] = float(np.degrees(np.arccos(cos)).max())
    out.append(Result("SDF normals by finite differences (unit sphere)",
                      f"max angular error: central {worst['central']:.1e} deg, tetrahedral {worst['tetrahedral']:.1e} deg",
                      "< 0.1 deg", max(worst.values()) < 0.1))
    # translation and scale invariance: the same scene moved by up to 1e8, and scaled by 1e-8..1e8 (lights
    # scaled so the image is the same); each image against the one at the origin and scale 1
    def placed(shift: float, s: float) -> T.Scene:
        c = np.array([shift, -shift, 0.5 * shift])
        m = (s, 0, 0, c[0], 0, s, 0, c[1], 0, 0, s, c[2], 0, 0, 0, 1)
        at = lambda *v: tuple(c + s * np.array(v, dtype=float))
        return T.Scene(camera=T.PerspectiveCamera(position=at(0, -4, 2), look_at=at(0, 0, 0.5), fov=40),
                       objects=[T.Object(shape=T.Plane(point=tuple(c)), material=T.PhongMaterial(color=(0.8, 0.8, 0.8))),
                                T.Object(shape=T.Sphere(center=at(0.6, 0, 0.5), radius=0.5 * s)),
                                T.Object(shape=T.Mesh(data=G.icosphere(2, 0.4)), transform=m)],
                       lights=[T.PointLight(position=at(2, -2, 4), intensity=20 * s * s)],
                       render=T.RenderSettings(width=48, height=36, spp=1))
    ref = tracer.render(placed(0.0, 1.0)).image
    mrse = lambda img: float(np.mean((img - ref) ** 2 / (ref + 0.01) ** 2))
    for label, cases in (("translation", [(10.0 ** k, 1.0) for k in range(2, 9, 2)]),
                         ("scale", [(0.0, 10.0 ** k) for k in (-8, -4, 4, 8)])):
        errs = {(sh if label == "translation" else s): mrse(tracer.render(placed(sh, s)).image) for sh, s in cases}
        off = ""
        if label == "translation":  # the world mesh's float vertices without the precision rule (shape.c)
            forced = tracer.render(tracer.compile_scene(placed(1e6, 1.0), flatten="always")).image
            off = f"meshes flattened regardless of precision, at 1e6: MRSE {mrse(forced):.1e}"
        out.append(Result(f"{label} invariance (scene {'moved by' if label == 'translation' else 'scaled by'} "
                          f"{', '.join(f'{k:g}' for k in errs)})",
                          ", ".join(f"{k:g}: MRSE {v:.1e}" for k, v in errs.items()),
                          "MRSE < 1e-4 at every one", max(errs.values()) < 1e-4, off))
    # NaN hygiene: extreme intensities, zero-area lights, camera inside an object, axis-aligned rays
    bad = 0
    for intensity in (1e-30, 1e30):
        for light in (T.PointLight(position=(0, -1, 3), intensity=intensity),
                      T.RectLight(corner=(0, 0, 3), edge_u=(0, 0, 0), edge_v=(0, 0, 0), intensity=intensity),
                      T.SphereLight(center=(0, 0, 3), radius=0.0, intensity=intensity),
                      T.SpotLight(position=(0, 0, 3), look_at=(0, 0, 0), intensity=intensity)):
            for cam in (T.PerspectiveCamera(position=(0, -4, 1), look_at=(0, 0, 0.5)),
                        T.PerspectiveCamera(position=(0, 0, 0.5), look_at=(0, 1, 0.5)),        # inside the sphere
                        T.OrthographicCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), size=2)):
                scene = T.Scene(camera=cam, lights=[light], background=T.SkyBackground(),
                                objects=[T.Object(shape=T.Plane(), material=T.PhongMaterial(specular=(1, 1, 1))),
                                         T.Object(shape=T.Sphere(center=(0, 0, 0.5), radius=0.5),
                                                  material=T.PhongMaterial(transmissivity=(1, 1, 1), fresnel="exact")),
                                         T.Object(shape=T.Mesh(data=G.quads([[(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]])))],
                                render=T.RenderSettings(width=16, height=16, spp=2))
                img = tracer.render(scene).image
                bad += int((~np.isfinite(img)).sum())
    out.append(Result("NaN/Inf hygiene: intensities 1e-30 and 1e30, zero-area lights, camera inside glass, "
                      "axis-aligned rays", f"{bad} NaN/Inf pixel values", "0", bad == 0))
    return out


def run(quick: bool, out_dir: str, only: str | None = None) -> int:
    results: list[Result] = []
    t_all = time.perf_counter()
    for name, fn in TESTS:
        if only and only not in name:
            continue
        t0 = time.perf_counter()
        try:
            rs = fn(quick)
        except Exception as e:  # a crash in a test is a failure, reported as such
            rs = [Result(name, f"raised {type(e).__name__}: {e}", "runs", False)]
        dt = time.perf_counter() - t0
        for r in rs:
            r.passed = bool(r.passed)
            print(f"{'PASS' if r.passed else 'FAIL'}  {r.test}: {r.figure}  [criterion: {r.criterion}]"
                  + (f"  (safeguard off: {r.safeguard})" if r.safeguard else "") + f"  {dt:.1f}s")
            results.append(r)
    os.makedirs(out_dir, exist_ok=True)
    from tracer.atomic import atomic_write_text
    atomic_write_text(os.path.join(out_dir, "summary.json"), json.dumps(
        {"quick": quick, "seconds": time.perf_counter() - t_all, "passed": sum(r.passed for r in results),
         "failed": sum(not r.passed for r in results), "tests": [r.__dict__ for r in results]}, indent=2))
    atomic_write_text(os.path.join(out_dir, "summary.md"), markdown(results, quick))
    n_pass = sum(r.passed for r in results)
    n_fail = len(results) - n_pass
    print(f"{n_pass} passed, {n_fail} failed")
    return 0 if n_fail == 0 else 1


def markdown(results: list[Result], quick: bool) -> str:
    lines = ["| test | figure | criterion | pass | with the safeguard off |", "|---|---|---|---|---|"]
    esc = lambda x: x.replace("|", "\\|")
    for r in results:
        lines.append(f"| {esc(r.test)} | {esc(r.figure)} | {esc(r.criterion)} | {'yes' if r.passed else '**NO**'} | "
                     f"{esc(r.safeguard)} |")
    return "\n".join(lines) + "\n"


DOC_INTRO = """# Robustness: the numerical stability stress suite

<!-- generated by `python -m validation stress --doc docs/robustness.md` from its run's summary, kept beside it
as docs/robustness.json (tests/test_docs_fresh.py checks that the two agree) -->

`python -m validation stress` (full: {full}) runs every test below and exits non-zero on a failure;
`make test` runs the same suite in quick mode (fewer rays). Each row gives the measured figure, the pass
criterion, and, where a safeguard can be turned off, what the same test measures without it: that column
is the failure the safeguard fixes. Run on this machine in {seconds:.0f} s.

The safeguards, and where they live:

- **Watertight ray-triangle test** (Woop, Benthin and Wald 2013), `tracer/csrc/shapes/triangle.h`, the
  default for meshes; Möller–Trumbore, the lecture's test, stays available (`"intersection":
  "moller_trumbore"`) and is the "safeguard off" figure: aimed exactly at shared vertices and edges, about
  one ray in ten slips between its triangles.
- **Spawned-ray offsets** (`tracer/csrc/core.h`): along the geometric normal, by max(1e-14 |p|, 4 err),
  where err is each hit's own error bound (rounding of the coordinates that made it, through the object's
  transform; the residual of a ray march) and the floor covers the rounding of p itself. No absolute
  epsilon, so the result does not depend on the scene's scale or position (the invariance rows, 1e-8 to
  1e8). `tests/test_acne.py` renders the surfaces where the error bound, not the floor, is what keeps a
  shadow ray off its surface (a marched height field, a sphere of radius 1e6, a quad 2e6 across seen near
  the origin); `tools/mutants.py` checks that they fail without it.
- **World mesh precision rule** (`tracer/csrc/shape.c`): a mesh is flattened into the world-space BVH
  (float vertices in world coordinates) only if that loses at most ten bits of its size's precision;
  one far from the origin for its size stays in its own space, where rays reach it through the transform
  in double. "Safeguard off" flattens it anyway.
- **Stable ray-sphere quadratic** (Ray Tracing Gems ch. 7) and re-projection of the hit point,
  `tracer/csrc/shapes/sphere.c`; the classic discriminant is the "off" figure.
- **Lipschitz corrections** of twist, bend and displacement (`tracer/csrc/shapes/sdf.c`,
  `tracer/scene/sdf_program.py`); without them the twisted and displaced fields overstep and leave holes.
- **Interpolation and safe steps** in height-field marching (`tracer/csrc/shapes/heightfield.c`).
- **Termination**: depth and contribution cut-offs (facing mirrors), step and distance caps in every
  marcher, refraction that reports total internal reflection instead of taking a square root of a
  negative number.

Hostile input is covered elsewhere: the loader's located errors (`tests/test_scene_io.py`), malformed
arrays rejected by the binding before C reads them (`tests/test_hostile_arrays.py`), resource limits
(image memory, spp, depth, steps), the atheris fuzzer (`make fuzz`; a seeded short run in `make test`) and
the AddressSanitizer + UndefinedBehaviorSanitizer build running the core tests (`make sanitize`, run by
CI). The sanitizer build found one real bug when it was introduced: buffers released on an error path
before they were initialised (`tracer/csrc/module.c`), fixed since.

"""


def doc_markdown(data: dict) -> str:
    """docs/robustness.md from a run's summary (summary.json)."""
    results = [Result(**t) for t in data["tests"]]
    return (DOC_INTRO.format(full="yes" if not data["quick"] else "no, quick mode", seconds=data["seconds"])
            + markdown(results, data["quick"]))


def write_doc(summary_path: str, doc_path: str) -> None:
    """The page, and the summary it was made from beside it (doc_path with .json)."""
    with open(summary_path) as f:
        text = f.read()
    from tracer.atomic import atomic_write_text
    atomic_write_text(os.path.splitext(doc_path)[0] + ".json", text)
    atomic_write_text(doc_path, doc_markdown(json.loads(text)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation stress", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rays (the make test run)")
    ap.add_argument("--out", default=os.path.join("out", "stress"))
    ap.add_argument("--only", help="run the tests whose name contains this")
    ap.add_argument("--doc", help="also write the reference page (docs/robustness.md) from this run")
    args = ap.parse_args(argv)
    rc = run(args.quick, args.out, args.only)
    if args.doc:
        write_doc(os.path.join(args.out, "summary.json"), args.doc)
    return rc


if __name__ == "__main__":
    sys.exit(main())
