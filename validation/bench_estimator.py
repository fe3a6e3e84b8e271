"""Noise per sample: our path tracer's estimator against Cycles', on Blender's own scenes.

    python -m validation bench estimator [--quick] [--out docs/benchmarks] [--scenes NAMES] [--filter F]
    python -m validation bench estimator --part mitsuba [--quick] [--scenes NAMES]   (the Mitsuba part)

For Blender's factory scene (the default cube, its 1000 W point light of radius 0.1 m and the
grey world, with a 20 m floor; cube and floor both Blender's default Principled BSDF) and every
`blender_scenes/` file, each as the add-on exports it, rendered at 320x180 by Cycles (CPU,
2 threads, denoising, adaptive sampling, clamping and Filter Glossy off, its default sampler;
validation/cycles.py's configure) and by our path tracer (2 threads, its defaults), with the
same bounce limit and pixel filter (--filter: Blender's default Blackman-Harris of width 1.5,
Cycles drawing each sample's place from it, ours splatting; or the one-pixel box):

- each renderer's error at equal spp is its variance-corrected relMSE (validation/metrics.py,
  epsilon 0.01) against its own converged image (the mean of several renders of REF_SPP
  samples, whose variance is subtracted), since the two renderers' shading models differ
  (Blender's Principled against Mitsuba's): the bench measures noise, not agreement;
- each renderer's time per sample is the slope of its render time between LOW and HIGH spp
  (the fastest of TIME_REPS alternating runs each), so neither pays for its fixed costs in it:
  Cycles' scene sync and EXR writing, our scene compilation (both also shown as whole calls);
- equal-time efficiency is 1 / (relMSE x spp x time per sample), quoted as ours over Cycles';
- each of our sampling choices (tracer.render.ESTIMATOR_CHOICES, and the splatting film) is
  switched off in turn on our side at HIGH spp: its own gain is the relMSE with it off over
  the relMSE with it on.

Results: OUT/estimator.{json,md}; the references are cached in the validation's reference
cache (validation/compare.py, refs_dir).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from dataclasses import replace

import numpy as np

import tracer
from tracer.render import ESTIMATOR_CHOICES

from .bench_render import relmse_corrected
from .timing import cpu_name

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLEND_DIR = os.path.join(ROOT, "blender_scenes")
WIDTH, HEIGHT = 320, 180
MAX_DEPTH = 8                      # Mitsuba's meaning (ours): six bounces, Cycles' max_bounces 6
LOW, HIGH = 16, 64
REF_SPP, REF_RUNS = 512, 2
TIME_REPS = 2
QUICK = dict(width=160, height=90, ref_spp=256, ref_runs=2, reps=1)


def factory_scene():
    """Blender's factory start-up scene with a floor: the cube (default Principled), the 1000 W
    point light of radius 0.1 m, the camera, the grey world, and a 20 m plane at the cube's foot
    with a default Principled material of its own."""
    import bpy
    bpy.ops.wm.read_factory_settings(use_empty=False)
    bpy.ops.mesh.primitive_plane_add(size=20.0, location=(0.0, 0.0, -1.0))
    floor = bpy.context.active_object
    mat = bpy.data.materials.new("Floor")
    mat.use_nodes = True            # a default Principled BSDF, as the cube's
    floor.data.materials.append(mat)
    return bpy.context.scene


def blend_scene(path: str):
    import bpy
    bpy.ops.wm.open_mainfile(filepath=path)
    return bpy.context.scene


def scene_list() -> list[tuple[str, str | None]]:
    files = sorted(f for f in os.listdir(BLEND_DIR) if f.endswith(".blend"))
    return [("factory", None)] + [(f[:-6], os.path.join(BLEND_DIR, f)) for f in files]


def _export(sc, width: int, height: int):
    import bpy
    from addon.exporter import export_scene
    scene, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    rs = replace(scene.render, width=width, height=height, integrator="path", max_depth=MAX_DEPTH)
    return replace(scene, render=rs), ctx.warnings


def _cache(key: str) -> str:
    from .compare import refs_dir
    return os.path.join(refs_dir(), "estimator-" + hashlib.sha256(key.encode()).hexdigest()[:16] + ".npz")


def _file_digest(path: str | None) -> str:
    if path is None:
        import bpy
        return f"factory-{bpy.app.version_string}"
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:16]


def _ours_render(compiled, spp: int, seed: int):
    t0 = time.perf_counter()
    r = tracer.render(compiled, spp=spp, seed=seed, threads=2)
    return r.image[..., :3], time.perf_counter() - t0


# the pixel filter on both sides: Blender's default (Cycles' Blackman-Harris of width 1.5, which
# the add-on exports as ours and splats), or the one-pixel box
FILTERS = {"blackman_harris": ("BLACKMAN_HARRIS", 1.5), "box": ("BOX", 1.0)}


def bench_scene(name: str, path: str | None, width: int, height: int, ref_spp: int, ref_runs: int,
                reps: int, pixel_filter: str = "blackman_harris") -> dict:
    from . import cycles
    sc = factory_scene() if path is None else blend_scene(path)
    cycles.configure(sc, width, height, MAX_DEPTH, FILTERS[pixel_filter])
    scene, warnings = _export(sc, width, height)
    if pixel_filter == "box":
        scene.render.pixel_filter = "box"
    else:
        scene.render.pixel_filter, scene.render.filter_radius = "blackman_harris", FILTERS[pixel_filter][1]
    try:
        from tracer.render import check_physically_based
        check_physically_based(scene)
    except ValueError as e:    # the lecture's classic materials (the card): Whitted's, not a path tracer's
        return {"scene": name, "skipped": str(e), "warnings": list(warnings)}
    digest = _file_digest(path)
    t0 = time.perf_counter()
    compiled = tracer.compile_scene(scene)
    compile_s = time.perf_counter() - t0
    ckey = f"cycles-{cycles.config_name(FILTERS[pixel_filter])}-{digest}-{width}x{height}-{MAX_DEPTH}"
    c_ref = cycles.reference(sc, ckey, ref_spp, ref_runs)
    from .compare import cached_runs
    ours = cached_runs(_cache(f"ours-{tracer.__version__}-{compiled.hash}-{pixel_filter}-{ref_spp}-{ref_runs}"),
                       lambda k: _ours_render(compiled, ref_spp, 7000 + k), ref_runs)
    o_ref, o_var = ours["mean"], ours["var_of_mean"]
    row = {"scene": name, "commit": _commit(), "warnings": list(warnings), "compile_s": compile_s,
           "filter": pixel_filter,
           "cycles_mean": float(c_ref["mean"][..., :3].mean()), "ours_mean": float(o_ref.mean())}
    # times: alternating, the fastest of `reps`, at LOW and HIGH spp
    times = {("cycles", n): [] for n in (LOW, HIGH)} | {("ours", n): [] for n in (LOW, HIGH)}
    errs = {}
    for rep in range(reps):
        for n in (LOW, HIGH):
            img, t = cycles.render(sc, n, 100 + rep)
            times[("cycles", n)].append(t)
            errs.setdefault(("cycles", n), []).append(relmse_corrected(img[..., :3], c_ref["mean"][..., :3],
                                                                       c_ref["var_of_mean"][..., :3]))
            img, t = _ours_render(compiled, n, 100 + rep)
            times[("ours", n)].append(t)
            errs.setdefault(("ours", n), []).append(relmse_corrected(img, o_ref, o_var))
    for who in ("cycles", "ours"):
        lo, hi = min(times[(who, LOW)]), min(times[(who, HIGH)])
        tps = max(hi - lo, 1e-9) / (HIGH - LOW)
        row[f"{who}_s_per_sample"] = tps
        row[f"{who}_call_s_{HIGH}"] = hi
        for n in (LOW, HIGH):
            row[f"{who}_relmse_{n}"] = float(np.mean(errs[(who, n)]))
    for n in (LOW, HIGH):
        row[f"error_ratio_{n}"] = row[f"ours_relmse_{n}"] / row[f"cycles_relmse_{n}"]
        row[f"efficiency_{n}"] = (row[f"cycles_relmse_{n}"] * row["cycles_s_per_sample"]) / (
            row[f"ours_relmse_{n}"] * row["ours_s_per_sample"])
    # each sampling choice on against off, ours alone, at HIGH spp, the same seeds
    gains = {}
    for choice in ESTIMATOR_CHOICES:
        off = tracer.compile_scene(scene, estimator_off=(choice,))
        e_off = np.mean([relmse_corrected(_ours_render(off, HIGH, 100 + rep)[0], o_ref, o_var) for rep in range(reps)])
        gains[choice] = float(e_off / row[f"ours_relmse_{HIGH}"])
    # the film: splatting against drawing each sample's place from the filter (as Cycles does)
    e_fis = np.mean([relmse_corrected(tracer.render(compiled, spp=HIGH, seed=100 + rep, threads=2,
                                                    film="importance").image, o_ref, o_var) for rep in range(reps)])
    gains["splat_film"] = float(e_fis / row[f"ours_relmse_{HIGH}"])
    row["gain_off_over_on"] = gains
    return row


def _markdown(doc: dict) -> str:
    m = doc["machine"]
    lines = [
        "# Estimator: noise per sample against Cycles",
        "",
        f"Pixel filter on both sides: {doc.get('filter', 'box')} (Cycles {FILTERS[doc.get('filter', 'box')][0]} of width "
        f"{FILTERS[doc.get('filter', 'box')][1]:g}; ours splatted).",
        "",
        f"Generated by `python -m validation bench estimator{' --quick' if doc['quick'] else ''}` "
        f"(validation/bench_estimator.py) on {m['cpu']}, {m['date']}; Blender {m['blender']}, tracer {m['tracer']}. "
        f"{doc['width']}x{doc['height']}, max_depth {MAX_DEPTH} (Cycles' max_bounces {MAX_DEPTH - 2}), each renderer "
        f"against its own converged image ({doc['ref_runs']} x {doc['ref_spp']} spp), 2 threads. Time per sample is the "
        f"slope between {LOW} and {HIGH} spp (render calls only, fastest of {doc['reps']}); efficiency is "
        "1 / (relMSE x time), ours over Cycles' (> 1: ours is ahead).",
        "",
        f"| scene | relMSE ours / Cycles at {LOW} spp | at {HIGH} spp | time per sample ours / Cycles | "
        f"efficiency at {LOW} spp | at {HIGH} spp |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    done = [r for r in doc["rows"] if "skipped" not in r]
    for r in done:
        lines.append(f"| {r['scene']} | {r[f'error_ratio_{LOW}']:.2f} | {r[f'error_ratio_{HIGH}']:.2f} | "
                     f"{r['ours_s_per_sample'] / r['cycles_s_per_sample']:.2f} | {r[f'efficiency_{LOW}']:.3f} | "
                     f"{r[f'efficiency_{HIGH}']:.3f} |")
    measured = set().union(*(r["gain_off_over_on"] for r in done)) if done else set()
    names = [n for n in list(ESTIMATOR_CHOICES) + ["splat_film"] if n in measured]  # those the run measured
    lines += ["", f"Each of our sampling choices switched off alone (splat_film: samples' places drawn from the filter "
              f"instead of splatted), relMSE off / on at {HIGH} spp (> 1: the choice "
              "removes that much noise; 1.00 where the scene does not use it):", "",
              "| scene | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for r in done:
        lines.append(f"| {r['scene']} | " + " | ".join(f"{r['gain_off_over_on'][n]:.2f}" if n in r["gain_off_over_on"] else "-" for n in names) + " |")
    lines += ["", "Whole render calls at %d spp (s), Cycles' including its scene sync and EXR writing:" % HIGH, "",
              "| scene | ours | Cycles | our compile_scene |", "|---|---:|---:|---:|"]
    for r in done:
        lines.append(f"| {r['scene']} | {r[f'ours_call_s_{HIGH}']:.3f} | {r[f'cycles_call_s_{HIGH}']:.3f} | "
                     f"{r['compile_s']:.3f} |")
    commits = sorted({r.get("commit", "not recorded") for r in done})
    lines += ["", "Measured at commit " + ", ".join(commits) + "."]
    skipped = [r for r in doc["rows"] if "skipped" in r]
    if skipped:
        lines += ["", "Not benchmarked (no path-traced image to compare):", ""]
        lines += [f"- {r['scene']}: {r['skipped']}" for r in skipped]
    warned = [r for r in doc["rows"] if r["warnings"]]
    if warned:
        lines += ["", "Export warnings:", ""]
        for r in warned:
            lines += [f"- {r['scene']}: " + "; ".join(r["warnings"])]
    return "\n".join(lines) + "\n"


def _commit() -> str:
    """The checkout's commit (with + when the working tree's code differs from it), for each row."""
    import subprocess
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              timeout=10).stdout.strip()
        # generated docs (a bench writing its own tables) do not make the code differ
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":!docs"], cwd=ROOT,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return head + ("+" if dirty else "") if head else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench estimator")
    ap.add_argument("--quick", action="store_true", help="half size, 256-spp references, one timing run")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "benchmarks"))
    ap.add_argument("--scenes", default="", help="comma-separated names (factory and the blender_scenes/ files)")
    ap.add_argument("--filter", choices=tuple(FILTERS), default="blackman_harris",
                    help="the pixel filter on both sides (Blender's default, or the one-pixel box)")
    ap.add_argument("--part", choices=("cycles", "mitsuba"), default="cycles",
                    help="cycles: Blender's scenes against Cycles (this module); mitsuba: the validation and Mitsuba "
                         "suite scenes against Mitsuba at equal spp, same sampler and film "
                         "(validation/bench_estimator_mitsuba.py)")
    a = ap.parse_args(argv)
    if a.part == "mitsuba":
        from . import bench_estimator_mitsuba
        return bench_estimator_mitsuba.main(a)
    import bpy
    cfg = QUICK if a.quick else dict(width=WIDTH, height=HEIGHT, ref_spp=REF_SPP, ref_runs=REF_RUNS, reps=TIME_REPS)
    wanted = {s for s in a.scenes.split(",") if s}
    todo = [(n, p) for n, p in scene_list() if not wanted or n in wanted]
    unknown = wanted - {n for n, _ in scene_list()}
    if unknown:
        ap.error(f"unknown scenes: {', '.join(sorted(unknown))}")
    rows = []
    for name, path in todo:
        r = bench_scene(name, path, cfg["width"], cfg["height"], cfg["ref_spp"], cfg["ref_runs"], cfg["reps"], a.filter)
        rows.append(r)
        _write(a, cfg, wanted or {n for n, _ in todo}, rows)   # after every scene: a long run keeps what it did
        if "skipped" in r:
            print(f"{name:12s} skipped: {r['skipped']}", flush=True)
            continue
        print(f"{name:12s} relMSE ours/Cycles {r[f'error_ratio_{LOW}']:.2f} ({LOW} spp) {r[f'error_ratio_{HIGH}']:.2f} "
              f"({HIGH}); time/sample {r['ours_s_per_sample'] / r['cycles_s_per_sample']:.2f}; efficiency "
              f"{r[f'efficiency_{LOW}']:.3f} / {r[f'efficiency_{HIGH}']:.3f}; gains "
              + ", ".join(f"{k} {v:.2f}" for k, v in r["gain_off_over_on"].items()), flush=True)
    path = _write(a, cfg, wanted or {n for n, _ in todo}, rows)
    print(f"wrote {path}")
    return 0


def _write(a, cfg, wanted, rows) -> str:
    """estimator.json and .md from the rows measured so far, the other scenes' rows of an earlier
    run of the same kind kept when --scenes named only some."""
    import bpy
    doc = {"quick": a.quick, "width": cfg["width"], "height": cfg["height"], "ref_spp": cfg["ref_spp"],
           "ref_runs": cfg["ref_runs"], "reps": cfg["reps"], "low": LOW, "high": HIGH, "max_depth": MAX_DEPTH,
           "filter": a.filter,
           "machine": {"cpu": cpu_name(), "blender": bpy.app.version_string, "tracer": tracer.__version__,
                       "date": time.strftime("%Y-%m-%d")},
           "rows": list(rows)}
    os.makedirs(a.out, exist_ok=True)
    out = os.path.join(a.out, "estimator.json")
    if a.scenes and os.path.exists(out):   # keep the other scenes' rows
        with open(out) as f:
            old = json.load(f)
        if old.get("quick") == a.quick and old.get("filter", "box") == a.filter:
            keep = [r for r in old["rows"] if r["scene"] not in wanted]
            doc["rows"] = sorted(keep + list(rows), key=lambda r: [n for n, _ in scene_list()].index(r["scene"]))
    from tracer.atomic import atomic_path
    with atomic_path(out) as tmp:
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=1)
    with atomic_path(os.path.join(a.out, "estimator.md")) as tmp:
        with open(tmp, "w") as f:
            f.write(_markdown(doc))
    return os.path.join(a.out, "estimator.md")
