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
    A = np.asarray(A, float).reshape(3, 3)
    # the adjugate's rows are cross products of A's columns: A^-1 = adj(A) / det(A)
    c0, c1, c2 = A[:, 0], A[:, 1], A[:, 2]
    with np.errstate(invalid="ignore", over="ignore"):  # a non-finite A: refused below
        adj = np.array([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)])
        det = float(c0 @ adj[0])
    if not (det != 0.0 and np.isfinite(det)):
        raise ValueError("singular matrix")
    return adj / det


def affine_inverse(M) -> np.ndarray:
    """The inverse of a 4x4 affine transform [A t; 0 0 0 1]: [A^-1, -A^-1 t; 0 0 0 1]."""
    M = np.asarray(M, float).reshape(4, 4)
    inv = np.eye(4)
    inv[:3, :3] = inverse3(M[:3, :3])
    inv[:3, 3] = -inv[:3, :3] @ M[:3, 3]
    return inv
