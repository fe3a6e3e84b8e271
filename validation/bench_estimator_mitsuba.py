"""Noise per sample against Mitsuba 3 at equal spp, with the same sampler and the same film.

    python -m validation bench estimator --part mitsuba [--quick] [--out docs/benchmarks] [--scenes NAMES]

Every validation scene (validation/run.py) and every scene of Mitsuba's own render tests
(shared/mitsuba-tests) that our importer loads, each converted by validation/mitsuba/convert.py
so that both renderers render the same scene with the same pixel filter (the suite's own, mostly
Mitsuba's default Gaussian; the validation scenes' box) and the same sample count, is rendered
SEEDS times by each renderer and sampler:

- ours: independent, stratified (our default, Kensler's correlated multi-jittered pattern) and
  sobol (Owen-scrambled Sobol' (0, 2) pairs);
- Mitsuba `llvm_ad_rgb`: independent, multijitter and ldsampler.

A renderer's error at that spp is its expected relMSE against its own expectation, estimated
without a converged image from the spread of the SEEDS renders: the mean over pixel-channels
of s^2 / (mean + 0.01)^2 (s^2 the unbiased sample variance of the renders, 0.01 the relMSE's
epsilon).  Where a few edge pixels carry most of the variance (a sharp-shadowed scene whose
only noise is antialiasing) four seeds put a ratio off by up to 1.5x; on Mitsuba's map-lit sphere
grid (bsdf_spheres/test_envmap) twelve seeds gave 1.06-1.30 over three sets of seeds where
thirty-two give 0.94-1.01, hence SEEDS = 32.  A pixel that a rare sample reaches (a silhouette
sliver of a thousandth of its area) weighs heavily through the relMSE's small denominator: on
instancing such pixels are a fifth of our relMSE, and over the pixels where both renderers have
noise the ratio is 1.03.  Each ratio therefore carries its 90 % interval from the seeds' spread
(the jackknife's standard error of each side's log relMSE, the seeds left out one at a time; a
bootstrap's percentile interval missed its own ratio where rare samples dominate, its resamples
mostly lacking the rare render): a ratio whose interval reaches below 1 is not evidence of more
noise than Mitsuba's.  On instancing and bsdf_spheres/test_arealight, for instance, the top 1 % of pixels carry 85-88 % of
either sampler's relMSE (64 seeds), and over the other 99 % our stratified sampler's relMSE is
1.01x our sobol's.  The projector scenes' sobol / ldsampler is a difference of scrambles: Mitsuba's
ldsampler XORs one value per pixel into all its points (a digital shift: the 16 points keep one
offset within their 1/16 strips), ours Owen-scrambles each point.  The projected image's edges
are axis-aligned, and with the shift a pixel's lit points move with the point in the edge's
strip, which cancels part of the edge's error once the Gaussian film splats it into the next
rows.  Measured on projector/test_projector_textured (64 seeds): our sobol with a digital shift
instead had relMSE 2.43e-4 (Mitsuba's ldsampler 2.35e-4, our Owen scramble 3.08e-4) under the
Gaussian, but 2.61e-4 against Owen's 2.20e-4 under the box filter; the Owen scramble is kept.
Ratios ours / Mitsuba's below 1 mean less noise.  The pairs the estimator issue
names: the same sampler on both sides (independent / independent, stratified / multijitter,
sobol / ldsampler) and our default against each of Mitsuba's.  Time per render (the render call,
warm, fastest of the seeds) is shown beside; per-sample speed is the perf bench's subject.

Results: OUT/estimator-mitsuba.{json,md}.
"""
from __future__ import annotations

import glob
import json
import os
import time

import numpy as np

import tracer

from .timing import cpu_name

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPP = 16
SEEDS = 32
QUICK = dict(spp=16, seeds=4, max_pixels=64 * 64)
FULL = dict(spp=SPP, seeds=SEEDS, max_pixels=256 * 256)
OURS = ("independent", "stratified", "sobol")
THEIRS = ("independent", "multijitter", "ldsampler")
PAIRS = [("independent", "independent"), ("stratified", "multijitter"), ("sobol", "ldsampler"),
         ("stratified", "independent"), ("stratified", "ldsampler")]
EPS = 0.01


def relvar(images: list[np.ndarray]) -> float:
    """The expected relMSE of one render against its expectation, from renders with different seeds."""
    a = np.asarray(images, np.float64)[..., :3]
    return float(np.mean(a.var(axis=0, ddof=1) / (a.mean(axis=0) + EPS) ** 2))


