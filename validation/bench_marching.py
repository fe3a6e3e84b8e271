"""Run time against error for ray marching: height fields and implicit surfaces.

    python -m validation bench marching [--quick] [--out docs/benchmarks]

For each marching variant and a sweep of its parameter, it casts the eye rays of a
fixed camera (one per pixel) and measures
  - time: the C core's batch query (tracer.intersect, one thread), best of 3;
  - steps: field evaluations per ray (the C marchers count them; a sample of rays);
  - hit-distance error: |t - t_ref| over rays both hit, and the fraction of pixels whose
    hit/miss differs from the reference;
  - pixel error: RMSE of a shaded image (raycast, one point light) against the reference's;
where the reference is the same field marched in float64 with Lipschitz-safe steps to a
1e-10 tolerance (height fields) or sphere tracing to 1e-10 (SDFs).  It writes a Markdown
table, a JSON file and two log-log plots (error against time, error against steps).
"""
from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace
from typing import Callable

import numpy as np

import tracer
from tracer import _core
from tracer import sdf as S
from tracer.scene import types as T
from tracer.scene.pack import pack_camera, pack_heightfield
from tracer.scene.sdf_program import pack_sdf

W, H = 160, 120


def eye_rays(cam: T.PerspectiveCamera, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    row = pack_camera(cam, w, h)
    o = np.empty((h * w, 3))
    d = np.empty((h * w, 3))
    k = 0
    for j in range(h):
        for i in range(w):
            oo, dd, _ = _core.camera_ray(row, 2 * (i + 0.5) / w - 1, 1 - 2 * (j + 0.5) / h, 0.5, 0.5)
            o[k], d[k] = oo, dd
            k += 1
    return o, d


def shade(scene: T.Scene, o, d, hits) -> np.ndarray:
    """Lambert under one point light plus ambient, from the hit normals (no shadows)."""
    light = np.array([3.0, -4.0, 6.0])
    t = hits["t"]
    ok = np.isfinite(t)
    img = np.zeros(len(t))
    p = o[ok] + t[ok, None] * d[ok]
    l = light - p
    l /= np.linalg.norm(l, axis=1, keepdims=True)
    n = hits["normal"][ok]
    n = np.where((np.einsum("ij,ij->i", n, d[ok]) > 0)[:, None], -n, n)
    img[ok] = 0.1 + 0.9 * np.clip(np.einsum("ij,ij->i", n, l), 0, None)
    return img


def timed(compiled, o, d, repeat: int = 3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = tracer.intersect(compiled, o, d)
        best = min(best, time.perf_counter() - t0)
    return r, best


def clip(lo, hi, o, d):
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - o) / d
        tb = (hi - o) / d
    t0 = np.nanmax(np.minimum(ta, tb), axis=1)
    t1 = np.nanmin(np.maximum(ta, tb), axis=1)
    return np.maximum(t0, 0.0), t1


def measure(name: str, variant: str, param: str, value: float, scene: T.Scene, o, d, ref_hits, ref_img,
            count_steps: Callable[[np.ndarray, np.ndarray], float]) -> dict:
    compiled = tracer.compile_scene(scene)
    hits, seconds = timed(compiled, o, d)
    a, b = np.isfinite(hits["t"]), np.isfinite(ref_hits["t"])
    both = a & b
    err = np.abs(hits["t"][both] - ref_hits["t"][both])
    img = shade(scene, o, d, hits)
    return {
        "field": name, "variant": variant, "param": param, "value": value,
        "seconds": seconds, "mrays_per_s": len(o) / seconds / 1e6,
        "steps_per_ray": count_steps(o, d),
        "mean_abs_t_error": float(err.mean()) if len(err) else 0.0,
        "median_abs_t_error": float(np.median(err)) if len(err) else 0.0,
        "max_abs_t_error": float(err.max()) if len(err) else 0.0,
        "mismatch_fraction": float((a != b).mean()),
        "pixel_rmse": float(np.sqrt(np.mean((img - ref_img) ** 2))),
    }


# --------------------------------------------------------------------------- height fields

def heightfield_study(quick: bool) -> list[dict]:
    cam = T.PerspectiveCamera(position=(0.0, -9.0, 3.0), look_at=(0.0, 0.0, 0.0), fov=50.0)
    w, h = (80, 60) if quick else (W, H)
    o, d = eye_rays(cam, w, h)
    base = T.Heightfield(size=(16.0, 16.0), function="fbm", height=0.9, frequency=0.35, octaves=5, seed=2,
                         normal_epsilon=1e-3)

    def scene_of(hf):
        return T.Scene(camera=cam, objects=[T.Object(shape=hf)])

    ref = replace(base, method="safe", epsilon=0.0, epsilon_abs=1e-10, max_steps=10_000_000)
    ref_hits = tracer.intersect(tracer.compile_scene(scene_of(ref)), o, d)
    ref_img = shade(scene_of(ref), o, d, ref_hits)
    sample = np.random.default_rng(0).choice(len(o), 200 if quick else 600, replace=False)

    def steps_of(hf):
        grid, row = pack_heightfield(hf)
        lo = np.array([-8.0, -8.0, row[12]])
        hi = np.array([8.0, 8.0, row[13]])

        def count(o, d):
            t0, t1 = clip(lo, hi, o[sample], d[sample])
            keep = t1 > t0
            rays = np.ascontiguousarray(np.column_stack([o[sample], d[sample], t0, t1])[keep])
            out = np.empty((len(rays), 3))
            _core.heightfield_march(grid, row, rays, out)
            return out[:, 2].sum() / len(sample)
        return count

    rows = []
    sweeps = [0.2, 0.1, 0.05, 0.02, 0.01] if quick else [0.4, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005]
    for variant, kw in [("fixed (midpoint)", dict(method="fixed", interpolate=False)),
                        ("fixed + interpolation", dict(method="fixed", interpolate=True)),
                        ("adaptive + interpolation", dict(method="adaptive", interpolate=True))]:
        for delt in sweeps:
            hf = replace(base, delt=delt, adaptive=delt / 8.0, **kw)
            rows.append(measure("fbm height field", variant, "delt", delt, scene_of(hf), o, d, ref_hits, ref_img,
                                steps_of(hf)))
    for eps in ([1e-2, 1e-3, 1e-4] if quick else [1e-2, 3e-3, 1e-3, 1e-4, 1e-5]):
        hf = replace(base, method="safe", epsilon=eps)
        rows.append(measure("fbm height field", "safe (Lipschitz)", "epsilon", eps, scene_of(hf), o, d, ref_hits,
                            ref_img, steps_of(hf)))
    return rows


# --------------------------------------------------------------------------- SDFs

def sdf_study(quick: bool) -> list[dict]:
    cam = T.PerspectiveCamera(position=(0.0, -4.5, 2.0), look_at=(0.0, 0.0, 0.3), fov=40.0)
    w, h = (80, 60) if quick else (W, H)
    o, d = eye_rays(cam, w, h)
    root = S.union(S.twist(S.box((0.35, 0.2, 0.8)), 2.5).translate(-0.8, 0, 0.2),
                   S.smooth_union(S.sphere(0.45), S.torus(0.55, 0.12).rotate((1, 0, 0), 70), k=0.15).translate(0.7, 0, 0.2),
                   S.box((3.0, 3.0, 0.05)).translate(0, 0, -0.65))

    def scene_of(shape):
        return T.Scene(camera=cam, objects=[T.Object(shape=shape)])

    ref = T.Sdf(root=root, epsilon=0.0, epsilon_abs=1e-10, max_steps=1_000_000)
    ref_hits = tracer.intersect(tracer.compile_scene(scene_of(ref)), o, d)
    ref_img = shade(scene_of(ref), o, d, ref_hits)
    sample = np.random.default_rng(0).choice(len(o), 200 if quick else 600, replace=False)

    def steps_of(shape):
        ops, params, st = pack_sdf(shape)
        lo, hi = st[12:15], st[15:18]

        def count(o, d):
            t0, t1 = clip(lo, hi, o[sample], d[sample])
            n = 0
            for oi, di, a, b in zip(o[sample], d[sample], t0, t1):
                if b > a:
                    n += _core.sdf_march(ops, params, st, tuple(oi), tuple(di), float(a), float(b))[2]
            return n / len(sample)
        return count

    rows = []
    for step in ([0.1, 0.05, 0.02, 0.01] if quick else [0.2, 0.1, 0.05, 0.02, 0.01, 0.005]):
        shape = T.Sdf(root=root, method="fixed_step", step=step, max_steps=1_000_000)
        rows.append(measure("SDF scene", "fixed step + interpolation", "step", step, scene_of(shape), o, d,
                            ref_hits, ref_img, steps_of(shape)))
    for omega, name in [(1.0, "sphere tracing"), (1.2, "over-relaxed 1.2"), (1.6, "over-relaxed 1.6")]:
        for eps in ([1e-2, 1e-3, 1e-4] if quick else [1e-2, 3e-3, 1e-3, 1e-4, 1e-5]):
            shape = T.Sdf(root=root, epsilon=eps, over_relaxation=omega)
            rows.append(measure("SDF scene", name, "epsilon", eps, scene_of(shape), o, d, ref_hits, ref_img,
                                steps_of(shape)))
    return rows


# --------------------------------------------------------------------------- report

def plot(rows: list[dict], field: str, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for variant in dict.fromkeys(r["variant"] for r in rows if r["field"] == field):
        rs = [r for r in rows if r["field"] == field and r["variant"] == variant]
        err = [max(r["mean_abs_t_error"], 1e-12) for r in rs]
        axes[0].loglog([r["seconds"] * 1e3 for r in rs], err, "o-", label=variant)
        axes[1].loglog([r["steps_per_ray"] for r in rs], err, "o-", label=variant)
    axes[0].set_xlabel("time for all eye rays (ms, one thread)")
    axes[1].set_xlabel("field evaluations per ray")
    for ax in axes:
        ax.set_ylabel("mean |t - t_ref| (m)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{field}: hit-distance error against time and steps")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(rows: list[dict], quick: bool) -> str:
    lines = ["# Ray marching: run time against error", "",
             "Generated by `python -m validation bench marching" + (" --quick" if quick else "") + "` "
             "(see `validation/bench_marching.py` for the method). One thread, the C core's batch ray query "
             "over one eye ray per pixel; the reference is the same field marched in float64 to a 1e-10 "
             "tolerance. Times are best of three on this machine and vary with its load; compare rows, not "
             "machines.", "",
             "| field | variant | parameter | time (ms) | Mrays/s | evaluations / ray | median abs t error (m) | "
             "mean abs t error (m) | max abs t error (m) | hit/miss mismatch | pixel RMSE |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['field']} | {r['variant']} | {r['param']} = {r['value']:g} | {r['seconds'] * 1e3:.1f} | "
                     f"{r['mrays_per_s']:.2f} | {r['steps_per_ray']:.1f} | {r['median_abs_t_error']:.2e} | "
                     f"{r['mean_abs_t_error']:.2e} | "
                     f"{r['max_abs_t_error']:.2e} | {r['mismatch_fraction'] * 100:.2f} % | {r['pixel_rmse']:.4f} |")
    lines += ["", "Reading it: the mean and max are dominated by the few rays that graze a ridge or a "
              "silhouette, where a relative hit threshold or a coarse step decides hit or miss differently "
              "from the reference (the mismatch column); the median is the accuracy of ordinary hits.", "",
              "![height fields](marching_heightfield.png)", "", "![SDFs](marching_sdf.png)", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench marching", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rays and parameter values")
    ap.add_argument("--out", default=os.path.join("docs", "benchmarks"))
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    rows = heightfield_study(args.quick) + sdf_study(args.quick)
    for r in rows:
        print(f"{r['field']:18s} {r['variant']:28s} {r['param']}={r['value']:<8g} {r['seconds'] * 1e3:8.1f} ms "
              f"{r['steps_per_ray']:8.1f} ev/ray  med {r['median_abs_t_error']:.2e} mean {r['mean_abs_t_error']:.2e}  mism {r['mismatch_fraction']:.4f} "
              f"rmse {r['pixel_rmse']:.4f}")
    from tracer.atomic import atomic_write_text
    atomic_write_text(os.path.join(args.out, "marching.json"), json.dumps(rows, indent=2))
    atomic_write_text(os.path.join(args.out, "marching.md"), markdown(rows, args.quick))
    plot(rows, "fbm height field", os.path.join(args.out, "marching_heightfield.png"))
    plot(rows, "SDF scene", os.path.join(args.out, "marching_sdf.png"))
    print(f"wrote {os.path.join(args.out, 'marching.md')}")
    return 0
