"""The light tree (tracer/csrc/lights/light_tree.c): past TR_SPATIAL_LIGHTS lights the path
tracer's light choice walks a tree of bounding spheres and emission cones.  Its bounds must be
conservative (a light that can reach a point keeps a positive probability there, or the image
loses its light), the walk must draw each light with the probability the MIS weights use, and it
must keep the image unbiased while cutting the noise of the choice by power alone."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G


def _emitter(shape, radiance):
    return T.Object(shape=shape, material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                    emitter=T.AreaEmitter(radiance=tuple(radiance)))


def _square(x, y, z, h, down=True):
    c = [(x - h, y - h, z), (x - h, y + h, z), (x + h, y + h, z), (x + h, y - h, z)]
    return T.Mesh(data=G.quads([c if down else c[::-1]]), smooth=False)


def many_lights(seed=0, spheres=200, points=60, spots=30, quads=30, disks=10, sun=True, env=False, size=10.0,
                floor=True, spp=16):
    """A floor under lights of every bounded kind scattered over it (spheres, one-sided quads facing
    down or up, facing disks, point and spot lights), with a sun and an image world if asked."""
    rng = np.random.default_rng(seed)
    objs = []
    if floor:
        objs.append(T.Object(shape=_square(0, 0, 0, size, down=False), material=T.DiffuseMaterial(reflectance=(0.6,) * 3)))
    for _ in range(spheres):
        x, y = rng.uniform(-size, size, 2)
        objs.append(_emitter(T.Sphere(center=(x, y, rng.uniform(0.2, 1.5)), radius=rng.uniform(0.02, 0.1)),
                             rng.uniform(5, 50, 3)))
    for i in range(quads):
        x, y = rng.uniform(-size, size, 2)
        objs.append(_emitter(_square(x, y, rng.uniform(1.0, 3.0), rng.uniform(0.1, 0.4), down=i % 4 != 0),
                             rng.uniform(1, 10, 3)))
    for _ in range(disks):
        x, y = rng.uniform(-size, size, 2)
        objs.append(_emitter(T.FacingDisk(center=(x, y, rng.uniform(0.5, 2.0)), radius=0.1), rng.uniform(5, 20, 3)))
    lights = [T.PointLight(position=(*rng.uniform(-size, size, 2), rng.uniform(0.3, 2.0)), intensity=float(rng.uniform(1, 20)))
              for _ in range(points)]
    for _ in range(spots):
        x, y = rng.uniform(-size, size, 2)
        lights.append(T.SpotLight(position=(x, y, 2.0), look_at=(x + rng.uniform(-1, 1), y + rng.uniform(-1, 1), 0),
                                  intensity=float(rng.uniform(10, 50)), cutoff_angle=float(rng.uniform(10, 40)),
                                  beam_width=5.0))
    if sun:
        lights.append(T.DirectionalLight(direction=(0.3, 0.2, -1.0), irradiance=0.5))
    bg = T.ConstantBackground(color=(0, 0, 0))
    if env:
        bg = T.EnvmapBackground(pixels=np.random.default_rng(1).uniform(0, 0.2, (16, 32, 3)).astype(np.float32))
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -size * 1.2, size * 0.8), look_at=(0, 0, 0), fov=50),
                   objects=objs, lights=lights, background=bg,
                   render=T.RenderSettings(width=32, height=24, spp=spp, integrator="path", max_depth=3))


def _points(n, size=10.0, seed=3):
    """Shading points over and above the floor, half of them with a random shading normal."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        p = (float(rng.uniform(-size, size)), float(rng.uniform(-size, size)), float(rng.uniform(-0.5, 3.5)))
        nrm = rng.normal(size=3)
        out.append((p, tuple(nrm / np.linalg.norm(nrm)) if i % 2 else (0.0, 0.0, 0.0)))
    return out


@pytest.mark.parametrize("env", [False, True], ids=["sun", "sun-and-map"])
def test_the_tree_keeps_every_light_that_can_reach_a_point(env):
    """At points all over the scene, with and without a shading normal, the tree's probability of
    each light is positive exactly where the light's own importance is (a light that can reach the
    point), and the probabilities sum to at most 1 (a walk may end where no light of a node
    reaches the point).  An unconservative node bound (a cone or a facing test without the
    bounding sphere's angle) zeroes a light that lights the point."""
    c = tracer.compile_scene(many_lights(env=env))
    st = c.stats()
    assert st["light_choice"] == 2 and st["light_tree_nodes"] == 2 * 330 - 1     # the bounded lights
    for p, n in _points(200):
        prob = np.array(_core.light_choice(c.handle, p, n))
        imp = np.array(_core.light_importance(c.handle, p, n))
        assert np.array_equal(prob > 0, imp > 0), (p, n, np.flatnonzero((prob > 0) != (imp > 0)))
        assert prob.sum() <= 1 + 1e-12
    # (and the walk's dead ends are rare: over these points it reaches a light most of the time)
    total = np.mean([sum(_core.light_choice(c.handle, p, n)) for p, n in _points(50, seed=9)])
    assert total > 0.7


