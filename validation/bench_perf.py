"""The performance benchmarks in one run, and the table of the performance targets.

    python -m validation bench perf [--quick] [--out DIR] [--summary-only] [--skip NAME,...]

Runs, one after another on this machine: bench rays (ray queries, BVH build, memory, PLY load
and the business card against Embree and the seed program), bench render (run time against
error against Mitsuba 3 and Cycles), bench threads, bench skips and bench adaptive, each
writing its own JSON and Markdown into DIR (default docs/benchmarks; with --quick,
out/bench-quick, so that quick figures never overwrite the full ones), then a profile of a
one-thread Cornell box render (perf, where installed) and the summary: DIR/../benchmarks.md
(docs/benchmarks.md by default) and DIR/perf.json, one row per target with what was measured,
the target and whether it is met.  --summary-only rebuilds the summary from the JSON files
already there; --skip leaves steps out (rays, render, threads, skips, adaptive, profile).
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from .timing import cpu_name

STEPS = ("rays", "render", "threads", "skips", "adaptive", "profile")

# why a target is not met where it is not: the causes the profiles and the detail pages show; the
# {figures} are this run's (figures())
WHY = {
    "rays": "an eight-wide BVH (256-byte nodes) slabbed four children per instruction (SSE) and a scalar "
            "double-precision watertight triangle test per candidate, one ray at a time; Embree intersects four to "
            "eight triangles per instruction from leaves that hold their vertices, and slabs eight children per "
            "instruction. A walk waits on each node's load and test in turn, not on the arithmetic; on the "
            "1M-triangle mesh random rays stall on node loads from the last-level cache (the traversal's arrays "
            "sit on 2 MiB pages). Walking eight rays of a batch side by side, each prefetching its next node, "
            "measures {interleave} in this run against one ray at a time (the same hits); rays from one origin "
            "(the primary rays here), whose walks share cached nodes, go one at a time. The single-precision "
            "SIMD core that would close the gap is not built yet.",
    "render": "Mitsuba's llvm_ad_rgb variant traces and shades {lanes} rays per instruction ({isa} wavefronts, "
              "Embree underneath); ours traces and shades one path at a time in double precision. With the "
              "same independent sampler we take {per_sample} Mitsuba llvm's time per sample (ours (independent) "
              "against it). Our stratified sampler (light and BSDF samples of the first bounces stratified) "
              "lowers the error per sample {strat_gain} against independent numbers ({strat_spp} spp), which puts us ahead of "
              "Mitsuba's independent sampler on {ahead}; with its own multijitter sampler Mitsuba gains as much "
              "or more (ours {mj} of that, the implicit shapes apart), so the gap is the time per sample. "
              "The profile below says where ours goes. The implicit-shapes scene is slow for a "
              "different reason: we sphere trace the SDF and march the height field, Mitsuba intersects their "
              "tessellation. Our whitted, a different estimator, is compared with the Whitted reference "
              "integrator written in Python over Mitsuba.",
    "cycles": "Cycles samples with a quasi-Monte Carlo pattern (Tabulated Sobol) on every dimension of a path; "
              "on the scenes dominated by direct light on glossy surfaces it "
              "reaches a given error with fewer samples than we do; where per-sample cost "
              "decides we are ahead of it: {cycles_ahead}.",
    "card": "the card is 50 reflective spheres with soft shadows and depth of field at 64 spp; the seed "
            "program is a tight float loop on one thread; we are 2 threads of a general tracer (double "
            "precision, a BVH over the spheres, stratified sampling). Its time is spread over the top-level "
            "traversal, sphere tests, camera rays (depth of field) and shading, no single hot spot.",
    "threads": "the renders are short ({thread_times} s at 2 threads) on this shared two-vCPU machine, where one "
               "scene's speed-up moves between runs; the tiles come from one queue in the C core (no Python call "
               "per tile), and the scenes measure {thread_range} in this run.",
}


def _span(values, fmt="{:.2f}", unit="x"):
    values = [v for v in values if v is not None]
    if not values:
        return "n/a"
    lo, hi = min(values), max(values)
    return (fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}") + unit


def _cpu_flags() -> set:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def _isa() -> str:
    """The widest vector ISA drjit's LLVM backend uses here (it vectorises for the host)."""
    flags = _cpu_flags()
    return "AVX-512" if "avx512f" in flags else ("AVX2" if "avx2" in flags else ("SSE" if flags else "unknown"))