def relvar_jackknife(images: list[np.ndarray]) -> np.ndarray:
    """relvar of the renders with each one left out in turn (its spread over the seeds): from each
    pixel-channel's sums, the n leave-one-out means and unbiased variances at once."""
    a = np.asarray(images, np.float64)[..., :3].reshape(len(images), -1)
    n = a.shape[0]
    s1, s2 = a.sum(axis=0), (a * a).sum(axis=0)
    out = np.empty(n)
    for i in range(n):
        m = (s1 - a[i]) / (n - 1)
        var = np.maximum(s2 - a[i] * a[i] - (n - 1) * m * m, 0.0) / (n - 2)
        out[i] = np.mean(var / (m + EPS) ** 2)
    return out


def ratio_interval(ratio: float, ours: np.ndarray, theirs: np.ndarray) -> list[float]:
    """The 90 % interval of relvar ours / relvar Mitsuba's: the jackknife's standard errors of the
    two sides' log relvar (independent renders: their variances add), +-1.645 of them about the ratio."""
    def se2(jk):
        lj = np.log(np.maximum(jk, 1e-300))
        return (len(jk) - 1) / len(jk) * float(np.sum((lj - lj.mean()) ** 2))
    h = 1.645 * float(np.sqrt(se2(ours) + se2(theirs)))
    return [ratio * float(np.exp(-h)), ratio * float(np.exp(h))]


def scene_list(quick: bool) -> list[tuple[str, tracer.Scene, int, int]]:
    """(name, scene, width, height): the validation scenes at their sizes, and the Mitsuba suite's
    scenes our importer loads, at their own sizes (scaled down to max_pixels)."""
    from . import mitsuba_suite as M
    from .run import scenes as validation_scenes
    out = []
    for scene, w, h, _, integ in validation_scenes(quick):
        if integ == "path":
            out.append((scene.name, scene, w, h))
    suite = M.suite_dir()
    cap = (QUICK if quick else FULL)["max_pixels"]
    for xml in sorted(glob.glob(os.path.join(suite, "*", "*.xml"))) if suite else []:
        case = M.load_case(xml)
        if "scene" not in case:
            continue
        h, w = case["ref"].shape[:2]
        k = max(1.0, (w * h / cap) ** 0.5)
        name = os.path.relpath(xml, suite)[:-4]
        out.append((name, case["scene"], max(1, int(w / k)), max(1, int(h / k))))
    return out


def _map_beside_lights(scene) -> bool:
    """An image environment and another light: where the environment's half share applies."""
    from tracer.scene import types as T
    others = bool(scene.lights) or any(o.emitter is not None for o in scene.objects)
    return isinstance(scene.background, T.EnvmapBackground) and others


def bench_scene(name: str, scene, width: int, height: int, spp: int, seeds: int) -> dict:
    import mitsuba as mi
    from .mitsuba.convert import NotConvertible, to_mitsuba
    row = {"scene": name, "width": width, "height": height, "filter": scene.render.pixel_filter, "spp": spp}
    try:
        dicts = {s: to_mitsuba(scene, spp=spp, width=width, height=height, sampler=s) for s in THEIRS}
    except NotConvertible as e:
        return {**row, "skipped": f"not convertible: {e}"}
    compiled = tracer.compile_scene(scene)
    jack = {}
    for s in OURS:
        imgs, times = [], []
        for k in range(seeds):
            t0 = time.perf_counter()
            r = tracer.render(compiled, width=width, height=height, spp=spp, seed=1000 + k, sampler=s, threads=2)
            times.append(time.perf_counter() - t0)
            imgs.append(r.image)
        row[f"ours_{s}"] = relvar(imgs)
        row[f"ours_{s}_s"] = min(times)
        jack[f"ours_{s}"] = relvar_jackknife(imgs)
    if _map_beside_lights(scene):   # the environment's half share switched off: its own gain
        off = tracer.compile_scene(scene, estimator_off=("environment_share",))
        row["ours_stratified_env_share_off"] = relvar([
            tracer.render(off, width=width, height=height, spp=spp, seed=1000 + k, sampler="stratified",
                          threads=2).image for k in range(seeds)])
        row["env_share_gain"] = row["ours_stratified_env_share_off"] / max(row["ours_stratified"], 1e-300)
    for s in THEIRS:
        ms = mi.load_dict(dicts[s])
        np.asarray(mi.render(ms, seed=0, spp=spp))          # warm: the JIT compiles the kernels once
        imgs, times = [], []
        for k in range(seeds):
            t0 = time.perf_counter()
            img = np.asarray(mi.render(ms, seed=1000 + k, spp=spp), np.float64)
            times.append(time.perf_counter() - t0)
            imgs.append(img)
        row[f"mitsuba_{s}"] = relvar(imgs)
        row[f"mitsuba_{s}_s"] = min(times)
        jack[f"mitsuba_{s}"] = relvar_jackknife(imgs)
    for o, m in PAIRS:
        row[f"ratio_{o}_{m}"] = row[f"ours_{o}"] / max(row[f"mitsuba_{m}"], 1e-300)
        row[f"ci_{o}_{m}"] = ratio_interval(row[f"ratio_{o}_{m}"], jack[f"ours_{o}"], jack[f"mitsuba_{m}"])
    return row


