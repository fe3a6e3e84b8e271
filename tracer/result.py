"""A render's result and the exact ways to combine results (no C: usable without the core).

A render's film holds, per pixel, the sums of its samples' filter weights w and radiances L
(FILM_CHANNELS: sum w, sum w L, sum w^2, sum w^2 L, sum w^2 L^2; tracer/csrc/film.h): the
pixel is V = sum w L / sum w, and the variance of V is estimated by the delta method as
Q / ((sum w)^2 - sum w^2), Q = sum w^2 (L - V)^2, which for the box filter (w = 1) is the
familiar M2 / (n (n - 1)).  RenderResult holds the image, an M2 that gives that variance
through the usual formulas, and the film; merge() combines renders of disjoint sample ranges
by adding films (exact to rounding), assemble() pastes crop-window renders into one image.
tracer.cluster merges on the client with these, where the C core need not load.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Iterable, Optional

import numpy as np


@dataclass
class RenderResult:
    """A render: `image` (H, W, 3) float32 linear RGB, the per-pixel mean of the samples."""
    image: np.ndarray
    m2: np.ndarray            # (H, W, 3) sum of squared deviations of the samples (Welford)
    samples: int              # samples per pixel in this result
    spp: int                  # the render's full budget (strata are laid out for it)
    sample_range: tuple[int, int]
    aovs: dict[str, np.ndarray] = field(default_factory=dict)
    seconds: float = 0.0
    integrator: str = "whitted"
    seed: int = 0
    scene_hash: str = ""
    cancelled: bool = False
    region: Optional[tuple[int, int, int, int]] = None   # (x0, y0, x1, y1) when the image is a crop window
    counts: Optional[np.ndarray] = None   # (H, W) samples of each pixel where they differ (adaptive sampling)
    film: Optional[np.ndarray] = None     # (H, W, FILM_CHANNELS) float64 accumulators (module text)

    def _n(self):
        return self.samples if self.counts is None else self.counts.astype(np.float64)[..., None]

    @property
    def variance(self) -> np.ndarray:
        """Per-sample variance estimate M2 / (n - 1) per pixel and channel."""
        return self.m2 / np.maximum(self._n() - 1, 1)

    @property
    def variance_of_mean(self) -> np.ndarray:
        """Variance of each pixel's mean estimated as for independent samples, M2 / (n (n - 1)).

        Exact in expectation with sampler="independent"; with the default stratified
        sampler the true variance is lower, so this is an upper bound."""
        n = self._n()
        return self.m2 / np.maximum(n * (n - 1), 1)

    def metadata(self) -> dict:
        return {"spp": self.samples, "integrator": self.integrator, "seconds": round(self.seconds, 4),
                "scene_hash": self.scene_hash, "seed": self.seed}


# The film's channels, in tracer/csrc/film.h's order (tracer.render checks the C core agrees).
FILM_W, FILM_WL, FILM_W2, FILM_W2L, FILM_W2L2, FILM_WA = 0, slice(1, 4), 4, slice(5, 8), slice(8, 11), 11
FILM_CHANNELS = 12


# Cycles' light passes (path integrator), in the C core's order (tracer/csrc/render.h, TR_LOBE_PASSES:
# RGB each): the light that reaches the camera through the first hit's diffuse, glossy or transmission
# lobes, after one bounce (direct) or more (indirect), and each kind's albedo there (color).  Unlike
# Cycles' passes the light is not divided by the colour (so passes merge as the image does): with any
# pixel filter (each is filtered as the image is), and but for light through masks, image = the six
# light passes + emission + environment; Blender's Diffuse Direct is
# divided_light_pass(aovs, "diffuse_direct").
LIGHT_PASSES = tuple(f"{k}_{p}" for k in ("diffuse", "glossy", "transmission") for p in ("direct", "indirect", "color"))
# the AOVs splatted with the image's film weights (filtered_mean): they merge by each film's sum w
FILTERED_AOVS = ("emission", "environment") + LIGHT_PASSES


def light_pass_color(name: str) -> str:
    """The colour pass a light pass is divided by: diffuse_direct -> diffuse_color."""
    return name.rsplit("_", 1)[0] + "_color"


def divided_light_pass(aovs: dict, name: str) -> np.ndarray:
    """A light pass as Cycles writes it (Diffuse Direct and the like): the light pass
    (LIGHT_PASSES) divided by its kind's colour pass, 0 where the colour is 0."""
    light, color = aovs[name], aovs[light_pass_color(name)]
    out = np.zeros_like(light)
    np.divide(light, color, out=out, where=color != 0)
    return out