def figures(out: str, isa: str = "unknown") -> dict:
    """The numbers the WHY paragraphs quote, from this run's JSON; isa: the run's (perf.json's versions)."""
    f = {"per_sample": "n/a", "ahead": "n/a", "mj": "n/a", "cycles_ahead": "n/a", "thread_times": "n/a",
         "thread_range": "n/a", "interleave": "n/a", "strat_gain": "n/a", "strat_spp": "n/a",
         "lanes": "8 or 16", "isa": "AVX2 or AVX-512"}
    lanes = {"AVX-512": "16", "AVX2": "8", "SSE": "4"}
    if isa in lanes:   # drjit's LLVM backend: 16 lanes with AVX-512, 8 with AVX2
        f["lanes"], f["isa"] = lanes[isa], isa
    qs = (_read(out, "rays") or {}).get("queries", [])
    if qs and all("interleave_speedup" in q for q in qs):
        f["interleave"] = ", ".join(f"{q['rays']} {q['query']} {q['interleave_speedup']:.2f}x" for q in qs)
    render = _read(out, "render") or {}
    per, ahead, mj, cyc, gain, gain_spp = [], [], [], [], [], set()
    for name, res in render.items():
        if res.get("integrator") != "path":
            continue
        rs = {r["renderer"]: r for r in res["rows"]}
        ours, ind = rs.get("ours (stratified)"), rs.get("ours (independent)")
        mjr = next((r for k, r in rs.items() if k.endswith("(multijitter)")), None)
        if ind and name != "implicit-shapes":
            per.append(1.0 / ind["efficiency_vs_mitsuba"])
        if ours and ind:   # relMSE at 64 spp (or the nearest count both measured): one run each, noisy
            a = {p["spp"]: p["relmse"] for p in ours["points"]}
            b = {p["spp"]: p["relmse"] for p in ind["points"]}
            both = sorted(set(a) & set(b), key=lambda n: abs(n - 64))
            if both and a[both[0]] > 0:
                gain.append(b[both[0]] / a[both[0]])
                gain_spp.add(both[0])
        if ours and ours["efficiency_vs_mitsuba"] >= 1.0:
            ahead.append(name)
        if ours and mjr and name != "implicit-shapes":
            mj.append(ours["efficiency"] / mjr["efficiency"])
        c = rs.get("Cycles (CPU)")
        if ours and c and ours["efficiency"] / c["efficiency"] >= 1.5:
            cyc.append((name, ours["efficiency"] / c["efficiency"]))
    if per:
        f["per_sample"] = _span(per, "{:.1f}")
    f["ahead"] = (", ".join(ahead[:-1]) + " and " + ahead[-1] if len(ahead) > 1 else ahead[0]) if ahead else "no scene"
    if mj:
        f["mj"] = _span(mj)
    if gain:
        f["strat_gain"] = f"{float(np.median(gain)):.1f}x in the median scene ({_span(gain, '{:.1f}')})"
        f["strat_spp"] = "/".join(str(n) for n in sorted(gain_spp))
    if cyc:
        f["cycles_ahead"] = _span([v for _, v in cyc], "{:.1f}") + " (" + ", ".join(n for n, _ in cyc) + ")"
    threads = _read(out, "threads") or []
    if threads:
        f["thread_times"] = _span([t.get("two_threads_s") for t in threads], "{:.2f}", "")
        f["thread_range"] = _span([t.get("speedup") for t in threads])
    return f


def _module(name):
    return importlib.import_module(f".bench_{name}", __package__)


def _read(out: str, name: str):
    p = os.path.join(out, f"{name}.json")
    if not os.path.exists(p):
        return None
    with open(p) as f:
        return json.load(f)


