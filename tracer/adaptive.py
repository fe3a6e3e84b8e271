"""Adaptive sampling: skip the samples a pixel does not need.

render_adaptive renders in passes over one sample budget (the strata are laid out for
max_spp, each pixel's samples are a prefix of its sequence, so a pixel that stops early is
an ordinary, unbiased render with fewer samples): a first pass of min_spp samples
everywhere, then passes that double each still-active pixel's count.  After a pass a
pixel's error is its estimated relative standard error,

    e = max over R, G, B of sqrt(M2 / (n (n - 1))) / (mean + 0.01)

(the 0.01 keeps dark pixels, where relative noise is meaningless, from running forever: the
relMSE's epsilon), and a pixel is done once e <= threshold, unless a neighbour in its 3 x 3
window is not (a window, as Cycles filters its error, so an isolated lucky low-variance
estimate does not stop a noisy region).  Deciding to stop from the samples themselves leaves
a bias of the order of the noise that remains; it is what every adaptive renderer accepts.
The passes draw each sample's place from the pixel filter around its own pixel (film
"importance", tracer/csrc/film.h), so a pixel's samples reach only that pixel and the passes'
films add pixel by pixel.

With a budget instead of a threshold (a mean number of samples per pixel), a pixel's target
count is the relMSE-optimal share of it, proportional to the square root of its relative
variance (budget_targets), and it is sampled until it reaches it.

Stops: every pixel done, max_spp reached, time_limit seconds (a pass that would overrun it at
the last pass's rate is not started), or target_error reached by the image's estimated
relMSE (the mean of e^2 over the pixels, an estimate of the relMSE against the converged
image).
"""
from __future__ import annotations

import time
from typing import Optional

import numpy as np

from .render import CompiledScene, compile_scene, render
from .result import FILM_W, FILTERED_AOVS, RenderResult, develop, film_alpha, filtered_mean

EPS = 0.01


