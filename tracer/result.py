"""A render's result and the exact ways to combine results (no C: usable without the core).

RenderResult holds a render's per-pixel mean and Welford M2; merge() combines renders of
disjoint sample ranges (parallel Welford), assemble() pastes crop-window renders into one
image.  tracer.cluster merges on the client with these, where the C core need not load.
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


def merge(a: RenderResult, b: RenderResult) -> RenderResult:
    """Combine two renders of disjoint sample ranges (parallel Welford, exact up to rounding).

    AOVs: depth takes the minimum, normal and albedo the sample-weighted mean, object the
    one of the lower sample range.
    """
    if a.region != b.region:
        raise ValueError(f"merge needs renders of the same region, got {a.region} and {b.region}")
    if a.counts is not None or b.counts is not None:
        raise ValueError("merge combines uniform renders; an adaptive render's passes merge in tracer.adaptive")
    na, nb = a.samples, b.samples
    n = na + nb
    delta = b.image.astype(np.float64) - a.image
    mean = a.image + delta * (nb / n)
    m2 = a.m2.astype(np.float64) + b.m2 + delta * delta * (na * nb / n)
    lo, hi = (a, b) if a.sample_range[0] <= b.sample_range[0] else (b, a)
    aovs = {}
    for k in set(a.aovs) & set(b.aovs):
        if k == "depth":
            aovs[k] = np.minimum(a.aovs[k], b.aovs[k])
        elif k == "object":
            aovs[k] = lo.aovs[k]
        else:
            aovs[k] = ((a.aovs[k] * na + b.aovs[k] * nb) / n).astype(np.float32)
    rng = (min(a.sample_range[0], b.sample_range[0]), max(a.sample_range[1], b.sample_range[1]))
    return replace(a, image=mean.astype(np.float32), m2=m2.astype(np.float32), samples=n,
                   sample_range=rng, aovs=aovs, seconds=a.seconds + b.seconds)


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
    for p in parts:
        x0, y0, x1, y1 = p.region or (0, 0, width, height)
        if x1 > width or y1 > height:
            raise ValueError(f"part region {p.region} lies outside the {width}x{height} image")
        mean[y0:y1, x0:x1] = p.image
        m2[y0:y1, x0:x1] = p.m2
        for k, buf in aovs.items():
            buf[y0:y1, x0:x1] = p.aovs[k]
    return replace(first, image=mean, m2=m2, aovs=aovs, region=None, seconds=sum(p.seconds for p in parts))
