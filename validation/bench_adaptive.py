"""Adaptive sampling against uniform sampling: error at equal time.

    python -m validation bench adaptive [--quick] [--out docs/benchmarks]

For each scene, our path tracer renders uniformly at spp 8 .. 512 and adaptively
(tracer/adaptive.py) at several thresholds, on 2 threads, each point the median time of
its seeds; the error is the variance-corrected relMSE (epsilon 0.01) against the cached
high-spp Mitsuba reference of the validation.  Beside each adaptive render it renders
uniform sampling for the same time and reports the ratio of the two errors (> 1: adaptive
is better at equal time).  The scenes are validation
scenes chosen for their uneven noise: the materials scene (glass, mirrors and diffuse under
a small light) and the envmap spheres (an importance-sampled sky).  Results:
docs/benchmarks/adaptive.{md,json}.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import tracer
from tracer.adaptive import render_adaptive

from .bench_render import relmse_corrected
from .compare import mitsuba_reference


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench adaptive")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join("docs", "benchmarks"))
    args = ap.parse_args(argv)
    from .mitsuba.convert import variant
    from .run import envmap_scene
    mats = tracer.builtin("materials")
    mats.render.max_depth = 6
    scenes = {"materials": (mats, 96, 54), "envmap-spheres": (envmap_scene(), 96, 64)}
    if args.quick:
        scenes = {"materials": (mats, 48, 27)}
    spps = [8, 16, 32, 64] if args.quick else [8, 16, 32, 64, 128, 256, 512]
    thresholds = [0.1, 0.05] if args.quick else [0.2, 0.1, 0.05, 0.03, 0.02]
    budgets = [32] if args.quick else [32, 128, 512]
    max_spp = 256 if args.quick else 2048
    seeds = [0, 1] if args.quick else [0, 1, 2]
    ref_spp = 1024 if variant().startswith("llvm") else 256
    out = {}
    for name, (scene, w, h) in scenes.items():
        reference = mitsuba_reference(scene, w, h, ref_spp, runs=16)
        ref, var_ref = reference["mean"], reference["var_of_mean"]
        compiled = tracer.compile_scene(scene)
        tracer.render(compiled, width=w, height=h, spp=1, integrator="path")      # warm

        def uniform(spp: int) -> dict:
            """Uniform sampling at spp: the median time and the mean error over the seeds."""
            ts, es = [], []
            for seed in seeds:
                t0 = time.perf_counter()
                img = tracer.render(compiled, width=w, height=h, spp=spp, seed=seed, integrator="path",
                                    threads=2).image
                ts.append(time.perf_counter() - t0)
                es.append(relmse_corrected(img.astype(np.float64), ref, var_ref))
            return {"spp": spp, "seconds": float(np.median(ts)), "relmse": float(np.mean(es))}
        uni = []
        for spp in spps:
            uni.append(uniform(spp))
            print(f"{name:14s} uniform  spp {spp:4d}: {uni[-1]['seconds']:.3f} s relMSE {uni[-1]['relmse']:.3e}",
                  flush=True)
        ada = []
        for thr in thresholds + [f"budget {b}" for b in budgets]:
            ts, es, ns, capped = [], [], [], []
            for seed in seeds:
                t0 = time.perf_counter()
                # a threshold, or the relMSE-optimal allocation of a mean budget ("budget b")
                mode = ({"threshold": 0.0, "budget": float(thr.split()[1])} if isinstance(thr, str)
                        else {"threshold": thr})
                r = render_adaptive(compiled, width=w, height=h, min_spp=8, max_spp=max_spp, seed=seed,
                                    integrator="path", threads=2, **mode)
                ts.append(time.perf_counter() - t0)
                es.append(relmse_corrected(r.image.astype(np.float64), ref, var_ref))
                ns.append(float(r.counts.mean()))
                capped.append(float((r.counts >= max_spp).mean()))
            p = {"threshold": thr, "seconds": float(np.median(ts)), "relmse": float(np.mean(es)),
                 "mean_spp": float(np.mean(ns)), "capped": float(np.mean(capped))}
            # uniform sampling given the same time, measured (not extrapolated)
            rate = uni[-1]["seconds"] / uni[-1]["spp"]
            spp_eq = max(1, int(round(p["seconds"] / rate)))
            p["uniform_equal_time"] = uniform(spp_eq)
            p["error_ratio"] = p["uniform_equal_time"]["relmse"] / p["relmse"]
            ada.append(p)
            print(f"{name:14s} adaptive {thr!s:>10}: {p['seconds']:.3f} s relMSE {p['relmse']:.3e} mean spp "
                  f"{p['mean_spp']:.0f}; uniform at {spp_eq} spp ({p['uniform_equal_time']['seconds']:.3f} s): relMSE "
                  f"{p['uniform_equal_time']['relmse']:.3e}, ratio {p['error_ratio']:.2f}", flush=True)
        out[name] = {"size": [w, h], "uniform": uni, "adaptive": ada, "reference_spp": ref_spp * 16,
                     "max_spp": max_spp}
    from tracer.atomic import atomic_write_text
    os.makedirs(args.out, exist_ok=True)
    if not args.quick:
        atomic_write_text(os.path.join(args.out, "adaptive.json"), json.dumps(out, indent=2))
        atomic_write_text(os.path.join(args.out, "adaptive.md"), markdown(out))
        print("wrote", os.path.join(args.out, "adaptive.md"))
    return 0


def markdown(out: dict) -> str:
    import platform
    lines = ["# Adaptive sampling: error at equal time", "",
             "Generated by `python -m validation bench adaptive` (method in `validation/bench_adaptive.py`) on "
             f"{platform.machine()} with {os.cpu_count()} cores, 2 threads. Error: variance-corrected relMSE "
             "(epsilon 0.01) against the validation's Mitsuba reference. Beside each adaptive render, uniform "
             "sampling rendered for the same time (spp = its time / uniform's time per sample); *error ratio* = "
             "uniform's relMSE / adaptive's (> 1: adaptive is better at equal time); *at cap*: the share of pixels "
             "that reached max_spp before the threshold. *budget b*: the relMSE-optimal allocation of a mean of "
             "b samples a pixel (each pixel's share proportional to the square root of its relative variance) "
             "instead of a threshold.", "",
             "Reading it: a threshold equalises every pixel's relative error, which spends samples where the "
             "noise is worst; the mean relMSE is lowest when a pixel's samples grow only with the square root of "
             "its noise-to-cost ratio, so on a scene whose noise is everywhere (the materials scene) adaptive "
             "sampling loses to uniform at equal error, and it gains where the noise is concentrated (the envmap "
             "spheres), until most pixels hit the cap.", ""]
    for name, r in out.items():
        lines += [f"## {name} ({r['size'][0]}x{r['size'][1]})", "", "| uniform spp | seconds | relMSE |",
                  "|---:|---:|---:|"]
        lines += [f"| {p['spp']} | {p['seconds']:.3f} | {p['relmse']:.3e} |" for p in r["uniform"]]
        lines += ["", f"| threshold | mean spp | at cap ({r['max_spp']}) | seconds | relMSE | uniform, same time: spp | "
                  "its seconds | its relMSE | error ratio |", "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for p in r["adaptive"]:
            u = p["uniform_equal_time"]
            lines.append(f"| {p['threshold']} | {p['mean_spp']:.0f} | {p['capped'] * 100:.0f} % | {p['seconds']:.3f} | "
                         f"{p['relmse']:.3e} | {u['spp']} | {u['seconds']:.3f} | {u['relmse']:.3e} | "
                         f"{p['error_ratio']:.2f} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
