"""Adaptive sampling (tracer/adaptive.py) and the masked passes it renders with."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import tracer
from tracer.adaptive import pixel_error, render_adaptive
from tracer.scene import types as T


def scene():
    """A diffuse sphere on a floor under a point light, a constant sky: noise only where the
    sky is seen through one bounce."""
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -4, 1.0), look_at=(0, 0, 1.0), fov=40),
                   background=T.ConstantBackground(color=(0.3, 0.3, 0.3)),
                   objects=[T.Object(shape=T.Sphere(center=(0, 0, 0.5), radius=0.5),
                                     material=T.DiffuseMaterial(reflectance=(0.7, 0.3, 0.2))),
                            T.Object(shape=T.Plane(), material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)))],
                   lights=[T.PointLight(position=(1, -1, 3), intensity=10.0)],
                   render=T.RenderSettings(width=24, height=16, spp=256, integrator="path", max_depth=3))


def test_a_mask_renders_exactly_its_pixels():
    c = tracer.compile_scene(scene())
    full = tracer.render(c, spp=16)
    mask = np.zeros((16, 24), bool)
    mask[3:9, 5:17] = True
    part = tracer.render(c, spp=16, mask=mask)
    assert np.array_equal(part.image[mask], full.image[mask])       # same samples, same pixels
    assert not part.image[~mask].any()
    with pytest.raises(ValueError, match="mask must be"):
        tracer.render(c, spp=16, mask=np.ones((3, 3), bool))


def test_adaptive_pixels_are_uniform_renders_of_their_own_counts():
    c = tracer.compile_scene(scene())
    r = render_adaptive(c, threshold=0.03, min_spp=8, max_spp=256, sampler="independent")
    n = r.counts
    assert n.min() >= 8 and n.max() <= 256 and len(np.unique(n)) > 1       # it did adapt
    for count in np.unique(n):
        ref = tracer.render(c, spp=256, sample_range=(0, int(count)), sampler="independent")
        sel = n == count
        assert np.allclose(r.image[sel], ref.image[sel], rtol=1e-5, atol=1e-7)
        assert np.allclose(r.variance_of_mean[sel], ref.variance_of_mean[sel], rtol=1e-3, atol=1e-9)
    # a pixel stops once its error estimate is at the threshold (or at the cap), and the sky,
    # seen directly and without noise, stops after the first pass (where no neighbour keeps it)
    err = pixel_error(r.image, r.m2, n)
    assert np.all((err <= 0.03) | (n == 256) | _next_to(err > 0.03))
    assert (n == 8).any()


def test_adaptive_aovs_are_each_pixels_own_samples():
    """The AOVs of an adaptive render come from all of a pixel's samples, as its image does: the
    light passes, emission and environment still sum to the image, and each AOV of a pixel that took
    n samples is that of a uniform render of n (they were the first pass's alone)."""
    from tracer.result import LIGHT_PASSES
    c = tracer.compile_scene(scene())
    aovs = LIGHT_PASSES + ("emission", "environment", "normal", "albedo", "depth")
    r = render_adaptive(c, threshold=0.03, min_spp=8, max_spp=64, sampler="independent", aovs=aovs)
    a = r.aovs
    total = sum(a[f"{k}_{p}"] for k in ("diffuse", "glossy", "transmission") for p in ("direct", "indirect"))
    np.testing.assert_allclose(total + a["emission"] + a["environment"], r.image[..., :3], rtol=1e-5, atol=1e-6)
    n = r.counts
    assert len(np.unique(n)) > 2
    for count in np.unique(n):
        ref = tracer.render(c, spp=64, sample_range=(0, int(count)), sampler="independent", aovs=aovs,
                            film="importance")
        sel = n == count
        for k in aovs:
            np.testing.assert_allclose(a[k][sel], ref.aovs[k][sel], rtol=1e-4, atol=1e-6, err_msg=f"{k} at {count}")


def _next_to(active):
    a = np.pad(active, 1)
    h, w = active.shape
    return np.any([a[dy:dy + h, dx:dx + w] for dy in range(3) for dx in range(3)], axis=0)


def test_adaptive_agrees_with_a_converged_uniform_render():
    c = tracer.compile_scene(scene())
    ref = tracer.render(c, spp=4096, sampler="independent", seed=9)
    r = render_adaptive(c, threshold=0.02, min_spp=16, max_spp=2048, sampler="independent")
    assert abs(r.image.mean() / ref.image.mean() - 1) < 0.005
    rel = np.mean((r.image - ref.image) ** 2 / (ref.image ** 2 + 0.01))
    assert rel < 4 * 0.02 ** 2            # the threshold's relative error, with room for the reference's


def test_stops_by_time_and_by_target_error():
    c = tracer.compile_scene(scene())
    first_only = render_adaptive(c, threshold=1e-6, min_spp=8, max_spp=256, time_limit=1e-6)
    assert np.all(first_only.counts == 8)
    loose = render_adaptive(c, threshold=1e-6, min_spp=8, max_spp=256, target_error=1.0)
    assert np.all(loose.counts == 8)
    tight = render_adaptive(c, threshold=1e-6, min_spp=8, max_spp=64, target_error=1e-12)
    # never reached: every pixel with any noise goes to the cap (the sky has none)
    assert np.all((tight.counts == 64) | (tight.aovs["error"] <= 1e-6)) and (tight.counts == 64).any()
    with pytest.raises(ValueError, match="min_spp"):
        render_adaptive(c, min_spp=1)
    with pytest.raises(ValueError, match="time_limit"):
        render_adaptive(c, time_limit=-1.0)


def test_cli_adaptive(tmp_path):
    out = tmp_path / "a.exr"
    p = subprocess.run([sys.executable, "-m", "tracer", "render", "cornell-pbr", "--size", "24x24", "--spp", "64",
                        "--adaptive", "0.2", "--min-spp", "8", "-q", "-o", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert tracer.read_image(str(out)).shape == (24, 24, 3)
    bad = subprocess.run([sys.executable, "-m", "tracer", "render", "cornell-pbr", "--adaptive", "0.1", "--frames",
                          "1..2", "-q"], capture_output=True, text=True)
    assert bad.returncode != 0 and "one frame" in bad.stderr


def test_a_budget_goes_where_the_relative_variance_is():
    """budget mode: the mean count lands within a factor of two of the budget (counts double)
    and noisier pixels get more samples, as the sqrt(relative variance) rule says."""
    c = tracer.compile_scene(scene())
    r = render_adaptive(c, threshold=0.0, budget=32, min_spp=8, max_spp=512, sampler="independent")
    assert 32 <= r.counts.mean() <= 64
    v = (r.variance / (np.abs(r.image) + 0.01) ** 2).mean(-1)
    noisy, quiet = v > np.quantile(v, 0.9), v < np.quantile(v, 0.5)
    assert r.counts[noisy].mean() > 2 * r.counts[quiet].mean()
    with pytest.raises(ValueError, match="budget"):
        render_adaptive(c, budget=4, min_spp=8, max_spp=64)