def test_the_walk_draws_each_light_with_the_probability_the_weights_use():
    """tr_light_pick's draws at a floor point: each draw reports exactly the probability that
    tr_light_choice (what the emission hits' MIS weights use) gives the light, and the histogram
    of 200k draws fits those probabilities (chi-square)."""
    from scipy import stats
    c = tracer.compile_scene(many_lights(env=True))
    p, n = (1.0, 2.0, 0.0), (0.0, 0.0, 1.0)
    u = np.random.default_rng(4).random(200_000)
    k, pr = np.empty_like(u), np.empty_like(u)
    _core.light_pick(c.handle, p, u, k, pr, n)
    choice = np.array(_core.light_choice(c.handle, p, n))
    ok = k >= 0
    assert ok.mean() == pytest.approx(choice.sum(), abs=5e-3)
    np.testing.assert_allclose(pr[ok], choice[k[ok].astype(int)], rtol=1e-12)
    counts = np.bincount(k[ok].astype(int), minlength=len(choice))
    expect = choice * len(u)
    big = expect > 5
    chi2 = ((counts[big] - expect[big]) ** 2 / expect[big]).sum()
    pooled_o, pooled_e = counts[~big].sum(), expect[~big].sum()
    chi2 += (pooled_o - pooled_e) ** 2 / max(pooled_e, 1e-300)
    failed = (~ok).sum() - len(u) * (1 - choice.sum())
    chi2 += failed ** 2 / (len(u) * (1 - choice.sum()))
    assert stats.chi2.sf(chi2, big.sum() + 1) > 0.01


def test_light_sampling_through_the_tree_matches_the_density_the_weights_use():
    """The light samples' pdfs (the tree's walk, then the light's own sampling) equal the density
    tr_area_pdf gives their directions, with the choice computed again from the tree.  The lights
    are 400 quads of a jittered grid in one plane facing down, so that none hides another from the
    points below: the ray of every sample meets the light that drew it."""
    from validation.chi2 import light_probe
    rng = np.random.default_rng(6)
    quads = []
    for i in range(20):
        for j in range(20):
            x, y = -10 + i + rng.uniform(0.3, 0.7), -10 + j + rng.uniform(0.3, 0.7)
            quads.append(_emitter(_square(x, y, 3.0, rng.uniform(0.05, 0.25)), rng.uniform(1, 10, 3)))
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, -5, 0), look_at=(0, 0, 0), fov=40), objects=quads,
                lights=[], background=T.ConstantBackground(color=(0, 0, 0)), render=T.RenderSettings(width=4, height=4))
    c = tracer.compile_scene(s)
    assert c.stats()["light_choice"] == 2
    for p in [(0.5, -0.3, 0.0), (-6.0, 4.0, 1.0), (9.0, 12.0, 2.5), (30.0, 0.0, -4.0)]:
        wi, pdf, _, _ = light_probe(c, p, 20_000, seed=2)
        ok = pdf > 0
        assert ok.mean() > 0.5
        _, _, _, at = light_probe(c, p, at=wi[ok])
        np.testing.assert_allclose(at, pdf[ok], rtol=1e-6)


def test_the_tree_keeps_the_image_and_takes_the_noise_of_the_choice_by_power():
    """Three hundred lights over a floor: the image with the tree and with the choice by power alone
    (light_tree off) agree within noise (Welch's t-test on eight renders' block means and image
    means, 1 % Sidak-corrected), and the tree's renders have at most a third of the variance
    (measured about 7x less)."""
    from validation.metrics import same_blocks
    s = many_lights(sun=False, spp=16)
    on, off = tracer.compile_scene(s), tracer.compile_scene(s, estimator_off=("light_tree",))
    assert on.stats()["light_choice"] == 2 and off.stats()["light_choice"] == 0
    k = 8
    ra = [tracer.render(on, seed=i).image for i in range(k)]
    rb = [tracer.render(off, seed=100 + i).image for i in range(k)]
    p, alpha = same_blocks(ra, rb)
    assert p > alpha, (p, alpha)
    var_on = np.stack([x[..., :3] for x in ra]).var(0, ddof=1).mean()
    var_off = np.stack([x[..., :3] for x in rb]).var(0, ddof=1).mean()
    assert var_off > 3 * var_on, (var_on, var_off)


@pytest.mark.parametrize("layout", ["one point", "a line", "a cloud"])
def test_degenerate_light_sets_build_a_tree_whose_ways_fit_64_bits(layout):
    """Thousands of lights at one point, on a line, or in a cloud: the tree builds (the split falls
    back to the median where buckets cannot split, and by depth 32 always), stays at most 63
    deep, and chooses among lights at one point uniformly."""
    rng = np.random.default_rng(0)
    n = 3000
    if layout == "one point":
        pos = np.tile([[1.0, 2.0, 3.0]], (n, 1))
    elif layout == "a line":
        pos = np.column_stack([np.geomspace(1e-3, 1e3, n), np.zeros(n), np.zeros(n)])
    else:
        pos = rng.normal(size=(n, 3)) * np.geomspace(1e-3, 1e2, n)[:, None]
    lights = [T.PointLight(position=tuple(map(float, q)), intensity=1.0) for q in pos]
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, -5, 0), look_at=(0, 0, 0), fov=40), objects=[], lights=lights,
                background=T.ConstantBackground(color=(0, 0, 0)), render=T.RenderSettings(width=4, height=4, spp=1))
    c = tracer.compile_scene(s)
    st = c.stats()
    assert st["light_choice"] == 2 and st["light_tree_nodes"] == 2 * n - 1
    assert st["light_tree_depth"] <= 63
    prob = np.array(_core.light_choice(c.handle, (0.0, -5.0, 0.0)))
    assert prob.sum() == pytest.approx(1.0, abs=1e-9)
    if layout == "one point":
        np.testing.assert_allclose(prob, 1.0 / n, rtol=1e-9)
        assert st["light_tree_depth"] <= math.ceil(math.log2(n))
