"""What rendering on a Dask cluster costs, and what it would gain on N machines.

    python -m validation bench cluster [--quick] [--out docs/benchmarks]

On this machine (one machine: the workers share its cores, so the speed-up to expect is
about 1x; the point is the overhead) it measures, side by side in one run:
  - the plain multi-threaded render (tracer.render, all cores) of a benchmark frame;
  - the same frame on a LocalCluster of 1 and of 2 worker processes, as sample passes and
    as tiles x passes, warm (scene already on the workers) and cold (first render: scatter,
    compile), as ratios to the plain render;
  - the per-task overhead: the round trip of an empty Dask task, and the extra time a render
    task costs over its share of the plain render;
  - the client-side merge of one pass (parallel Welford over the image) per megapixel.
From these it models a cluster of N identical machines (time = the slowest machine's tasks
+ per-task overhead + moving results over the network + merging), for a 4K 1024-spp frame
and a 250-frame 1080p animation, with the cost per sample measured here.  The network rate
is an assumption (stated in the output), not a measurement.  Results:
docs/benchmarks/cluster.{md,json}.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time


import tracer
from tracer import cluster

NETWORK_BYTES_PER_S = 1.0e9      # assumed: 10 Gbit/s Ethernet at ~80 % of line rate


def _best(f, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def _noop():
    return None


def measure(quick: bool) -> dict:
    scene = tracer.builtin("cornell")
    w, h, spp = (160, 120, 32) if quick else (320, 240, 64)
    repeat = 2 if quick else 3
    compiled = tracer.compile_scene(scene)
    kw = dict(width=w, height=h, spp=spp, seed=1)
    tracer.render(compiled, width=32, height=24, spp=1)             # warm the core
    plain = _best(lambda: tracer.render(compiled, **kw), repeat)
    rows = [{"mode": "plain tracer.render (all cores)", "workers": 0, "tasks": 1, "cold_s": None, "warm_s": plain}]
    overheads = {}
    for n in (1, 2):
        t0 = time.perf_counter()
        client = cluster.client_for(f"local:{n}")
        start = time.perf_counter() - t0
        try:
            client.submit(_noop, pure=False).result()
            trip = [0.0] * 50
            for i in range(len(trip)):
                t0 = time.perf_counter()
                client.submit(_noop, pure=False).result()
                trip[i] = time.perf_counter() - t0
            t0 = time.perf_counter()
            client.gather([client.submit(_noop, pure=False) for _ in range(200)])
            burst = (time.perf_counter() - t0) / 200
            overheads[n] = {"cluster_start_s": start, "empty_task_round_trip_ms": 1e3 * statistics.median(trip),
                            "empty_task_throughput_ms": 1e3 * burst}
            for passes, tiles in ((8, 1), (2, 4), (32, 1)):
                t0 = time.perf_counter()
                cluster.render(scene, client, passes=passes, tiles=tiles, **kw)   # cold: scatter and compile
                cold = time.perf_counter() - t0
                warm = _best(lambda: cluster.render(scene, client, passes=passes, tiles=tiles, **kw), repeat)
                rows.append({"mode": f"LocalCluster, {passes} passes x {tiles} tiles", "workers": n,
                             "tasks": passes * tiles, "cold_s": cold, "warm_s": warm})
        finally:
            cluster.close_client(client)
    for r in rows:
        r["speedup_vs_plain"] = plain / r["warm_s"]
        r["overhead_per_task_ms"] = None if r["workers"] == 0 else 1e3 * (r["warm_s"] - plain) / r["tasks"]
    # the client-side merge of one pass, per megapixel
    a = tracer.render(compiled, width=w, height=h, spp=2, sample_range=(0, 1))
    b = tracer.render(compiled, width=w, height=h, spp=2, sample_range=(1, 2))
    merge_s = _best(lambda: tracer.merge(a, b), 5)
    merge_per_mpix = merge_s / (w * h / 1e6)
    # cost of one sample on this machine, all cores (seconds per pixel-sample)
    per_sample = plain / (w * h * spp)
    return {"scene": "cornell (Whitted, built in)", "size": [w, h], "spp": spp, "threads": os.cpu_count(),
            "plain_s": plain, "rows": rows, "dask": overheads, "merge_s_per_megapixel": merge_per_mpix,
            "seconds_per_pixel_sample": per_sample}


def model(m: dict, machines=(1, 2, 4, 8, 16, 32, 64)) -> dict:
    """Time on N machines like this one, from the measured costs."""
    task_ms = max(r["overhead_per_task_ms"] for r in m["rows"] if r["workers"] == 1 and r["tasks"] >= 8)
    task_s = max(task_ms, 0.0) / 1e3
    c = m["seconds_per_pixel_sample"]
    merge = m["merge_s_per_megapixel"]
    out = {"assumed_network_bytes_per_s": NETWORK_BYTES_PER_S, "task_overhead_s": task_s, "still": [], "animation": []}
    # a 4K 1024-spp still as K = 4 N tasks, either sample passes over the whole image (each
    # result is the full mean + M2 image, 24 bytes a pixel, merged on the client one after the
    # other) or tiles (each result 1/K of the image, pasted).  Machines finish their waves of N
    # tasks together; the client drains results as they come, so
    #   time = max(compute + 4 task overheads, (K - N) results' client time) + the last wave's.
    W, H, S = 3840, 2160, 1024
    one = c * W * H * S
    for split in ("passes", "tiles"):
        for n in machines:
            k = 4 * n
            compute = one / n + 4 * task_s
            size = W * H * 24 / (1 if split == "passes" else k)
            client = size / NETWORK_BYTES_PER_S + (merge * W * H / 1e6 if split == "passes" else 0.0)
            total = max(compute, (k - n) * client) + n * client
            out["still"].append({"split": split, "machines": n, "tasks": k, "seconds": total, "speedup": one / total,
                                 "client_s": k * client})
    # 250 frames of 1920x1080 at 128 spp: one task per frame, 8-bit-free float results (12 bytes a pixel)
    F, W2, H2, S2 = 250, 1920, 1080, 128
    frame = c * W2 * H2 * S2
    for n in machines:
        compute = math.ceil(F / n) * frame
        transfer = W2 * H2 * 12 / NETWORK_BYTES_PER_S            # overlaps the other frames but the last
        total = compute + math.ceil(F / n) * task_s + transfer
        out["animation"].append({"machines": n, "tasks": F, "seconds": total, "speedup": F * frame / total})
    out["still_one_machine_s"] = one
    out["animation_one_machine_s"] = F * frame
    return out


def markdown(m: dict, mod: dict, quick: bool) -> str:
    lines = ["# Rendering on a Dask cluster: overhead and a model", "",
             "Generated by `python -m validation bench cluster" + (" --quick" if quick else "") + "` (method in "
             "`validation/bench_cluster.py`). One machine of " f"{m['threads']} cores: the LocalCluster's workers share "
             "them, so about 1x is the expected speed-up and the interest is the overhead. Each render task uses all "
             "cores. The machine is shared and noisy: compare rows of one run.", "",
             f"Frame: {m['scene']}, {m['size'][0]}x{m['size'][1]}, {m['spp']} spp; plain render {m['plain_s']:.3f} s.", "",
             "| mode | workers | tasks | cold (s) | warm (s) | speed-up vs plain | overhead per task (ms) |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for r in m["rows"]:
        cold = "" if r["cold_s"] is None else f"{r['cold_s']:.3f}"
        ov = "" if r["overhead_per_task_ms"] is None else f"{r['overhead_per_task_ms']:.1f}"
        lines.append(f"| {r['mode']} | {r['workers']} | {r['tasks']} | {cold} | {r['warm_s']:.3f} | "
                     f"{r['speedup_vs_plain']:.2f}x | {ov} |")
    lines += ["", "| Dask, workers | cluster start (s) | empty task round trip (ms) | empty tasks in a burst (ms each) |",
              "|---:|---:|---:|---:|"]
    for n, d in m["dask"].items():
        lines.append(f"| {n} | {d['cluster_start_s']:.2f} | {d['empty_task_round_trip_ms']:.2f} | "
                     f"{d['empty_task_throughput_ms']:.2f} |")
    lines += ["", f"Merging one pass on the client: {1e3 * m['merge_s_per_megapixel']:.1f} ms per megapixel.", "",
              "## Model: N machines like this one", "",
              f"From the measured cost of a pixel-sample ({m['seconds_per_pixel_sample'] * 1e9:.1f} ns on all cores), "
              f"the worst measured per-task overhead ({1e3 * mod['task_overhead_s']:.1f} ms), the merge cost above and "
              f"an **assumed** network of {mod['assumed_network_bytes_per_s'] / 1e9:.1f} GB/s into the client. "
              "The still is split into 4 tasks per machine, either sample passes over the whole image (each result the "
              "full mean and M2 image, 24 bytes a pixel, merged on the client) or tiles (results a tile in size, "
              "pasted; the model assumes tiles of equal cost, which real scenes do not have: more tiles than machines "
              "evens it out). The animation is one task per frame.", "",
              f"4K (3840x2160) at 1024 spp: {mod['still_one_machine_s'] / 60:.1f} min on one machine.", "",
              "| split | machines | tasks | time (s) | speed-up | client receiving + merging, all tasks (s) |",
              "|---|---:|---:|---:|---:|---:|"]
    for r in mod["still"]:
        lines.append(f"| {r['split']} | {r['machines']} | {r['tasks']} | {r['seconds']:.1f} | {r['speedup']:.1f}x | "
                     f"{r['client_s']:.1f} |")
    lines += ["", f"250 frames of 1920x1080 at 128 spp: {mod['animation_one_machine_s'] / 3600:.2f} h on one machine.", "",
              "| machines | time (min) | speed-up |", "|---:|---:|---:|"]
    for r in mod["animation"]:
        lines.append(f"| {r['machines']} | {r['seconds'] / 60:.1f} | {r['speedup']:.1f}x |")
    lines += ["", "Frames scale until the frame count stops dividing evenly; a still split into passes scales until "
              "the client's network and merging (which grow with the number of full-image passes) catch up with the "
              "shrinking compute share, while tiles keep the client's share at one image.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench cluster")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join("docs", "benchmarks"))
    args = ap.parse_args(argv)
    m = measure(args.quick)
    mod = model(m)
    for r in m["rows"]:
        print(f"{r['mode']:40s} workers {r['workers']} tasks {r['tasks']:3d}: warm {r['warm_s']:.3f} s "
              f"({r['speedup_vs_plain']:.2f}x plain)", flush=True)
    from tracer.atomic import atomic_write_text
    os.makedirs(args.out, exist_ok=True)
    atomic_write_text(os.path.join(args.out, "cluster.json"), json.dumps({"measured": m, "model": mod}, indent=2))
    atomic_write_text(os.path.join(args.out, "cluster.md"), markdown(m, mod, args.quick))
    print("wrote", os.path.join(args.out, "cluster.md"))
    return 0