def profile(out: str, seconds_hint: float = 5.0) -> str | None:
    """perf's flat profile of a one-thread render of the Cornell box (80x80, path), or None."""
    perf = shutil.which("perf")
    if perf is None:
        return None
    code = ("import tracer; c = tracer.compile_scene(tracer.builtin('cornell-pbr')); "
            "tracer.render(c, width=80, height=80, spp=256, threads=1)")
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "perf.data")
        rec = subprocess.run([perf, "record", "-q", "-o", data, sys.executable, "-c", code],
                             capture_output=True, text=True)
        if rec.returncode != 0:
            return None
        rep = subprocess.run([perf, "report", "-i", data, "--no-children", "--stdio", "--percent-limit", "0.8",
                              "--sort", "symbol"], capture_output=True, text=True)
    lines = [l.rstrip().removesuffix("-").rstrip().removesuffix("-").rstrip()
             for l in rep.stdout.splitlines() if l.strip() and not l.startswith("#")]
    text = "\n".join(lines[:25])
    from tracer.atomic import atomic_write_text
    atomic_write_text(os.path.join(out, "profile.txt"), text + "\n")
    return text


def _versions() -> dict:
    v = {"python": platform.python_version(), "machine": platform.machine(), "cores": os.cpu_count()}
    v["cpu"] = cpu_name()
    v["isa"] = _isa()
    for mod in ("numpy", "mitsuba", "drjit", "embreex", "bpy"):
        try:
            m = importlib.import_module(mod)
            v[mod] = getattr(m, "__version__", None) or getattr(getattr(m, "app", None), "version_string", "?")
        except Exception:
            v[mod] = "not installed"
    return v


def targets(out: str) -> list[dict]:
    """One row per target: what, measured, target, met (None when not measured)."""
    rows = []

    def row(group, what, value, goal, met, fmt="{:.2f}", why=None):
        rows.append({"group": group, "what": what, "measured": None if value is None else fmt.format(value),
                     "target": goal, "met": met if value is not None else None, "why": why})

    rays = _read(out, "rays")
    if rays:
        for q in rays.get("queries", []):
            goal = 1.0 if q["rays"] == "primary" else 0.8
            r = q["ratio_ours_over_embree"]
            row("1 rays", f"{q['rays']} {q['query']} rays/s vs Embree (hits agree {100 * q['hit_agreement']:.3f} %)",
                r, f">= {goal:.1f}x", r >= goal and q["hit_agreement"] > 0.999, "{:.2f}x", "rays")
        b = rays["ours_build_s"] / rays["embree_build_s"]
        row("1 rays", f"BVH build of {rays['triangles']} triangles vs Embree's commit", b, "<= 1.5x", b <= 1.5, "{:.2f}x")
        row("1 rays", "mesh + BVH bytes per triangle", rays["ours_bytes_per_triangle"], "< 100",
            rays["ours_bytes_per_triangle"] < 100, "{:.0f}")
        if "ply_load_s" in rays:
            row("1 rays", "binary PLY load", rays["ply_load_s"], "< 0.5 s", rays["ply_load_s"] < 0.5, "{:.2f} s")
        if "card_speedup" in rays:
            row("3 card", "card 512x512 64 spp vs the seed program (g++ -O2)", rays["card_speedup"], ">= 10x",
                rays["card_speedup"] >= 10, "{:.1f}x", "card")
    render = _read(out, "render")
    if render:
        for name, res in render.items():
            rs = {r["renderer"]: r for r in res["rows"]}
            ours, ind = rs.get("ours (stratified)"), rs.get("ours (independent)")
            if ours is None or ind is None:
                continue
            # the same sampler on both sides: independent against Mitsuba's independent, stratified against
            # its multijitter (Cycles: each with its own default, a Sobol pattern there)
            e = ind["efficiency_vs_mitsuba"]
            against = ("Mitsuba llvm" if res["integrator"] == "path" else
                       "the Whitted reference integrator (Python, on Mitsuba llvm)")
            row("2 render", f"{name} ({res['integrator']}): efficiency vs {against}, both independent", e, ">= 1.0x",
                e >= 1.0, "{:.2f}x", "render")
            mj = next((r for k, r in rs.items() if k.endswith("(multijitter)")), None)
            if mj is not None and res["integrator"] == "path":
                e2 = ours["efficiency"] / mj["efficiency"]
                row("2 render", f"{name}: efficiency, our stratified vs Mitsuba llvm's multijitter", e2, ">= 1.0x",
                    e2 >= 1.0, "{:.2f}x", "render")
            cyc = rs.get("Cycles (CPU)")
            if cyc is not None:
                c = ours["efficiency"] / cyc["efficiency"]
                row("2 render", f"{name}: efficiency vs Cycles, each its default sampler "
                    f"({cyc.get('reference', 'Mitsuba')} reference)", c,
                    ">= 3x", c >= 3.0, "{:.2f}x", "cycles")
    threads = _read(out, "threads")
    if threads:
        for t in threads:
            row("4 threads", f"{t['scene']} 2 threads vs 1", t["speedup"], ">= 1.9x", t["speedup"] >= 1.9, "{:.2f}x",
                "threads")
    return rows


