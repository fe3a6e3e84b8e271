"""The sample patterns (tracer/csrc/rng.h): the Owen-scrambled Sobol' sampler's (0, 2)-net
property, its decorrelation across dimension pairs, the variance-against-spp slope of every
sampler on a smooth integrand, and the path tracer unbiased with each."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G


def points(count, dim, pixel, seed=1, sobol=True):
    return np.array(_core.stratified_2d(count, 1, dim, pixel, seed, sobol))


@pytest.mark.parametrize("k", [1, 3, 5, 8, 10])
def test_sobol_pairs_are_0_2_nets(k):
    """2^k samples of a pixel put exactly one point in each of the 2^k elementary intervals of
    every shape 2^-a x 2^-(k-a), in every dimension pair (the scrambles and the shuffle keep
    the net), and so do the next 2^k (a cluster pass's slice of one sequence)."""
    n = 2 ** k
    for dim in (0, 1, 64, 70):
        for first in (0, n):
            p = np.array(_core.stratified_2d(2 * n, 1, dim, 11, 3, True))[first:first + n]
            for a in range(k + 1):
                gx, gy = 2 ** a, 2 ** (k - a)
                cells = np.floor(p[:, 0] * gx) * gy + np.floor(p[:, 1] * gy)
                assert len(np.unique(cells)) == n, (k, dim, first, a)


def test_the_net_test_rejects_independent_points():
    """The check has power: 64 independent uniform points are no (0, 2)-net (some 8 x 8 cell,
    some 1/64 strip holds two)."""
    q = np.random.default_rng(0).random((64, 2))
    assert len(np.unique(np.floor(q[:, 0] * 8) * 8 + np.floor(q[:, 1] * 8))) < 64
    assert len(np.unique(np.floor(q[:, 0] * 64))) < 64


def test_sobol_pairs_are_decorrelated():
    """Two dimension pairs of one pixel, and one pair of two pixels, are unrelated patterns:
    their coordinates' correlation over many pixels is that of independent numbers."""
    n, pixels = 16, 2000
    a = np.array([points(n, 2, px) for px in range(pixels)])
    b = np.array([points(n, 3, px) for px in range(pixels)])
    c = np.array([points(n, 2, px + pixels) for px in range(pixels)])
    for other in (b, c):
        r = np.corrcoef(a[..., 0].ravel(), other[..., 0].ravel())[0, 1]
        assert abs(r) < 4 / math.sqrt(n * pixels), r
    # each point is uniform over the pixels: its mean and variance those of U(0, 1)
    assert abs(a[:, 5, 0].mean() - 0.5) < 4 * math.sqrt(1 / 12 / pixels)


def _slope(sobol, independent=False):
    """log-log slope of the variance of the N-point estimate of a smooth integral against N."""
    f = lambda p: np.exp(p[..., 0]) * np.sin(math.pi * p[..., 1]) ** 2
    ns, var = [4, 16, 64, 256], []
    for n in ns:
        if independent:
            est = f(np.random.default_rng(n).random((400, n, 2))).mean(1)
        else:
            est = np.array([f(points(n, 5, px, sobol=sobol)).mean() for px in range(400)])
        var.append(est.var())
    return np.polyfit(np.log(ns), np.log(var), 1)[0]


@pytest.mark.parametrize("sobol,bound", [(False, 1.15), (True, 1.4)])
def test_a_pixels_dimensions_are_paired_at_random(sobol, bound):
    """Which point of one dimension pair a sample takes tells nothing of which it takes in another
    (the padding): a 4-D integrand coupling two pairs, averaged over a pixel's 16 samples, has the
    variance it has with the second pair's points dealt to the samples at random.  Measured 1.02-1.06x
    stratified (Kensler's permutation; 1.8x with our earlier hash, whose permutations of 16 shared
    their low bits), 1.1-1.25x Sobol' (its index shuffle is a nested scramble, not any permutation;
    Mitsuba's ldsampler 1.25x, its multijitter 0.93x)."""
    rng = np.random.default_rng(0)

    def f(a, b):
        return np.sin(3 * a[:, 0] + 2 * b[:, 0]) + (a[:, 1] > b[:, 1]) + np.exp(a[:, 0] * b[:, 1])
    for d0, d1 in ((0, 67), (65, 71)):
        paired, dealt = [], []
        for px in range(2000):
            a, b = points(16, d0, px, 1000, sobol), points(16, d1, px, 1000, sobol)
            paired.append(f(a, b).mean())
            dealt.append(f(a, b[rng.permutation(16)]).mean())
        assert np.var(paired) < bound * np.var(dealt), (d0, d1, np.var(paired) / np.var(dealt))


def test_variance_falls_faster_than_one_over_n_with_the_stratified_patterns():
    """On a smooth 2-D integrand the estimate's variance falls as N^-1 with independent points,
    as N^-2 with the multi-jittered strata (jittered sampling's rate) and at least as fast with
    the scrambled Sobol' points (Owen's nets: N^-3 up to a log)."""
    assert -1.2 < _slope(False, independent=True) < -0.8
    assert _slope(False) < -1.6    # measured -1.8
    assert _slope(True) < -2.3     # measured -2.7


def _scene(sampler):
    quad = G.quads([[(-0.5, -0.5, 2), (-0.5, 0.5, 2), (0.5, 0.5, 2), (0.5, -0.5, 2)]])
    floor = G.quads([[(-3, -3, 0), (3, -3, 0), (3, 3, 0), (-3, 3, 0)]])
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -4, 3), look_at=(0, 0, 0), fov=40),
                   objects=[T.Object(shape=T.Mesh(data=floor, smooth=False), material=T.PrincipledMaterial(roughness=0.4)),
                            T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                                     emitter=T.AreaEmitter(radiance=(8.0, 8.0, 8.0))),
                            T.Object(shape=T.Sphere(center=(0.6, 0.3, 0.4), radius=0.4), material=T.DiffuseMaterial())],
                   render=T.RenderSettings(width=16, height=12, spp=64, integrator="path", max_depth=4, sampler=sampler))