def filtered_mean(sums: np.ndarray, film: np.ndarray) -> np.ndarray:
    """A pass filtered as the image is: its sums of w x (H, W, C), splatted with the image's film
    weights, over the film's sum w (0 where no sample reached)."""
    w = film[..., FILM_W][..., None]
    return np.divide(sums, w, out=np.zeros(sums.shape, np.float32), where=w != 0.0, casting="unsafe")


def film_alpha(film: np.ndarray) -> np.ndarray:
    """The alpha AOV of a film whose render asked for it: sum w a / sum w, filtered as the image."""
    w = film[..., FILM_W]
    return np.where(w != 0.0, film[..., FILM_WA] / np.where(w != 0.0, w, 1.0), 0.0).astype(np.float32)


def develop(film: np.ndarray, n, alpha: bool = False):
    """A film's image V = sum w L / sum w (0 where no sample reached) and the M2 that gives its
    variance estimate through variance_of_mean = M2 / (n (n - 1)): M2 = n (n - 1) Q / ((sum w)^2
    - sum w^2) (0 where a single sample decides the pixel); n the samples per pixel, a number
    or an (H, W) array of counts.  With alpha, also film_alpha's image.  The C core does it
    (tracer/csrc/film.c, tr_film_develop) where it loads; numpy here otherwise, the same
    formula (tests/test_film.py holds them equal)."""
    film = np.ascontiguousarray(film, np.float64)
    shape = film.shape[:-1]
    core = _core_or_none()
    if core is not None:
        image, m2 = np.empty(shape + (3,), np.float32), np.empty(shape + (3,), np.float32)
        a = np.empty(shape, np.float32) if alpha else None
        counts = None if np.ndim(n) == 0 else np.ascontiguousarray(n, np.int32)
        core.film_develop(film, float(n) if counts is None else 0.0, counts, image, m2, a)
        return (image, m2, a) if alpha else (image, m2)
    return develop_numpy(film, n, alpha)


def _core_or_none():
    try:
        from . import _core
    except ImportError:          # a client without the C core (tracer.cluster's)
        return None
    return _core


def develop_numpy(film: np.ndarray, n, alpha: bool = False):
    """develop() in numpy."""
    w = film[..., FILM_W][..., None]
    safe = np.where(w != 0.0, w, 1.0)
    v = np.where(w != 0.0, film[..., FILM_WL] / safe, 0.0)
    q = film[..., FILM_W2L2] - 2.0 * v * film[..., FILM_W2L] + v * v * film[..., FILM_W2][..., None]
    den = w * w - film[..., FILM_W2][..., None]
    ok = (den > 1e-12 * w * w) & (w * w > 0.0)
    var = np.where(ok & (q > 0.0), q / np.where(ok, den, 1.0), 0.0)
    nn = np.asarray(n, np.float64)
    if nn.ndim == 2:
        nn = nn[..., None]
    with np.errstate(over="ignore"):          # beyond float's range: inf, as a float sum would be
        out = v.astype(np.float32), (var * nn * np.maximum(nn - 1.0, 0.0)).astype(np.float32)
    return out + (film_alpha(film),) if alpha else out


