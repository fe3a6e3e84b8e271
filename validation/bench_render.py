"""Run time against error: our path tracer against Mitsuba 3 on the same scenes.

    python -m validation bench render [--quick] [--out docs/benchmarks] [--cluster ADDRESS]

For each validation scene (validation/run.py, at its size there; our `whitted` against the
Whitted reference integrator for Mitsuba on the whitted one) and spp in 1, 2, 4, ..., and
several seeds per point, it times a render by
ours (2 threads, our default stratified sampler and the independent one) and by Mitsuba 3
(`llvm_ad_rgb` when available, and `scalar_rgb`; 2 threads), and measures the
variance-corrected relMSE (validation/metrics.py, epsilon 0.01) against a high-spp Mitsuba
reference.  It reports efficiency 1 / (relMSE x time) and the time to reach relMSE 1e-3
(interpolated on the log-log line), as ratios to Mitsuba LLVM, with each renderer's start-up
(scene load, JIT compilation of the first render) in its own column.  Cycles (bpy, CPU) runs on
the scenes it can build, its error against Mitsuba's reference or its own (CYCLES_SCENES).  Results:
docs/benchmarks/render.{md,json,png}; --scenes re-measures some and keeps the others.
With --cluster the references (the slow part) are cluster tasks; the timings are not farmed
out, since a benchmark's renderers must run side by side on one machine.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np

import tracer

from .compare import mitsuba_reference, view_key
from .metrics import EPS_REL


def relmse_corrected(x, ref, var_ref) -> float:
    return float(np.mean(((x - ref) ** 2 - var_ref) / (ref + EPS_REL) ** 2))


def time_to(target: float, times: list[float], errs: list[float]) -> float | None:
    """Time at which the log-log line through the measured points reaches `target`."""
    t, e = np.log(np.array(times)), np.log(np.maximum(np.array(errs), 1e-30))
    if len(t) < 2:
        return None
    slope, icpt = np.polyfit(t, e, 1)
    if slope >= 0:
        return None
    return float(math.exp((math.log(target) - icpt) / slope))


# Cycles on the scenes it can build (validation/cycles.py): "mitsuba" where its converged image
# is Mitsuba's (the same functions: diffuse, GGX conductors with Cycles' physical-conductor
# Fresnel, smooth glass, point, sun and area lights, image environments; measured with Filter
# Glossy off, relMSE 1e-5 to 2e-4 and means within 0.15 % between the two converged images;
# tests/test_validation.py checks the diffuse scenes), so its error is against Mitsuba's reference
# like everyone's; "own" where it is not: the spot's edge (Blender's smoothstep, 21 % brighter here)
# and blender-cornell, the .blend itself, whose light is transparent as Blender's are (the ceiling
# shows through it where Mitsuba's hidden, opaque light is black); there its error is against its
# own converged render (8 x 1024 spp) and its bias against Mitsuba's reference is reported.  Not
# built: coated-rough (plastics and a blend have no Cycles node of the same function).
CYCLES_SCENES = {"point-diffuse": "mitsuba", "cornell-pbr": "mitsuba", "materials": "mitsuba",
                 "knot-mesh": "mitsuba", "envmap-spheres": "mitsuba", "implicit-shapes": "mitsuba",
                 "spot-diffuse": "own", "blender-cornell": "own"}


def _cycles_scene(scene, w: int, h: int):
    """(the configured bpy scene, a key describing it for the reference cache)."""
    import hashlib
    from . import cycles
    if scene.name.startswith("blender-"):
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        path = os.path.join(root, "blender_scenes", scene.name[len("blender-"):] + ".blend")
        with open(path, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()[:16]
        return cycles.open_blend(path, w, h, scene.render.max_depth), f"{digest}-{w}x{h}-{scene.render.max_depth}"
    return cycles.build(scene, w, h), f"{view_key(scene, w, h)}-{scene.render.max_depth}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench render")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--scenes", default="", help="comma-separated validation scene names to (re)measure; their "
                    "entries replace those in an existing render.json, the others are kept")
    ap.add_argument("--out", default=os.path.join("docs", "benchmarks"))
    ap.add_argument("--cluster", metavar="ADDRESS", help="render the Mitsuba references (one task per run) on a "
                    "Dask cluster; the timed renders stay on this machine, side by side")
    args = ap.parse_args(argv)
    client = None
    if args.cluster:
        from tracer.cluster import client_for
        client = client_for(args.cluster)
    import drjit as dr
    import mitsuba as mi
    from .mitsuba.convert import to_mitsuba, variant
    v_fast = variant()
    spps = [1, 4, 16, 64] if args.quick else [1, 2, 4, 8, 16, 32, 64, 128, 256]
    seeds = [0, 1] if args.quick else [0, 1, 2]
    from .run import scenes as validation_scenes
    # every validation scene at the validation's own size (the quick one: half of it, three scenes)
    items = validation_scenes(quick=args.quick)
    if args.quick:
        items = [it for it in items if it[0].name in ("point-diffuse", "cornell-pbr", "materials")]
    results = {}
    if args.scenes:
        wanted = set(args.scenes.split(","))
        unknown = wanted - {it[0].name for it in items}
        if unknown:
            ap.error(f"--scenes: unknown {', '.join(sorted(unknown))}")
        items = [it for it in items if it[0].name in wanted]
        old = os.path.join(args.out, "render.json")
        if os.path.exists(old):
            with open(old) as f:
                results = {k: v for k, v in json.load(f).items() if k not in wanted}
        order = [it[0].name for it in validation_scenes(quick=args.quick)]
    for scene, w, h, _, integ in items:
        name = scene.name
        # the reference: 16 Mitsuba renders of 1024 spp (llvm) or 256 (scalar), cached like the validation's
        ref_spp = 1024 if v_fast.startswith("llvm") else 256
        reference = mitsuba_reference(scene, w, h, ref_spp, runs=16, client=client, integrator=integ)
        ref, var_ref = reference["mean"], reference["var_of_mean"]
        rows = []
        renderers = [("ours (stratified)", "ours", "stratified"), ("ours (independent)", "ours", "independent"),
                     (f"Mitsuba {v_fast}", v_fast, None)]
        if v_fast != "scalar_rgb":
            renderers.append(("Mitsuba scalar_rgb", "scalar_rgb", None))
        # Mitsuba's own stratified sampler (correlated multi-jittered, padded per dimension pair),
        # the counterpart of our stratified one: the ratios above are against its independent one
        renderers.append((f"Mitsuba {v_fast} (multijitter)", v_fast, "multijitter"))
        if name in CYCLES_SCENES and integ == "path":
            renderers.append(("Cycles (CPU)", "cycles", None))
        for label, kind, sampler in renderers:
            target, target_var, extra = ref, var_ref, {}
            t0 = time.perf_counter()
            if kind == "ours":
                compiled = tracer.compile_scene(scene)
                tracer.render(compiled, width=w, height=h, spp=1, sampler=sampler, integrator=integ)   # warm
            elif kind == "cycles":
                from . import cycles
                csc, key = _cycles_scene(scene, w, h)
                cycles.render(csc, 1)                                                # kernel load, BVH
            else:
                mi.set_variant(kind)
                dr.set_thread_count(2) if kind.startswith("llvm") else None
                ms = mi.load_dict(to_mitsuba(scene, spp=1, width=w, height=h, integrator=integ,
                                             sampler=sampler or "independent"))
                mi.render(ms, seed=0, spp=1)                                         # JIT and first-use costs
            startup = time.perf_counter() - t0
            if kind == "cycles":
                extra["reference"] = "Mitsuba" if CYCLES_SCENES[name] == "mitsuba" else "Cycles' own"
                if CYCLES_SCENES[name] == "own":
                    own = cycles.reference(csc, key, 1024, 8)
                    target, target_var = own["mean"], own["var_of_mean"]
                    extra["bias_relmse_vs_mitsuba"] = relmse_corrected(own["mean"], ref, var_ref + own["var_of_mean"])
                    extra["mean_ratio_vs_mitsuba"] = float(own["mean"].mean() / ref.mean())
            pts = []
            for spp in (spps if kind != "scalar_rgb" else spps[: max(3, len(spps) - 3)]):
                ts, es = [], []
                for seed in seeds:
                    t0 = time.perf_counter()
                    if kind == "ours":
                        img = tracer.render(compiled, width=w, height=h, spp=spp, seed=seed, sampler=sampler, threads=2,
                                            integrator=integ).image
                    elif kind == "cycles":
                        img, _ = cycles.render(csc, spp, seed)
                    else:
                        img = np.array(mi.render(ms, seed=seed, spp=spp))[..., :3]
                    ts.append(time.perf_counter() - t0)
                    es.append(relmse_corrected(img.astype(np.float64), target, target_var))
                pts.append({"spp": spp, "seconds": float(np.median(ts)), "relmse": float(np.mean(es))})
                print(f"{name:12s} {label:24s} spp {spp:4d}: {pts[-1]['seconds']:.3f} s, relMSE {pts[-1]['relmse']:.3e}",
                      flush=True)
            eff = [1.0 / (max(p["relmse"], 1e-30) * p["seconds"]) for p in pts[len(pts) // 2:]]
            rows.append({"renderer": label, "startup_s": startup, "points": pts, **extra,
                         "efficiency": float(np.median(eff)),
                         "time_to_1e-3": time_to(1e-3, [p["seconds"] for p in pts], [p["relmse"] for p in pts])})
        base = next(r for r in rows if r["renderer"] == f"Mitsuba {v_fast}")
        for r in rows:
            r["efficiency_vs_mitsuba"] = r["efficiency"] / base["efficiency"]
            r["time_to_1e-3_vs_mitsuba"] = (r["time_to_1e-3"] / base["time_to_1e-3"]
                                            if r["time_to_1e-3"] and base["time_to_1e-3"] else None)
        results[name] = {"size": [w, h], "reference_spp": ref_spp * 16, "rows": rows, "integrator": integ}
    if client is not None:
        from tracer.cluster import close_client
        close_client(client)
    os.makedirs(args.out, exist_ok=True)
    from tracer.atomic import atomic_write_text
    if args.scenes:
        results = {k: results[k] for k in order if k in results}
    atomic_write_text(os.path.join(args.out, "render.json"), json.dumps(results, indent=2))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = min(len(results), 3)
    rows_n = -(-len(results) // cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(6 * cols, 4.2 * rows_n), squeeze=False)
    for ax in axes.ravel()[len(results):]:
        ax.axis("off")
    for ax, (name, res) in zip(axes.ravel(), results.items()):
        for r in res["rows"]:
            ax.loglog([p["seconds"] for p in r["points"]], [max(p["relmse"], 1e-8) for p in r["points"]], "o-",
                      label=r["renderer"])
        ax.set_title(f"{name} ({res['size'][0]}x{res['size'][1]}, {res['integrator']})")
        ax.set_xlabel("render time (s, 2 threads)")
        ax.set_ylabel("relMSE, reference variance removed")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "render.png"), dpi=110)
    lines = ["# Run time against error: ours against Mitsuba 3", "",
             "Generated by `python -m validation bench render" + (" --quick" if args.quick else "") + "` (method in "
             "`validation/bench_render.py`): 2 threads for everyone, medians over seeds, relMSE with the reference's "
             "variance removed, against a 16-render Mitsuba reference. Mitsuba renders with its independent sampler (as the "
             "validation needs) and, in its own row, with its multijitter sampler (correlated multi-jittered, padded per "
             "dimension pair: the counterpart of our stratified one). Efficiency = 1 / (relMSE x time), the median "
             "over the upper half of the spp range; ratios are to Mitsuba's fast variant. Start-up (scene load, "
             "first-render JIT) is kept apart. Cycles (through bpy 5.0.1, CPU, 2 threads, denoising and adaptive "
             "sampling off, a one-pixel box filter) runs on every scene it can build: against Mitsuba's reference on the "
             "scenes where its converged image is Mitsuba's (measured with its Filter Glossy off: relMSE 1e-5 to 2e-4 between "
             "the two), and against its own converged render (8 x 1024 spp) on the spot light (Blender's edge) and "
             "blender-cornell (the .blend file itself, its light transparent as Blender's are), with its bias against "
             "Mitsuba's reference given below those tables. Its times include Blender's per-render "
             "scene sync. The machine is shared: compare "
             "within a row set, not across runs.",
             "", "![run time against error](render.png)", ""]
    for name, res in results.items():
        lines += [f"## {name} ({res['size'][0]}x{res['size'][1]}, {res['integrator']})", "", "| renderer | start-up (s) | efficiency vs Mitsuba | time to relMSE 1e-3 (s) | "
                  "that time vs Mitsuba | error against |", "|---|---:|---:|---:|---:|---|"]
        for r in res["rows"]:
            t13 = "n/a" if r["time_to_1e-3"] is None else f"{r['time_to_1e-3']:.3f}"
            rt = "n/a" if r["time_to_1e-3_vs_mitsuba"] is None else f"{r['time_to_1e-3_vs_mitsuba']:.2f}"
            lines.append(f"| {r['renderer']} | {r['startup_s']:.2f} | {r['efficiency_vs_mitsuba']:.2f} | {t13} | {rt} | "
                         f"{r.get('reference', 'Mitsuba')} |")
        for r in res["rows"]:
            if "bias_relmse_vs_mitsuba" in r:
                lines += ["", f"{r['renderer']}'s converged image against Mitsuba's reference (its different shading "
                          f"functions): relMSE {r['bias_relmse_vs_mitsuba']:.2e}, mean ratio "
                          f"{r['mean_ratio_vs_mitsuba']:.4f}."]
        lines.append("")
    atomic_write_text(os.path.join(args.out, "render.md"), "\n".join(lines))
    print("wrote", os.path.join(args.out, "render.md"))
    return 0
