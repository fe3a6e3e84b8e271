"""Ray-query and rendering baselines against Embree (embreex), in one run on this machine.

    python -m validation bench rays [--triangles N] [--out docs/benchmarks]

Measured side by side, as ratios (the machine is shared and noisy; each figure is the median
of three runs):
  - BVH build of an N-triangle mesh (ours: tracer.compile_scene; Embree: the commit forced by
    one ray, TBB threads);
  - closest-hit and occlusion queries, one thread, for coherent primary rays (512 x 512 eye
    rays), random rays inside the bounding box, and diffuse-bounce rays from the primary hits;
    both get the same rays, and the fraction of rays whose hit agrees is reported; ours one ray
    at a time (the default) and also eight side by side (interleave=True), which must give the
    same hits to the bit;
  - resident memory per triangle of our mesh + BVH;
  - rendering: 1 thread against 2 threads on the card and Cornell scenes, and the card against
    the seed's compiled program (g++ -O2).
The performance issue's ray-query targets are read from this table.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np

import tracer
from tracer.scene import types as T
from tracer.scenes import geometry as G


def median_time(fn, reps: int = 3):
    ts, out = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def rays_for(V: np.ndarray, rng):
    lo, hi = V.min(0), V.max(0)
    ctr, ext = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    W = H = 512
    eye = ctr + np.array([0.0, -0.9 * ext, 0.35 * ext])
    fwd = (ctr - eye) / np.linalg.norm(ctr - eye)
    right = np.cross(fwd, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    t = np.tan(np.radians(40) / 2)
    px, py = np.meshgrid((np.arange(W) + 0.5) / W * 2 - 1, 1 - (np.arange(H) + 0.5) / H * 2)
    d = fwd[None] + t * (px.reshape(-1, 1) * right[None] + py.reshape(-1, 1) * up[None])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.repeat(eye[None], W * H, 0)
    ro = lo + rng.random((W * H, 3)) * (hi - lo)
    rd = rng.normal(size=(W * H, 3))
    rd /= np.linalg.norm(rd, axis=1, keepdims=True)
    return {"primary": (o, d), "random": (ro, rd)}, ext


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench rays")
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--out", default=os.path.join("docs", "benchmarks"))
    args = ap.parse_args(argv)
    rng = np.random.default_rng(1)
    mesh = G.knot_for_triangles(args.triangles)
    V, F = mesh.positions, mesh.faces
    res: dict = {"triangles": int(len(F))}
    scene = T.Scene(objects=[T.Object(shape=T.Mesh(data=mesh, smooth=False))])
    t_build, compiled = median_time(lambda: tracer.compile_scene(scene))
    st = compiled.stats()
    res["ours_build_s"] = t_build
    res["ours_bytes_per_triangle"] = st["mesh_bytes"] / len(F)
    # loading the mesh from a binary PLY (the scene-format path), apart from the BVH build
    import tempfile
    from tracer.scene.ply import read_ply, write_ply
    with tempfile.TemporaryDirectory() as tmp:
        ply = os.path.join(tmp, "knot.ply")
        write_ply(ply, mesh)
        res["ply_load_s"], _ = median_time(lambda: read_ply(ply))
    try:
        from embreex import rtcore as rtc, rtcore_scene as rtcs
        from embreex.mesh_construction import TriangleMesh
        dev = rtc.EmbreeDevice()

        def build():
            s = rtcs.EmbreeScene(dev)
            TriangleMesh(s, V.astype(np.float32), F.astype(np.int32))
            s.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32))
            return s
        build()                                   # the first commit starts TBB's threads
        t_eb, emb = median_time(build)
        res["embree_build_s"] = t_eb
    except ImportError:
        emb = None
    sets, ext = rays_for(V.astype(np.float64), rng)
    prim = tracer.intersect(compiled, *sets["primary"])
    hit = np.isfinite(prim["t"])
    P = sets["primary"][0][hit] + prim["t"][hit, None] * sets["primary"][1][hit]
    n = prim["normal"][hit]
    n = np.where((np.einsum("ij,ij->i", n, sets["primary"][1][hit]) > 0)[:, None], -n, n)
    bd = n + rng.normal(size=n.shape) / np.sqrt(3)
    bd /= np.linalg.norm(bd, axis=1, keepdims=True)
    sets["diffuse"] = (P + n * 1e-4 * ext, bd)
    rows = []
    for name, (o, d) in sets.items():
        for query in ("closest", "occluded"):
            if query == "closest":
                t_ours, ours = median_time(lambda: tracer.intersect(compiled, o, d))
                t_side, side = median_time(lambda: tracer.intersect(compiled, o, d, interleave=True))
                ours_hit = np.isfinite(ours["t"])
                same = all(np.array_equal(ours[k], side[k]) for k in ours)
            else:
                t_ours, ours_hit = median_time(lambda: tracer.occluded(compiled, o, d))
                t_side, side_hit = median_time(lambda: tracer.occluded(compiled, o, d, interleave=True))
                same = bool(np.array_equal(ours_hit, side_hit))
            row = {"rays": name, "query": query, "n": len(o), "ours_Mrays_s": len(o) / t_ours / 1e6,
                   "ours_side_by_side_Mrays_s": len(o) / t_side / 1e6, "interleave_speedup": t_ours / t_side,
                   "interleave_same_hits": same}
            if emb is not None:
                o32, d32 = o.astype(np.float32), d.astype(np.float32)
                q = "INTERSECT" if query == "closest" else "OCCLUDED"
                t_emb, er = median_time(lambda: emb.run(o32, d32, query=q, output=1 if q == "INTERSECT" else None))
                e_hit = (np.asarray(er["primID"]) >= 0) if isinstance(er, dict) else (np.asarray(er) >= 0)
                row["embree_Mrays_s"] = len(o) / t_emb / 1e6
                row["ratio_ours_over_embree"] = row["ours_Mrays_s"] / row["embree_Mrays_s"]
                row["hit_agreement"] = float((e_hit == ours_hit).mean())
            rows.append(row)
            print(json.dumps(row), flush=True)
    res["queries"] = rows
    # rendering: threads, and the card against the seed program
    for name in ("card", "cornell"):
        sc = tracer.compile_scene(tracer.builtin(name))
        t1, _ = median_time(lambda: tracer.render(sc, width=256, height=256, spp=16, threads=1), reps=1)
        t2, _ = median_time(lambda: tracer.render(sc, width=256, height=256, spp=16, threads=2), reps=1)
        res[f"{name}_speedup_2_threads"] = t1 / t2
        print(name, "1 thread %.2fs, 2 threads %.2fs, speed-up %.2f" % (t1, t2, t1 / t2), flush=True)
    try:
        from . import card as C
        import tempfile
        exe = C.build_program(tempfile.mkdtemp())
        t_seed, _ = median_time(lambda: C.run_program(exe), reps=1)
        t_ours, _ = median_time(lambda: tracer.render(tracer.builtin("card"), spp=64, threads=2), reps=1)
        res["card_seed_s"], res["card_ours_s"], res["card_speedup"] = t_seed, t_ours, t_seed / t_ours
        print("card: seed %.2fs, ours %.2fs (2 threads), %.1fx" % (t_seed, t_ours, t_seed / t_ours), flush=True)
    except Exception as e:
        res["card_error"] = str(e)
    os.makedirs(args.out, exist_ok=True)
    from tracer.atomic import atomic_write_text
    atomic_write_text(os.path.join(args.out, "rays.json"), json.dumps(res, indent=2))
    lines = ["# Ray queries and rendering: baseline against Embree", "",
             "Generated by `python -m validation bench rays` (method: `validation/bench_rays.py`). One thread for the "
             "queries; medians of three runs; the machine is shared, so read the ratios.", "",
             f"- mesh: {res['triangles']} triangles (a torus knot); our build {res['ours_build_s']:.2f} s"
             + (f", Embree's upload + commit {res['embree_build_s']:.2f} s (ratio ours / Embree {res['ours_build_s'] / res['embree_build_s']:.1f})"
                if "embree_build_s" in res else "")
             + f"; our mesh + BVH {res['ours_bytes_per_triangle']:.0f} bytes per triangle; reading it from a binary PLY "
               f"{res['ply_load_s']:.2f} s",
             f"- rendering speed-up from 1 to 2 threads: card {res['card_speedup_2_threads']:.2f}x, cornell "
             f"{res['cornell_speedup_2_threads']:.2f}x",
             (f"- the business card at 512x512, 64 spp: the seed program {res['card_seed_s']:.1f} s (g++ -O2, one thread), "
              f"ours {res['card_ours_s']:.1f} s (two threads): {res['card_speedup']:.1f}x" if "card_seed_s" in res else ""),
             "", "Ours walks the rays of a batch through the BVH one at a time (the default); 'side by side' is the "
             "same query with interleave=True, eight rays walking in turn, each prefetching its next node while the "
             "others take their turn (runs of 64 rays from one origin, the primary rays here, still go one at a "
             "time), which must give the same hits to the bit ('same hits').", "",
             "| rays | query | ours (Mrays/s) | ours, side by side | side by side vs one at a time | same hits | "
             "Embree (Mrays/s) | ours / Embree | hit agreement |",
             "|---|---|---:|---:|---:|:---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['rays']} | {r['query']} | {r['ours_Mrays_s']:.2f} | {r['ours_side_by_side_Mrays_s']:.2f} | "
                     f"{r['interleave_speedup']:.2f}x | {'yes' if r['interleave_same_hits'] else '**no**'} | "
                     f"{r.get('embree_Mrays_s', float('nan')):.2f} | "
                     f"{r.get('ratio_ours_over_embree', float('nan')):.2f} | {r.get('hit_agreement', float('nan')) * 100:.3f} % |")
    atomic_write_text(os.path.join(args.out, "rays.md"), "\n".join(lines) + "\n")
    print("wrote", os.path.join(args.out, "rays.md"))
    return 0
