"""Compare our path tracer with Mitsuba 3 on the same scene: a per-pixel z-test.

    python -m validation compare SCENE [--spp N] [--size WxH]

Our render uses the independent sampler, so its per-pixel variance of the mean is
M2 / (n (n - 1)).  The Mitsuba reference is K independent renders (different seeds); its
variance of the mean is the spread of the K means over K.  Per pixel and channel
z = (ours - ref) / sqrt(var_ours + var_ref) (our per-sample variance floored at 1e-4, as in
Mitsuba's own test); with the Sidak correction over the pixels at
significance 0.01 (Mitsuba's own render-test rule) a pixel-channel passes when its two-sided
p-value exceeds alpha, and the scene passes when at least 99.75 % of pixel-channels do.
References are cached under out/validation/refs (or $TRACER_VALIDATION_REFS) by scene
hash and settings.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import time

import numpy as np

import tracer
from tracer.scene import types as T

from .mitsuba.convert import to_mitsuba, variant

def refs_dir() -> str:
    """Where references are cached: $TRACER_VALIDATION_REFS, else out/validation/refs."""
    return os.environ.get("TRACER_VALIDATION_REFS") or os.path.join("out", "validation", "refs")


def cached_runs(path: str, render_one, runs: int) -> dict:
    """`runs` renders, render_one(k) -> (image, seconds): their mean, the variance of that mean
    and their summed time, cached in the .npz file `path` (a cached result is returned as it was
    stored, with cached=True)."""
    if os.path.exists(path):
        z = np.load(path)
        seconds = float(z["seconds"]) if "seconds" in z.files else 0.0
        return {"mean": z["mean"], "var_of_mean": z["var_of_mean"], "seconds": seconds, "cached": True}
    imgs, seconds = [], 0.0
    for k in range(runs):
        img, t = render_one(k)
        imgs.append(np.asarray(img, np.float64))
        seconds += t
    imgs = np.stack(imgs)
    mean, var_of_mean = imgs.mean(0), imgs.var(0, ddof=1) / runs
    from tracer.atomic import atomic_path
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, mean=mean, var_of_mean=var_of_mean, seconds=seconds)
    return {"mean": mean, "var_of_mean": var_of_mean, "seconds": seconds, "cached": False}


def mitsuba_runs(scene: T.Scene, width: int, height: int, spp: int, seeds: list[int],
                 integrator: str = "path") -> tuple[np.ndarray, float, dict]:
    """Independent Mitsuba renders of `scene`, one per seed: (images (K, H, W, 3), seconds,
    the converter's report: the tessellation error of SDFs and height fields)."""
    import mitsuba as mi
    variant()
    report: dict = {}
    ms = mi.load_dict(to_mitsuba(scene, spp=spp, width=width, height=height, integrator=integrator, report=report))
    t0 = time.perf_counter()
    imgs = np.stack([np.array(mi.render(ms, seed=s, spp=spp))[..., :3] for s in seeds])
    return imgs, time.perf_counter() - t0, report


def view_key(scene: T.Scene, width: int, height: int) -> str:
    """What a reference of `scene` seen at width x height depends on, for the caches' keys: the
    scene hash covers what the C core's scene holds; the camera is passed per render, so it
    joins the key here (a changed view must not reuse a stale reference)."""
    from tracer.scene.pack import pack_camera
    cam = hashlib.sha256(np.ascontiguousarray(pack_camera(scene.camera, width, height)).tobytes()).hexdigest()[:12]
    return f"{tracer.compile_scene(scene).hash}-{cam}-{width}x{height}"


def filter_tag(rs: T.RenderSettings) -> str:
    """The pixel filter and its parameters, for reference keys (the box and Mitsuba's default
    Gaussian by their names alone, as the keys of earlier references have them)."""
    from validation.mitsuba.convert import NotConvertible, rfilter_dict
    try:
        d = rfilter_dict(rs)
    except NotConvertible:
        d = {"type": rs.pixel_filter, "radius": rs.filter_radius}
    if d in ({"type": "box"}, {"type": "gaussian", "stddev": 0.5}):
        return d["type"]
    return "-".join(f"{k}{v}" for k, v in sorted(d.items()))


def mitsuba_reference(scene: T.Scene, width: int, height: int, spp: int, runs: int = 16, cache: bool = True,
                      client=None, integrator: str = "path") -> dict:
    """K = runs independent Mitsuba renders (seeds 1000..): their mean and its variance.
    With a Dask client the runs are cluster tasks (one per run); seconds is then their sum."""
    v = variant()
    tag = (f"{view_key(scene, width, height)}-{spp}-{runs}-{scene.render.max_depth}-{scene.render.rr_depth}-{v}-"
           f"{filter_tag(scene.render)}")
    tag += "" if integrator == "path" else f"-{integrator}"
    key = hashlib.sha256(tag.encode()).hexdigest()[:16]
    path = os.path.join(refs_dir(), f"{key}.npz")
    if cache and os.path.exists(path):
        z = np.load(path)
        report = json.loads(str(z["report"])) if "report" in z else {}
        return {"mean": z["mean"], "var_of_mean": z["var_of_mean"], "seconds": float(z["seconds"]), "variant": v,
                "cached": True, "tessellation": report.get("tessellation", [])}
    seeds = [1000 + k for k in range(runs)]
    if client is None:
        imgs, seconds, report = mitsuba_runs(scene, width, height, spp, seeds, integrator)
    else:
        parts = client.gather([client.submit(mitsuba_runs, scene, width, height, spp, [s], integrator, pure=False)
                               for s in seeds])
        imgs, seconds = np.concatenate([p[0] for p in parts]), float(sum(p[1] for p in parts))
        report = parts[0][2]
    mean = imgs.mean(0)
    var_of_mean = imgs.var(0, ddof=1) / runs
    if cache:
        from tracer.atomic import atomic_path
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, mean=mean, var_of_mean=var_of_mean, seconds=seconds,
                                    report=np.array(json.dumps(report)))
    return {"mean": mean, "var_of_mean": var_of_mean, "seconds": seconds, "variant": v, "cached": False,
            "tessellation": report.get("tessellation", [])}


