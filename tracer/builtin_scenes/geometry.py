"""Procedural meshes for the built-in scenes (quads, boxes, icospheres, torus knots)."""
from __future__ import annotations

import numpy as np

from ..scene.types import TriangleMesh


def quads(quads_xyz: list[list[tuple[float, float, float]]]) -> TriangleMesh:
    """Flat quads (each 4 corners, counter-clockwise seen from the front) as triangles."""
    pos, faces = [], []
    for q in quads_xyz:
        base = len(pos)
        pos.extend(q)
        faces.extend([(base, base + 1, base + 2), (base, base + 2, base + 3)])
    return TriangleMesh(positions=np.array(pos, np.float32), faces=np.array(faces, np.uint32))


def prism(top: list[tuple[float, float]], z0: float, z1: float) -> TriangleMesh:
    """A vertical prism over a convex polygon (counter-clockwise from above): sides and top."""
    n = len(top)
    qs = [[(x, y, z1) for x, y in top]]
    for i in range(n):
        (ax, ay), (bx, by) = top[i], top[(i + 1) % n]
        qs.append([(ax, ay, z0), (bx, by, z0), (bx, by, z1), (ax, ay, z1)])
    return quads(qs)


def icosphere(subdivisions: int = 2, radius: float = 1.0) -> TriangleMesh:
    """A geodesic sphere with smooth vertex normals."""
    t = (1.0 + 5 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
         (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]
        nf = []
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    p = np.array(verts)
    return TriangleMesh(positions=(p * radius).astype(np.float32), faces=np.array(f, np.uint32),
                        normals=p.astype(np.float32))


def torus_knot(p: int = 2, q: int = 3, segments: int = 1024, sides: int = 64, radius: float = 1.0,
               tube: float = 0.25) -> TriangleMesh:
    """A (p, q) torus knot tube: 2 * segments * sides triangles, smooth normals."""
    s = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)

    def curve(u: np.ndarray) -> np.ndarray:
        r = radius * (2 + np.cos(q * u)) / 3
        return np.stack([r * np.cos(p * u), r * np.sin(p * u), radius * np.sin(q * u) / 3], axis=1)
    c = curve(s)
    tangent = curve(s + 1e-4) - curve(s - 1e-4)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0])
    nrm = np.cross(tangent, ref)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    bin_ = np.cross(tangent, nrm)
    a = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ring = np.cos(a)[None, :, None] * nrm[:, None, :] + np.sin(a)[None, :, None] * bin_[:, None, :]
    pos = (c[:, None, :] + tube * ring).reshape(-1, 3)
    i = np.arange(segments)[:, None]
    j = np.arange(sides)[None, :]
    v00 = i * sides + j
    v10 = ((i + 1) % segments) * sides + j
    v01 = i * sides + (j + 1) % sides
    v11 = ((i + 1) % segments) * sides + (j + 1) % sides
    faces = np.concatenate([np.stack([v00, v10, v11], -1).reshape(-1, 3),
                            np.stack([v00, v11, v01], -1).reshape(-1, 3)])
    return TriangleMesh(positions=pos.astype(np.float32), faces=faces.astype(np.uint32),
                        normals=ring.reshape(-1, 3).astype(np.float32))


def knot_for_triangles(n_triangles: int, **kw) -> TriangleMesh:
    """A torus knot with about n_triangles triangles (sides:segments = 1:16)."""
    sides = max(8, int(round((n_triangles / 32) ** 0.5)))
    segments = max(16, int(round(n_triangles / (2 * sides))))
    return torus_knot(segments=segments, sides=sides, **kw)