def _markdown(doc: dict) -> str:
    m = doc["machine"]
    done = [r for r in doc["rows"] if "skipped" not in r]
    lines = [
        "# Estimator: noise per sample against Mitsuba 3",
        "",
        f"Generated by `python -m validation bench estimator --part mitsuba{' --quick' if doc['quick'] else ''}` "
        f"(validation/bench_estimator_mitsuba.py) on {m['cpu']}, {m['date']}; Mitsuba {m['mitsuba']} "
        f"`{m['variant']}`, tracer {m['tracer']}, commit {m['commit']}. Each scene converted for Mitsuba by "
        f"validation/mitsuba/convert.py: the same scene, pixel filter (column filter) and {doc['spp']} spp on both "
        f"sides, {doc['seeds']} seeds each (the last column, where an image environment lights the scene beside other lights: "
        "ours with the environment's half of the light choice switched off, over on). Error: the expected relMSE of one render against its own expectation, "
        "from the seeds' spread; ratios ours / Mitsuba's (< 1: less noise than Mitsuba's).",
        "",
        "| scene | filter | ind / ind | stratified / multijitter | sobol / ldsampler | stratified / ind | "
        "stratified / ldsampler | render s ours (stratified) / Mitsuba (multijitter) | "
        "ours stratified: environment_share off / on |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    def cell(r, o, t):
        lo, hi = r[f"ci_{o}_{t}"]
        return f"{r[f'ratio_{o}_{t}']:.2f} ({lo:.2f}-{hi:.2f})"

    for r in done:
        gain = f"{r['env_share_gain']:.2f}" if "env_share_gain" in r else "-"
        lines.append(f"| {r['scene']} | {r['filter']} | " + " | ".join(cell(r, o, t) for o, t in PAIRS)
                     + f" | {r['ours_stratified_s'] / max(r['mitsuba_multijitter_s'], 1e-9):.2f} | {gain} |")
    if done:
        lines += ["", "Ratios with their 90 % intervals (the jackknife over the seeds, module docstring). "
                  "Geometric means over the scenes: " + ", ".join(
            f"{o} / {t} {float(np.exp(np.mean([np.log(r[f'ratio_{o}_{t}']) for r in done]))):.2f}" for o, t in PAIRS)
            + "; worst: " + ", ".join(f"{o} / {t} {max(r[f'ratio_{o}_{t}'] for r in done):.2f}" for o, t in PAIRS) + "."]
        above = {(o, t): [r["scene"] for r in done if r[f"ci_{o}_{t}"][0] > 1.0] for o, t in PAIRS}
        lines += ["", "Above 1.0 with the whole interval (more noise than Mitsuba's beyond the seeds' spread): "
                  + "; ".join(f"{o} / {t}: " + (", ".join(above[(o, t)]) if above[(o, t)] else "none")
                              for o, t in PAIRS) + "."]
    skipped = [r for r in doc["rows"] if "skipped" in r]
    if skipped:
        lines += ["", "Not benchmarked:", ""] + [f"- {r['scene']}: {r['skipped']}" for r in skipped]
    return "\n".join(lines) + "\n"


def main(a) -> int:
    import mitsuba as mi
    from .bench_estimator import _commit
    from .mitsuba.convert import variant
    cfg = QUICK if a.quick else FULL
    todo = scene_list(a.quick)
    wanted = {s for s in a.scenes.split(",") if s}
    if wanted:
        todo = [t for t in todo if t[0] in wanted]
    doc = {"quick": a.quick, "spp": cfg["spp"], "seeds": cfg["seeds"],
           "machine": {"cpu": cpu_name(), "mitsuba": mi.__version__, "variant": variant(), "tracer": tracer.__version__,
                       "commit": _commit(), "date": time.strftime("%Y-%m-%d")}, "rows": []}
    for name, scene, w, h in todo:
        r = bench_scene(name, scene, w, h, cfg["spp"], cfg["seeds"])
        doc["rows"].append(r)
        if "skipped" in r:
            print(f"{name:50s} skipped: {r['skipped']}", flush=True)
        else:
            print(f"{name:50s} " + " ".join(f"{o}/{t} {r[f'ratio_{o}_{t}']:.2f}" for o, t in PAIRS), flush=True)
        _write(a.out, doc)
    print(f"wrote {_write(a.out, doc)}")
    return 0


def _write(out_dir: str, doc: dict) -> str:
    from tracer.atomic import atomic_path
    os.makedirs(out_dir, exist_ok=True)
    with atomic_path(os.path.join(out_dir, "estimator-mitsuba.json")) as tmp:
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=1)
    md = os.path.join(out_dir, "estimator-mitsuba.md")
    with atomic_path(md) as tmp:
        with open(tmp, "w") as f:
            f.write(_markdown(doc))
    return md