def summary(out: str, path: str, quick: bool) -> str:
    """Judge the targets from the benchmarks' JSON in out, write perf.json (the versions, the machine, the
    rows, the profile) and the page at path from it (markdown()); returns the page."""
    from tracer.atomic import atomic_write_text
    prof = os.path.join(out, "profile.txt")
    profile_text = None
    if os.path.exists(prof):
        with open(prof) as f:
            profile_text = f.read().rstrip()
    doc = {"versions": _versions(), "quick": quick, "targets": targets(out), "profile": profile_text}
    atomic_write_text(os.path.join(out, "perf.json"), json.dumps(doc, indent=2))
    text = markdown(doc, out, os.path.relpath(out, os.path.dirname(os.path.abspath(path)) or "."))
    atomic_write_text(path, text)
    return text


def targets_table(rows: list[dict]) -> list[str]:
    """The targets' Markdown table, one line per row of targets() (this page's and README's)."""
    lines = ["| target | measured | goal | met |", "|---|---:|---:|:---:|"]
    for r in rows:
        met = "n/a" if r["met"] is None else ("yes" if r["met"] else "**no**")
        lines.append(f"| {r['group']}: {r['what']} | {r['measured'] or 'not measured'} | {r['target']} | {met} |")
    return lines


def markdown(doc: dict, out: str, rel: str) -> str:
    """docs/benchmarks.md from perf.json's doc and the detail JSON beside it in out (rel: out as the page
    links it): nothing read from the machine the page is written on."""
    rows, v, quick = doc["targets"], doc["versions"], doc.get("quick", False)
    lines = ["# Benchmarks", "",
             f"Generated by `python -m validation bench perf{' --quick' if quick else ''}` "
             "(validation/bench_perf.py), which runs every benchmark below side by side on one machine. "
             "The machine is shared and noisy: read the ratios, each measured within one run.", "",
             f"- machine: {v['cpu']}, {v['cores']} cores ({v['machine']}), Python {v['python']}",
             f"- numpy {v['numpy']}, mitsuba {v['mitsuba']}, drjit {v['drjit']}, embreex {v['embreex']}, bpy {v['bpy']}",
             "", "## The performance targets", ""] + targets_table(rows)
    missed = sorted({r["why"] for r in rows if r["met"] is False and r["why"]})
    if missed:
        lines += ["", "## Where a target is not met, and why", ""]
        fig = figures(out, v.get("isa", "unknown"))
        lines += [f"- **{k}**: {WHY[k].format(**fig)}" for k in missed]
    if doc.get("profile"):
        lines += ["", "## Profile of what remains", "",
                  "perf, a one-thread render of cornell-pbr (80x80, 256 spp, path), self time by function:", "",
                  "```", doc["profile"], "```"]
    lines += ["", "## Detail pages", ""]
    for name, what in (("rays", "ray queries, build, memory, card, against Embree"),
                       ("render", "run time against error, against Mitsuba 3 and Cycles"),
                       ("threads", "1 against 2 threads"), ("skips", "each acceleration skip on against off"),
                       ("adaptive", "adaptive against uniform sampling at equal time"),
                       ("marching", "ray marching and sphere tracing: run time against error"),
                       ("cluster", "Dask rendering overhead"),
                       ("estimator", "noise per sample against Cycles on Blender's scenes, each sampling choice's gain"),
                       ("estimator-mitsuba", "noise per sample against Mitsuba 3, same sampler and film"),
                       ("denoise", "denoised renders against Cycles' denoised ones"),
                       ("blender_export", "many instances: export and scene build against Cycles' sync"),
                       ("viewport", "the Rendered viewport's latencies, F12 beside Cycles")):
        if os.path.exists(os.path.join(out, f"{name}.md")):
            lines.append(f"- [{name}]({rel}/{name}.md): {what}")
    render = _read(out, "render")
    if render:
        lines += ["", "## Run time against error, every validation scene", "",
                  "Efficiency 1 / (relMSE x time) as a ratio to Mitsuba llvm_ad_rgb (higher is better); "
                  "start-up apart. Cycles' error is against its own converged render where its shading functions "
                  "differ from Mitsuba's (its bias against Mitsuba's reference is in the detail page).", "",
                  "| scene | integrator | ours (stratified) | ours (independent) | Mitsuba llvm | Mitsuba llvm, multijitter | "
                  "Mitsuba scalar | Cycles | Cycles' error against |", "|---|---|---:|---:|---:|---:|---:|---:|---|"]
        for name, res in render.items():
            rs = {r["renderer"]: r for r in res["rows"]}

            def eff(label):
                return f"{rs[label]['efficiency_vs_mitsuba']:.2f}" if label in rs else ""
            llvm = next((k for k in rs if k.startswith("Mitsuba llvm") and "(" not in k), "")
            mjk = next((k for k in rs if k.endswith("(multijitter)")), "")
            cyc = rs.get("Cycles (CPU)", {})
            lines.append(f"| {name} | {res['integrator']} | {eff('ours (stratified)')} | {eff('ours (independent)')} | "
                         f"{eff(llvm)} | {eff(mjk)} | {eff('Mitsuba scalar_rgb')} | {eff('Cycles (CPU)')} | "
                         f"{cyc.get('reference', 'Mitsuba') if cyc else ''} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench perf")
    ap.add_argument("--quick", action="store_true", help="the benchmarks' quick modes (a 200k-triangle mesh)")
    ap.add_argument("--out", default=None)
    ap.add_argument("--summary-only", action="store_true")
    ap.add_argument("--skip", default="", help=f"comma-separated steps to leave out: {', '.join(STEPS)}")
    args = ap.parse_args(argv)
    out = args.out or (os.path.join("out", "bench-quick") if args.quick else os.path.join("docs", "benchmarks"))
    skip = set(filter(None, args.skip.split(",")))
    if skip - set(STEPS):
        ap.error(f"--skip: unknown {', '.join(sorted(skip - set(STEPS)))}")
    os.makedirs(out, exist_ok=True)
    if not args.summary_only:
        for step in STEPS:
            if step in skip:
                continue
            t0 = time.perf_counter()
            print(f"== bench {step}", flush=True)
            if step == "profile":
                if profile(out) is None:
                    print("perf is not installed or not allowed here: no profile", flush=True)
            else:
                extra = (["--triangles", "200000"] if step == "rays" else ["--quick"]) if args.quick else []
                rc = _module(step).main(["--out", out] + extra)
                if rc:
                    print(f"bench {step} failed (exit {rc})", flush=True)
                    return rc
            print(f"== bench {step}: {time.perf_counter() - t0:.0f} s", flush=True)
    path = os.path.join(os.path.dirname(os.path.abspath(out)), "benchmarks.md")
    text = summary(out, path, args.quick)
    print(text)
    print("wrote", path)
    return 0
