"""Triangle meshes of the shapes Mitsuba lacks, for the converter: SDFs and height fields.

SDF: the field is sampled on a grid over its bounds (by the C core, tracer.sdf.evaluate),
every cell the surface crosses is split into six tetrahedra (Kuhn's split of the cube along
its main diagonal, so neighbouring cells share their faces' diagonals and the mesh has no
cracks) and each tetrahedron contributes the zero set of the linear interpolant (marching
tetrahedra: 0, 1 or 2 triangles, oriented by the field's sign).  Vertices are then moved
onto the surface by Newton steps along the field's gradient, and vertex normals are the
gradient, as our renderer shades an SDF.

Height field: vertical rays cast through the compiled shape give the heights exactly as our
renderer finds them (its marcher included), on a grid that is a regular triangulation.

Both report the tessellation error: for the SDF the largest |f| at the triangles' centroids
and edge midpoints (f is a distance, or a lower bound of it), for the height field the
largest difference between the rendered height and the mesh's at the cells' centres, in
scene units, so a comparison can say whether the mesh is finer than a pixel's footprint.
"""
from __future__ import annotations

import numpy as np

from tracer.scene import types as T

# Kuhn's six tetrahedra of the unit cube, corners numbered x + 2 y + 4 z; all share the
# diagonal 0 - 7
_TETS = np.array([(0, 1, 3, 7), (0, 3, 2, 7), (0, 2, 6, 7), (0, 6, 4, 7), (0, 4, 5, 7), (0, 5, 1, 7)])
_CORNER = np.array([(c & 1, (c >> 1) & 1, (c >> 2) & 1) for c in range(8)])


def _field(root):
    import tracer.sdf as S
    return lambda p: S.evaluate(root, p)


def _gradient(f, p: np.ndarray, h: float) -> np.ndarray:
    g = np.empty_like(p)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        g[:, k] = (f(p + e) - f(p - e)) / (2 * h)
    return g


def sdf_mesh(shape: T.Sdf, resolution: int = 160) -> tuple[T.TriangleMesh, float]:
    """(mesh, error): the SDF's surface in its local frame and the tessellation error."""
    from tracer.scene.sdf_program import compile_sdf
    _, _, box = compile_sdf(shape.root, True)
    if box is None or not (np.all(np.isfinite(box[0])) and np.all(np.isfinite(box[1]))):
        raise ValueError("the SDF is unbounded (an infinite repetition or a plane): it has no finite mesh")
    lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
    pad = 0.02 * (hi - lo).max()
    lo, hi = lo - pad, hi + pad
    step = (hi - lo).max() / resolution
    n = np.maximum(np.ceil((hi - lo) / step).astype(int), 1)
    f = _field(shape.root)
    axes = [lo[k] + step * np.arange(n[k] + 1) for k in range(3)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    grid = np.stack([X, Y, Z], -1).reshape(-1, 3)
    v = f(grid).reshape(n + 1)
    # cells whose corners disagree in sign
    corners = np.stack([v[dx:dx + n[0], dy:dy + n[1], dz:dz + n[2]] for dx, dy, dz in _CORNER], -1)
    crossing = (corners.min(-1) < 0) & (corners.max(-1) >= 0)
    cells = np.argwhere(crossing)                                   # (m, 3)
    cv = corners[crossing]                                          # (m, 8)
    cp = lo + step * (cells[:, None, :] + _CORNER[None, :, :])      # (m, 8, 3)
    tris = []
    for tet in _TETS:
        tv, tp = cv[:, tet], cp[:, tet]                             # (m, 4), (m, 4, 3)
        inside = tv < 0
        count = inside.sum(1)
        for k in (1, 2, 3):
            sel = count == k
            if not sel.any():
                continue
            a, p = tv[sel], tp[sel]
            ins = inside[sel]
            order = np.argsort(~ins, axis=1, kind="stable")        # the inside corners first
            a = np.take_along_axis(a, order, 1)
            p = np.take_along_axis(p, order[..., None], 1)

            def cut(i, j):
                t = a[:, i] / (a[:, i] - a[:, j])
                return p[:, i] + t[:, None] * (p[:, j] - p[:, i])
            if k == 1:
                tris.append(np.stack([cut(0, 1), cut(0, 2), cut(0, 3)], 1))
            elif k == 3:
                tris.append(np.stack([cut(0, 3), cut(1, 3), cut(2, 3)], 1))
            else:
                q = [cut(0, 2), cut(0, 3), cut(1, 3), cut(1, 2)]
                tris.append(np.stack([q[0], q[1], q[2]], 1))
                tris.append(np.stack([q[0], q[2], q[3]], 1))
    if not tris:
        raise ValueError("the SDF has no surface inside its bounds")
    T3 = np.concatenate(tris)                                       # (t, 3, 3) corner positions
    # shared vertices: corners on the same grid edge coincide exactly up to rounding
    key = np.round(T3.reshape(-1, 3) / (step * 1e-4)).astype(np.int64)
    uniq, inverse = np.unique(key, axis=0, return_inverse=True)
    P = np.zeros((len(uniq), 3))
    np.add.at(P, inverse.ravel(), T3.reshape(-1, 3))
    P /= np.bincount(inverse.ravel(), minlength=len(uniq))[:, None]
    F = inverse.reshape(-1, 3)
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    h = 1e-3 * step
    for _ in range(4):                                              # onto the surface
        g = _gradient(f, P, h)
        P = P - (f(P) / np.maximum((g * g).sum(1), 1e-30))[:, None] * g
    N = _gradient(f, P, h)
    N /= np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-30)
    # orient each triangle with the outward field gradient
    tri = P[F]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = (fn * N[F].sum(1)).sum(1) < 0
    F[flip] = F[flip][:, ::-1]
    tri = P[F]
    probes = np.concatenate([tri.mean(1), 0.5 * (tri[:, 0] + tri[:, 1]), 0.5 * (tri[:, 1] + tri[:, 2]),
                             0.5 * (tri[:, 2] + tri[:, 0])])
    err = float(np.abs(f(probes)).max())
    return T.TriangleMesh(positions=P.astype(np.float32), faces=F.astype(np.uint32), normals=N.astype(np.float32)), err