def z_test(ours: np.ndarray, var_ours: np.ndarray, ref: np.ndarray, var_ref: np.ndarray, spp: int,
           significance: float = 0.01, pass_fraction: float = 0.9975) -> dict:
    """var_ours is our variance of the mean; like Mitsuba's test_renders.py, the per-sample
    variance behind it is floored at 1e-4, so pixels whose few samples all agree (a shadow
    that 128 samples never leave, say) do not claim a precision they do not have."""
    from scipy import stats
    n_pix = ours.shape[0] * ours.shape[1]
    alpha = 1 - (1 - significance) ** (1 / n_pix)
    sigma = np.sqrt(np.maximum(var_ours, 1e-4 / spp) + var_ref)
    z = (ours - ref) / sigma
    p = 2 * stats.norm.sf(np.abs(z))
    frac = float(np.mean(p > alpha))
    return {"alpha": alpha, "critical_z": float(stats.norm.isf(alpha / 2)), "fraction_passing": frac,
            "passed": frac >= pass_fraction, "mean_z": float(z.mean()),
            "mean_ratio": float(ours.mean() / max(ref.mean(), 1e-12))}


def compare(scene: T.Scene, width: int, height: int, spp: int, ref_spp: int | None = None,
            ref_runs: int = 16, scale: float = 1.0, cache: bool = True, client=None, integrator: str = "path") -> dict:
    """Our path tracer against the Mitsuba reference: z-test and metrics.  result["images"] is
    (ours, reference mean); result["raw"] holds what score() needs to rescore (e.g. a
    deliberately wrong image) without rendering again."""
    r = tracer.render(scene, width=width, height=height, spp=spp, integrator=integrator, sampler="independent", seed=7,
                      min_contribution=0.0)
    ref = mitsuba_reference(scene, width, height, ref_spp or spp, ref_runs, cache, client, integrator)
    raw = {"ours": r.image, "var_ours": r.variance_of_mean, "ref": ref["mean"], "var_ref": ref["var_of_mean"],
           "spp": spp}
    res = score(raw, scale)
    res.update({"integrator": integrator, "ours_seconds": r.seconds, "mitsuba_seconds": ref["seconds"],
                "variant": ref["variant"], "tessellation": ref["tessellation"],
                "spp": spp, "ref_spp": (ref_spp or spp) * ref_runs, "size": [width, height]})
    res["images"] = (r.image, ref["mean"])
    res["raw"] = raw
    return res


def score(raw: dict, scale: float = 1.0) -> dict:
    """The z-test and the error metrics of our image (times `scale`) against the reference."""
    from .metrics import metrics
    res = z_test(raw["ours"].astype(np.float64) * scale, raw["var_ours"] * scale * scale, raw["ref"], raw["var_ref"],
                 raw["spp"])
    res.update(metrics(raw["ours"] * scale, raw["ref"], raw["var_ref"]))
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation compare")
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--size", default="64x48")
    ap.add_argument("--out", default=os.path.join("out", "validation"))
    args = ap.parse_args(argv)
    w, h = map(int, args.size.split("x"))
    scene = tracer.load(args.scene)
    res = compare(scene, w, h, args.spp)
    ours, ref = res.pop("images")
    res.pop("raw")
    os.makedirs(args.out, exist_ok=True)
    side = np.concatenate([ours, ref, np.abs(ours - ref) * 4], axis=1)
    tracer.write_png(os.path.join(args.out, f"{scene.name}_compare.png"), side)
    print(json.dumps(res, indent=2))
    return 0 if res["passed"] else 1
