"""Inverses of the small matrices that place objects (3x3 linear parts, 4x4 affine transforms).

Closed forms (the adjugate over the determinant), not `numpy.linalg.inv`: numpy's inverse goes
through the BLAS library's threaded solver, and OpenBLAS's worker threads then spin for about
0.1 s after each call (measured on a 4x4 matrix), so every compiled scene took a second core from
the first tenth of a second of the render that followed it. The adjugate's error is a few ulps
times the matrix's condition number, as the LU solve's is.
"""
from __future__ import annotations

import numpy as np


def inverse3(A) -> np.ndarray:
    """The inverse of a nonsingular 3x3 matrix (ValueError when its determinant is 0 or not finite)."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = (float(x) for x in np.asarray(A, float).reshape(9))
    # the adjugate's rows are cross products of A's columns c0, c1, c2: A^-1 = adj(A) / det(A)
    # (in Python floats: for one 3x3 matrix ten times faster than numpy's cross, which a scene of
    # 10,000 instances paid per instance); a non-finite A gives a non-finite det, refused below
    r0 = (a11 * a22 - a21 * a12, a21 * a02 - a01 * a22, a01 * a12 - a11 * a02)      # c1 x c2
    r1 = (a12 * a20 - a22 * a10, a22 * a00 - a02 * a20, a02 * a10 - a12 * a00)      # c2 x c0
    r2 = (a10 * a21 - a20 * a11, a20 * a01 - a00 * a21, a00 * a11 - a10 * a01)      # c0 x c1
    det = a00 * r0[0] + a10 * r0[1] + a20 * r0[2]
    if not (det != 0.0 and np.isfinite(det)):
        raise ValueError("singular matrix")
    with np.errstate(over="ignore"):
        return np.array([r0, r1, r2]) / det


def stacked_transforms(transforms) -> np.ndarray:
    """The (n, 16) float array of n transforms, each 16 numbers or a 4x4 array (row-major): in one
    numpy call where they all have one form (a 10,000-instance scene's tuples: 2 ms, against 14 ms
    for an asarray each), else one by one.  ValueError where one is not 16 numbers."""
    ts = list(transforms)
    try:
        a = np.array(ts, float)
        if a.shape in ((len(ts), 16), (len(ts), 4, 4)):
            return a.reshape(len(ts), 16)
    except (TypeError, ValueError):
        pass
    return np.asarray([np.asarray(t, float).reshape(16) for t in ts], float).reshape(len(ts), 16)


def det3(a) -> np.ndarray:
    """Determinants of a stack of 3x3 matrices (n, 3, 3), by cofactors: no LAPACK call."""
    a = np.asarray(a, float)
    return (a[:, 0, 0] * (a[:, 1, 1] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 1])
            - a[:, 0, 1] * (a[:, 1, 0] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 0])
            + a[:, 0, 2] * (a[:, 1, 0] * a[:, 2, 1] - a[:, 1, 1] * a[:, 2, 0]))


def placements(transform, instances=None) -> np.ndarray:
    """The (n, 4, 4) object -> world matrices of an object placed by `transform` and, if given, at
    each of `instances` (Object.instances: n matrices, each applied after the transform)."""
    M = np.asarray(transform, float).reshape(4, 4)
    if instances is None:
        return M[None]
    A = np.asarray(instances, float).reshape(-1, 4)     # the matrices' rows, one after another
    if np.array_equal(M, _EYE4):
        return A.reshape(-1, 4, 4).copy()
    return (A @ M).reshape(-1, 4, 4)      # each row times M: one product (a stacked matmul is 10x slower)


_EYE4 = np.eye(4)


def affine_inverse(M) -> np.ndarray:
    """The inverse of a 4x4 affine transform [A t; 0 0 0 1]: [A^-1, -A^-1 t; 0 0 0 1]."""
    return affine_inverses(M)[0]


class SingularTransform(ValueError):
    """A transform that has no inverse; `index` is its place in the stack given to affine_inverses."""

    def __init__(self, index: int, n: int):
        super().__init__("singular matrix" + (f" (transform {index} of {n})" if n > 1 else ""))
        self.index = index


def affine_inverses(Ms) -> np.ndarray:
    """affine_inverse of each of a stack of 4x4 affine transforms (n, 4, 4), in one pass of
    elementwise array arithmetic (inverse3's adjugate, no BLAS): a scene of 10,000 instances paid
    about 30 us for each one's inverse one at a time.  SingularTransform (a ValueError) names the first singular one."""
    M = np.asarray(Ms, float).reshape(-1, 4, 4)
    a = M[:, :3, :3]
    c0, c1, c2 = a[:, :, 0], a[:, :, 1], a[:, :, 2]
    with np.errstate(over="ignore", invalid="ignore"):
        adj = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=1)   # its rows
        det = a[:, 0, 0] * adj[:, 0, 0] + a[:, 1, 0] * adj[:, 0, 1] + a[:, 2, 0] * adj[:, 0, 2]
        bad = ~((det != 0.0) & np.isfinite(det))
        if bad.any():
            raise SingularTransform(int(np.argmax(bad)), len(M))
        inv = np.zeros_like(M)
        inv[:, :3, :3] = A = adj / det[:, None, None]
        t = M[:, :3, 3]
        inv[:, :3, 3] = -(A[:, :, 0] * t[:, 0, None] + A[:, :, 1] * t[:, 1, None] + A[:, :, 2] * t[:, 2, None])
    inv[:, 3, 3] = 1.0
    return inv
