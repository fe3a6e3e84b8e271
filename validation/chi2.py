"""Chi-square tests of direction sampling routines, Mitsuba's recipe (mitsuba.chi2).

chi2_directions(wi, pdf_at, n): the sampled unit directions `wi` (those with a positive
pdf) histogrammed over res = (cos theta, phi) cells of the sphere, against the pdf
integrated over each cell with ires x ires midpoints (a cell's area in (cos theta, phi) is
its solid angle); cells with expected counts below 5 are pooled into one, as Mitsuba does.
Returns (p-value, fraction of the n samples that landed).  The caller corrects the
significance for the number of tests (Mitsuba: 0.01, Sidak).
"""
from __future__ import annotations

from typing import Callable

import numpy as np


def bsdf_probe(material, wo, n: int = 0, at=None, seed: int = 0, estimator_off=(), cached: bool = False):
    """One material's sampling routine and densities at a hit with normal +z, through the C
    core's bsdf_probe: n samples (wi, weight, pdf; pdf -1 marks a delta lobe) and f cos and
    the pdf at the directions `at`; estimator_off names sampling choices switched off
    (tracer.render.ESTIMATOR_CHOICES); cached: the queries share the shading point's closure
    cache, as the path tracer's queries at one vertex do."""
    from tracer.render import estimator_mask
    from tracer import _core
    from tracer.scene import types as T
    from tracer.scene.pack import pack_scene
    p = pack_scene(T.Scene(materials={"m": material}, objects=[T.Object(shape=T.Sphere(), material="m")]))
    m = p.materials[0]
    u = np.random.default_rng(seed).random((n, 3))
    wi, w, pdf = np.empty((n, 3)), np.empty((n, 3)), np.empty(n)
    at = np.zeros((0, 3)) if at is None else np.ascontiguousarray(at, float)
    f, pat = np.empty((len(at), 3)), np.empty(len(at))
    _core.bsdf_probe(m, np.ascontiguousarray(p.textures, float), tuple(wo), u, wi, w, pdf, at, f, pat,
                     estimator_mask(estimator_off), cached)
    return wi, w, pdf, f, pat


def light_probe(compiled, p, n: int = 0, at=None, seed: int = 0):
    """The path tracer's light sampling at point p of a compiled scene, through the C core's
    light_probe: n light samples (wi, pdf with the choice included, -1 for delta lights, L) and
    the density of each direction of `at`."""
    from tracer import _core
    u = np.random.default_rng(seed).random((n, 3))
    wi, pdf, L = np.empty((n, 3)), np.empty(n), np.empty((n, 3))
    at = np.zeros((0, 3)) if at is None else np.ascontiguousarray(at, float)
    pat = np.empty(len(at))
    _core.light_probe(compiled.handle, tuple(p), u, wi, pdf, L, at, pat)
    return wi, pdf, L, pat


def _midpoint_directions(c0: int, nc: int, c_total: int, p0: int, np_: int, p_total: int) -> np.ndarray:
    """Unit directions at the midpoints of cells c0 .. c0 + nc - 1 of c_total equal steps of
    cos theta over [-1, 1] and p0 .. p0 + np_ - 1 of p_total steps of phi over [0, 2 pi), row-major."""
    cu = (c0 + np.arange(nc) + 0.5) / c_total * 2 - 1
    pu = (p0 + np.arange(np_) + 0.5) / p_total * 2 * np.pi
    C, P = np.meshgrid(cu, pu, indexing="ij")
    S = np.sqrt(1 - C * C)
    return np.stack([S * np.cos(P), S * np.sin(P), C], -1).reshape(-1, 3)


def chi2_directions(wi: np.ndarray, pdf_at: Callable[[np.ndarray], np.ndarray], n: int,
                    res: tuple[int, int] = (51, 102), ires: int = 12) -> tuple[float, float]:
    from scipy import stats
    nt, nphi = res
    ct = np.clip(wi[:, 2], -1, 1)
    phi = np.mod(np.arctan2(wi[:, 1], wi[:, 0]), 2 * np.pi)
    hist, _, _ = np.histogram2d(ct, phi, bins=res, range=[[-1, 1], [0, 2 * np.pi]])
    pd = pdf_at(_midpoint_directions(0, nt * ires, nt * ires, 0, nphi * ires, nphi * ires))
    cell = (2 / (nt * ires)) * (2 * np.pi / (nphi * ires))
    expected = (pd.reshape(nt, ires, nphi, ires).sum((1, 3)) * cell) * n
    hist, expected = hist.ravel(), expected.ravel()
    # a cell that an edge of the density (a light's silhouette) just clips can hold samples while
    # all its midpoints miss: integrate those cells again on a grid 16 times finer each way
    for c in np.flatnonzero((expected == 0) & (hist > 0)):
        i, j, k = divmod(c, nphi) + (16 * ires,)
        dirs = _midpoint_directions(i * k, k, nt * k, j * k, k, nphi * k)
        expected[c] = pdf_at(dirs).sum() * (2 / (nt * k)) * (2 * np.pi / (nphi * k)) * n
    if np.any((expected == 0) & (hist > 0)):
        raise AssertionError("samples where the pdf is zero")
    order = np.argsort(expected)
    e, h = expected[order], hist[order]
    small = e < 5
    e2 = np.concatenate([[e[small].sum()], e[~small]]) if small.any() else e
    h2 = np.concatenate([[h[small].sum()], h[~small]]) if small.any() else h
    keep = e2 > 0
    chi = float(((h2[keep] - e2[keep]) ** 2 / e2[keep]).sum())
    dof = int(keep.sum()) - 1
    return float(stats.chi2.sf(chi, dof)), float(hist.sum() / n)