def merge(a: RenderResult, b: RenderResult) -> RenderResult:
    """Combine two renders of disjoint sample ranges: their films add (exact up to rounding, in
    any order); results without a film merge by the parallel Welford formula.

    AOVs: depth takes the minimum, normal and albedo the sample-weighted mean, object the
    one of the lower sample range; the passes filtered as the image is (FILTERED_AOVS) are
    weighed by each film's sum w, so that they merge as the image does.
    """
    if a.region != b.region:
        raise ValueError(f"merge needs renders of the same region, got {a.region} and {b.region}")
    if a.counts is not None or b.counts is not None:
        raise ValueError("merge combines uniform renders; an adaptive render's passes merge in tracer.adaptive")
    na, nb = a.samples, b.samples
    n = na + nb
    film = None
    if a.film is not None and b.film is not None:
        film = a.film + b.film
        mean, m2 = develop(film, n)
    else:
        delta = b.image.astype(np.float64) - a.image
        mean = a.image + delta * (nb / n)
        m2 = a.m2.astype(np.float64) + b.m2 + delta * delta * (na * nb / n)
    lo, hi = (a, b) if a.sample_range[0] <= b.sample_range[0] else (b, a)
    aovs = {}
    for k in set(a.aovs) & set(b.aovs):
        if k == "depth":
            aovs[k] = np.minimum(a.aovs[k], b.aovs[k])
        elif k == "alpha" and film is not None:
            aovs[k] = film_alpha(film)
        elif k in FILTERED_AOVS and film is not None:   # each a filtered_mean: its sums are it times sum w
            wa, wb = a.film[..., FILM_W][..., None], b.film[..., FILM_W][..., None]
            aovs[k] = filtered_mean(a.aovs[k] * wa + b.aovs[k] * wb, film)
        elif k == "object":
            aovs[k] = lo.aovs[k]
        else:
            aovs[k] = ((a.aovs[k] * na + b.aovs[k] * nb) / n).astype(np.float32)
    rng = (min(a.sample_range[0], b.sample_range[0]), max(a.sample_range[1], b.sample_range[1]))
    return replace(a, image=mean.astype(np.float32), m2=m2.astype(np.float32), samples=n,
                   sample_range=rng, aovs=aovs, seconds=a.seconds + b.seconds, film=film)


def assemble(parts: Iterable[RenderResult], width: int, height: int) -> RenderResult:
    """Paste crop-window renders (results with `region` set) into one width x height result.

    Pixels no part covers stay zero; `samples` and `sample_range` are those of the part with
    the fewest samples, so the assembled image is complete when it equals the full spp.  The
    pixels are copied, not recomputed: a tiled render equals the untiled one bit for bit."""
    parts = list(parts)
    if not parts:
        raise ValueError("assemble needs at least one part")
    first = min(parts, key=lambda p: p.samples)
    mean = np.zeros((height, width, 3), np.float32)
    m2 = np.zeros((height, width, 3), np.float32)
    fill = {"depth": np.inf, "object": -1.0}
    aovs = {k: np.full((height, width) + v.shape[2:], fill.get(k, 0.0), np.float32) for k, v in first.aovs.items()}
    film = np.zeros((height, width, FILM_CHANNELS)) if all(p.film is not None for p in parts) else None
    for p in parts:
        x0, y0, x1, y1 = p.region or (0, 0, width, height)
        if x1 > width or y1 > height:
            raise ValueError(f"part region {p.region} lies outside the {width}x{height} image")
        mean[y0:y1, x0:x1] = p.image
        m2[y0:y1, x0:x1] = p.m2
        if film is not None:
            film[y0:y1, x0:x1] = p.film
        for k, buf in aovs.items():
            buf[y0:y1, x0:x1] = p.aovs[k]
    return replace(first, image=mean, m2=m2, aovs=aovs, region=None, seconds=sum(p.seconds for p in parts),
                   film=film)