def test_the_path_tracer_is_unbiased_and_less_noisy_with_sobol():
    """Sobol' against independent numbers on a small lit scene: the same image (Welch's t on
    the mean of eight renders each, at 1 %) with a lower variance across renders."""
    from scipy import stats
    imgs = {s: np.stack([tracer.render(_scene(s), seed=k).image for k in range(8)]) for s in ("sobol", "independent")}
    a, b = (imgs[s].reshape(8, -1).mean(1) for s in ("sobol", "independent"))
    t, p = stats.ttest_ind(a, b, equal_var=False)
    assert p > 0.01, (a.mean(), b.mean(), p)
    assert imgs["sobol"].var(0).mean() < 0.7 * imgs["independent"].var(0).mean()


def _inward_box(r=1.0):
    """A cube of half-size r whose faces face inward (their normals point to its centre)."""
    faces = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            a, b = [k for k in range(3) if k != axis]
            quad = []
            for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis], p[a], p[b] = sign * r, u * r, v * r
                quad.append(tuple(p))
            n = np.cross(np.subtract(quad[1], quad[0]), np.subtract(quad[2], quad[0]))
            faces.append(quad if n[axis] * sign < 0 else quad[::-1])
    return G.quads(faces)


@pytest.mark.parametrize("sampler", ["stratified", "sobol"])
def test_russian_roulette_draws_from_the_sampler_at_every_depth(sampler):
    """Inside a closed box of albedo 1/2 that emits radiance 1 inward from every face, every
    vertex sees radiance 1: L = 1 + 1/2 + 1/4 + ... = 2, and the roulette (from the first
    bounce on, survival 1/2 each time) is most of the noise.  Its numbers come from the
    sampler's own dimensions, one per depth, so a pixel's 16 samples split evenly at each
    roulette and the pixel's spread over seeds is well below the independent sampler's (measured
    0.4-0.55x over 128 seeds, 16 and 64 spp); drawn from the independent stream it is the same
    (1.0x: here nothing else in a path depends on its numbers)."""
    box = T.Object(shape=T.Mesh(data=_inward_box(), smooth=False), material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)),
                   emitter=T.AreaEmitter(radiance=(1.0, 1.0, 1.0)))
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 1, 0), fov=40), objects=[box],
                render=T.RenderSettings(width=4, height=4, spp=16, integrator="path", max_depth=64, rr_depth=1))
    c = tracer.compile_scene(s)
    def spread(smp):
        imgs = np.stack([tracer.render(c, seed=k, sampler=smp).image[..., 0] for k in range(64)])
        return imgs.mean(), imgs.var(0, ddof=1).mean()
    mean_i, var_i = spread("independent")
    mean_s, var_s = spread(sampler)
    assert mean_i == pytest.approx(2.0, rel=0.05) and mean_s == pytest.approx(2.0, rel=0.05)
    assert var_s < 0.75 * var_i, (var_s, var_i)