def pixel_error(mean: np.ndarray, m2: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The estimated relative standard error of each pixel's mean (see the module text)."""
    nn = np.maximum(n.astype(np.float64), 2.0)[..., None]
    sigma = np.sqrt(np.maximum(m2, 0.0) / (nn * (nn - 1.0)))
    return (sigma / (np.abs(mean) + EPS)).max(axis=-1)




def _box3(a: np.ndarray) -> np.ndarray:
    """The mean over each pixel's 3 x 3 window (edges repeated)."""
    p = np.pad(np.asarray(a, np.float64), 1, mode="edge")
    h, w = a.shape
    return sum(p[dy:dy + h, dx:dx + w] for dy in range(3) for dx in range(3)) / 9.0


def _dilate(active: np.ndarray) -> np.ndarray:
    """A pixel stays active where any pixel of its 3 x 3 window is."""
    return _box3(active) > 0.0


def budget_targets(mean: np.ndarray, m2: np.ndarray, n: np.ndarray, budget: float) -> np.ndarray:
    """Each pixel's share of a mean budget of samples that minimises the image's expected
    relMSE: minimising sum_p v_p / n_p (v_p a pixel's per-sample relative variance) under
    sum_p n_p = budget x pixels gives n_p proportional to sqrt(v_p) (a Lagrange multiplier;
    the pixels' costs are taken as equal).  sqrt(v_p) is averaged over the 3 x 3 window."""
    nn = np.maximum(n.astype(np.float64), 2.0)[..., None]
    v = (np.maximum(m2, 0.0) / (nn - 1.0) / (np.abs(mean) + EPS) ** 2).mean(axis=-1)
    s = _box3(np.sqrt(v))
    return budget * s / max(float(s.mean()), 1e-300)


def render_adaptive(scene, *, threshold: float = 0.01, min_spp: int = 16, max_spp: Optional[int] = None,
                    time_limit: Optional[float] = None, target_error: Optional[float] = None,
                    budget: Optional[float] = None,
                    width: Optional[int] = None, height: Optional[int] = None, **kw) -> RenderResult:
    """Render with adaptive sampling; kw as tracer.render (integrator, seed, sampler, threads,
    max_depth, ...).  The result's counts hold each pixel's samples and its aovs["error"] the
    final per-pixel error estimate; result.samples is the mean count.  With budget (mean
    samples per pixel) the threshold is not used: the samples go where they lower the image's
    relMSE most (budget_targets), re-estimated after every pass."""
    compiled = scene if isinstance(scene, CompiledScene) else compile_scene(scene)
    rs = compiled.scene.render
    max_spp = int(max_spp or rs.spp)
    width = int(width or rs.width)
    height = int(height or rs.height)
    if not 2 <= min_spp <= max_spp:
        raise ValueError(f"min_spp must be in [2, max_spp = {max_spp}], got {min_spp}")
    if not threshold > 0.0 and target_error is None and budget is None:
        raise ValueError(f"threshold must be > 0, got {threshold}")
    if budget is not None and not min_spp <= budget <= max_spp:
        raise ValueError(f"budget must be in [min_spp, max_spp] = [{min_spp}, {max_spp}], got {budget}")
    if time_limit is not None and not time_limit > 0.0:
        raise ValueError(f"time_limit must be > 0 seconds, got {time_limit}")
    if target_error is not None and not target_error > 0.0:
        raise ValueError(f"target_error must be > 0, got {target_error}")
    if "sample_range" in kw or "region" in kw or "mask" in kw:
        raise ValueError("render_adaptive chooses the sample ranges and masks itself (no region either)")
    if compiled.scene.render.region is not None:
        raise ValueError("render.region: a crop window is not rendered adaptively (render it without --adaptive)")
    if kw.get("film", "importance") != "importance":
        raise ValueError("render_adaptive draws each sample's place from the pixel filter (film='importance'): "
                         "a splat would weigh the filter by how many samples each neighbour got")
    kw["film"] = "importance"
    t0 = time.perf_counter()
    first = render(compiled, width=width, height=height, spp=max_spp, sample_range=(0, min_spp), **kw)
    film = first.film.copy()
    mean = first.image.astype(np.float64)
    m2 = first.m2.astype(np.float64)
    n = np.full((height, width), min_spp, np.int64)
    aovs = dict(first.aovs)
    # the passes' AOVs gathered as the image is: the filtered passes (light passes, emission,
    # environment) by their sums of w x over the film's sum w, normal and albedo as each pixel's
    # sample mean, depth the nearest; the object index stays the first pass's
    sums = {k: first.aovs[k].astype(np.float64) * first.film[..., FILM_W][..., None]
            for k in FILTERED_AOVS if k in aovs}
    passes = [(min_spp, width * height, first.seconds)]
    cancelled = first.cancelled
    while not cancelled:
        err = pixel_error(mean, m2, n)
        if target_error is not None and float(np.mean(err ** 2)) <= target_error:
            break
        if budget is not None:
            active = n < budget_targets(mean, m2, n, budget)
        else:
            active = _dilate(err > threshold) if threshold > 0 else np.ones_like(err, bool)
        active &= n < max_spp
        if not active.any():
            break
        begin = int(n[active].min())          # all active pixels share their count (doubling)
        end = min(max_spp, 2 * begin)
        todo = active & (n == begin)
        if time_limit is not None:
            rate = passes[-1][2] / max(passes[-1][0] * passes[-1][1], 1)   # seconds per sample
            if time.perf_counter() - t0 + rate * (end - begin) * int(todo.sum()) > time_limit:
                break
        r = render(compiled, width=width, height=height, spp=max_spp, sample_range=(begin, end), mask=todo, **kw)
        cancelled = r.cancelled
        film += r.film           # the pass's samples: only the pixels it rendered have any
        for k in sums:
            sums[k] += r.aovs[k] * r.film[..., FILM_W][..., None]
        k_new = np.where(todo, end - begin, 0)
        for k in ("normal", "albedo"):
            if k in aovs:
                aovs[k] = np.where(todo[..., None], (aovs[k] * n[..., None] + r.aovs[k] * k_new[..., None])
                                   / (n + k_new)[..., None], aovs[k]).astype(np.float32)
        if "depth" in aovs:
            aovs["depth"] = np.where(todo, np.minimum(aovs["depth"], r.aovs["depth"]), aovs["depth"])
        n = n + k_new
        mean, m2 = develop(film, n)
        passes.append((end - begin, int(todo.sum()), r.seconds))
    err = pixel_error(mean, m2, n)
    aovs["error"] = err.astype(np.float32)
    for k, v in sums.items():
        aovs[k] = filtered_mean(v, film)
    if "alpha" in aovs:
        aovs["alpha"] = film_alpha(film)
    return RenderResult(image=mean.astype(np.float32), m2=m2.astype(np.float32), samples=int(round(n.mean())),
                        spp=max_spp, sample_range=(0, int(n.max())), aovs=aovs,
                        seconds=time.perf_counter() - t0, integrator=first.integrator, seed=first.seed,
                        scene_hash=compiled.hash, cancelled=cancelled, counts=n.astype(np.int32), film=film)


__all__ = ["render_adaptive", "pixel_error"]