def heightfield_mesh(shape: T.Heightfield, resolution: int = 256) -> tuple[T.TriangleMesh, float]:
    """(mesh, error): the height field's surface in its local frame, heights from our own
    ray casts, and the tessellation error at the cells' centres."""
    import tracer
    sx, sy = shape.size
    nx = ny = int(resolution)
    scene = T.Scene(objects=[T.Object(shape=shape, material=T.DiffuseMaterial())])
    compiled = tracer.compile_scene(scene)
    top = 1e3 * max(1.0, abs(shape.offset) + abs(shape.height))

    def heights(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        o = np.stack([x, y, np.full_like(x, top)], -1)
        d = np.tile([0.0, 0.0, -1.0], (len(x), 1))
        hit = tracer.intersect(compiled, o, d)
        t = hit["t"]
        if not np.all(np.isfinite(t)):
            raise ValueError("a vertical ray missed the height field")
        return top - t
    # keep the samples strictly inside the footprint (the edge is where the shape's box ends)
    xs = np.linspace(-0.5 * sx, 0.5 * sx, nx + 1) * (1 - 1e-9)
    ys = np.linspace(-0.5 * sy, 0.5 * sy, ny + 1) * (1 - 1e-9)
    X, Y = np.meshgrid(xs, ys, indexing="xy")
    Z = heights(X.ravel(), Y.ravel()).reshape(X.shape)
    P = np.stack([X, Y, Z], -1).reshape(-1, 3)
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    F = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    # up-facing: y grows with the row here, so (a, b, d) winds counter-clockwise seen from +z
    tri = P[F]
    up = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2] < 0
    F[up] = F[up][:, ::-1]
    cx, cy = 0.5 * (X[:-1, :-1] + X[1:, 1:]), 0.5 * (Y[:-1, :-1] + Y[1:, 1:])
    mesh_c = 0.5 * (Z[:-1, :-1] + Z[1:, 1:])                       # both triangles' shared diagonal
    err = float(np.abs(heights(cx.ravel(), cy.ravel()) - mesh_c.ravel()).max())
    from tracer.scene.mitsuba_xml import vertex_normals
    N = vertex_normals(P.astype(np.float32), F.astype(np.int64))
    return T.TriangleMesh(positions=P.astype(np.float32), faces=F.astype(np.uint32), normals=N), err
