"""Mitsuba 3 scenes from the wild: every scene of the corpus (validation/mitsuba/wild/: scenes
published by others, each folder with its SOURCE.md, and the generated user-style scenes) read
unmodified by our importer and by Mitsuba, rendered by both at the same sample count, and judged:

- loads: ours and Mitsuba's; a scene we refuse must be refused in one line naming the file, the line
  and what is not supported (a scene Mitsuba itself cannot render, such as one without a sensor, is
  reported as such);
- z-test: `runs` independent renders each (seeds 0..runs-1), every pixel-channel's difference of
  the two means over the standard error of that difference from both renderers' own spread
  (Welch's t with 2 (runs - 1) degrees of freedom), Sidak-corrected at 1 % over the pixel-channels,
  passing at 99.75 % (Mitsuba's own rule for its render tests);
- the ratio of the image means, with its standard error;
- efficiency: Mitsuba's time x variance over ours (above 1: we reach an equal error sooner).

    python -m validation mitsuba-wild [--budget N] [--runs K] [--extra DIR ...] [--only NAME ...]

--extra adds scenes from other folders (a checkout of mitsuba-tutorials' scenes, say) to the run
and its page without copying them here.  The page is docs/validation/mitsuba-wild.md, its rows
beside it as JSON (tests/test_docs_fresh.py checks the pair); README.md shows its table."""
from __future__ import annotations

import argparse
import glob
import json
import os
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CORPUS = os.path.join(HERE, "mitsuba", "wild")
DOC = os.path.join(ROOT, "docs", "validation", "mitsuba-wild.md")
PASS_FRACTION = 0.9975
SKIP_DIRS = {"include", "meshes", "textures"}      # files other scenes include, not scenes


def corpus_scenes(extra: tuple = ()) -> list[tuple[str, str]]:
    """(name, path) of every scene: each XML below the corpus (and the extra folders) whose folders
    are not ones scenes include from; its name is its path below the corpus (an extra folder's own
    name first), whose first part is its source."""
    out = []
    for base in (CORPUS, *extra):
        prefix = () if base == CORPUS else (os.path.basename(os.path.normpath(base)),)
        for path in sorted(glob.glob(os.path.join(base, "**", "*.xml"), recursive=True)):
            rel = os.path.relpath(path, base)
            if SKIP_DIRS & set(rel.split(os.sep)[:-1]):
                continue
            out.append((os.path.join(*prefix, rel), path))
    return out


def welch_pass_fraction(a: np.ndarray, b: np.ndarray) -> float:
    """a, b: (runs, h, w, 3) independent renders of two renderers. The share of pixel-channels whose
    two-sided p-value of (mean a - mean b) / sqrt(var a / n + var b / n), Student's t with 2 (n - 1)
    degrees of freedom, exceeds the Sidak-corrected 1 %."""
    from scipy import stats
    n = a.shape[0]
    se = np.sqrt(a.var(0, ddof=1) / n + b.var(0, ddof=1) / n)
    diff = np.abs(a.mean(0) - b.mean(0))
    t = np.where(se > 0, diff / np.maximum(se, 1e-300), np.where(diff > 1e-6 * (np.abs(a.mean(0)) + 1e-6), np.inf, 0.0))
    alpha = 1 - (1 - 0.01) ** (1 / t.size)
    return float(np.mean(2 * stats.t.sf(t, 2 * (n - 1)) > alpha))


def run_scene(path: str, budget: int, runs: int) -> dict:
    """One scene's row (see the module's docstring)."""
    import mitsuba as mi
    import tracer
    from tracer.scene import SceneError
    from tracer.scene.mitsuba_xml import load_mitsuba
    from .mitsuba.convert import variant
    v = variant()
    row: dict = {"variant": v}
    try:
        scene = load_mitsuba(path)
        row["ours"] = "loads"
    except SceneError as e:
        msg = str(e)
        row["ours"] = "refuses"
        row["reason"] = msg.split(": ", 1)[1] if ": " in msg else msg
        row["one_line"] = "\n" not in msg and os.path.basename(path) in msg
        scene = None
    try:
        mscene = mi.load_file(path)
        row["mitsuba"] = "loads" if mscene.sensors() else "loads, no sensor"
    except Exception as e:          # Mitsuba's own refusal (an invalid or a Mitsuba 2 scene)
        row["mitsuba"] = "refuses"
        row["mitsuba_reason"] = str(e).strip().splitlines()[0][:200]
        mscene = None
    if mscene is not None and not mscene.sensors():
        row["status"] = "no sensor (nothing to render)"
        return row
    if scene is None or mscene is None:
        row["status"] = ("refused" if mscene is not None else "both refuse") if scene is None else "Mitsuba refuses"
        return row
    rs = scene.render
    w, h = (rs.region[2] - rs.region[0], rs.region[3] - rs.region[1]) if rs.region else (rs.width, rs.height)
    spp = max(1, budget // (w * h * runs))
    ours, theirs, t_ours, t_mi = [], [], 0.0, 0.0
    compiled = tracer.compile_scene(scene)
    integrator = None
    if mscene.integrator() is None:     # Mitsuba 3.9 renders nothing without one; ours defaults to path
        integrator = mi.load_dict({"type": "path"})
        row["note"] = "no integrator: Mitsuba given its path integrator, as the tracer defaults to"
    for k in range(runs):
        t0 = time.perf_counter()
        ours.append(tracer.render(compiled, spp=spp, seed=k).image.astype(np.float64))
        t_ours += time.perf_counter() - t0
        t0 = time.perf_counter()
        img = np.array(mi.render(mscene, seed=k, spp=spp, integrator=integrator), np.float64)
        t_mi += time.perf_counter() - t0
        theirs.append(img[..., :3])
    a, b = np.stack(ours), np.stack(theirs)
    if a.shape != b.shape:
        row.update(status="FAIL", reason=f"image {a.shape[2]}x{a.shape[1]} where Mitsuba's is {b.shape[2]}x{b.shape[1]}")
        return row
    frac = welch_pass_fraction(a, b)
    ma, mb = a.mean((1, 2, 3)), b.mean((1, 2, 3))
    if not a.any() and not b.any():     # nothing to see (no shapes, no lights): black in both
        row.update(status="pass", width=w, height=h, spp=spp * runs, runs=runs, fraction_passing=frac, mean_ratio=1.0,
                   mean_ratio_se=0.0, seconds_ours=t_ours, seconds_mitsuba=t_mi, efficiency=None,
                   note=(row.get("note", "") + "; " if row.get("note") else "") + "both images black")
        return row
    ratio = float(ma.mean() / max(mb.mean(), 1e-12))
    se = float(ratio * np.sqrt(ma.var(ddof=1) / runs / max(ma.mean(), 1e-12) ** 2 + mb.var(ddof=1) / runs / max(mb.mean(), 1e-12) ** 2))
    va, vb = a.var(0, ddof=1).mean(), b.var(0, ddof=1).mean()
    row.update(status="pass" if frac >= PASS_FRACTION else "FAIL", width=w, height=h, spp=spp * runs, runs=runs,
               fraction_passing=frac, mean_ratio=ratio, mean_ratio_se=se, seconds_ours=t_ours, seconds_mitsuba=t_mi,
               efficiency=float((t_mi * vb) / max(t_ours * va, 1e-300)) if va > 0 else None)
    return row


def _local(message: str) -> str:
    """A message without the folders of the files it names (the machine's paths)."""
    import re
    return re.sub(r"(?<![\w.])/[^\s:()]*/", "", message).replace("|", "/")


def markdown(doc: dict) -> str:
    m = doc["machine"]
    rows = doc["rows"]
    n = len(rows)
    judged = [r for r in rows if r["status"] in ("pass", "FAIL")]
    lines = ["# Mitsuba scenes from the wild", "",
             f"Generated by `python -m validation mitsuba-wild` on {m['cpu']}, {m['date']} (Mitsuba {m['mitsuba']}, "
             f"variant {m['variant']}): {n} scenes, {sum(r['ours'] == 'loads' for r in rows)} load in the tracer, "
             f"{sum(r['status'] == 'pass' for r in judged)} of {len(judged)} rendered by both pass the z-test. "
             f"Each scene read unmodified by both; {doc['runs']} independent renders each at the same sample count "
             f"(a budget of {doc['budget']:,} samples a renderer); z-test: Welch's t of the two means per "
             "pixel-channel, Sidak-corrected at 1 %, passing at 99.75 %; efficiency: Mitsuba's time x variance over "
             "ours. Sources and licences: each corpus folder's SOURCE.md.", "",
             "| scene | tracer | Mitsuba | pixel-channels passing | mean ratio (ours / Mitsuba) | efficiency | result |",
             "|---|---|---|---:|---:|---:|---|"]
    for r in rows:
        if r["status"] in ("pass", "FAIL") and "fraction_passing" in r:
            eff = f"{r['efficiency']:.2f}" if r.get("efficiency") is not None else "-"
            lines.append(f"| {r['scene']} | loads | loads | {r['fraction_passing'] * 100:.2f} % | "
                         f"{r['mean_ratio']:.4f} ± {r['mean_ratio_se']:.4f} | {eff} | "
                         f"{'pass' if r['status'] == 'pass' else '**FAIL**'} |")
        else:
            ours = "loads" if r["ours"] == "loads" else f"refuses: {r['reason']}"
            theirs = r["mitsuba"] if r["mitsuba"] != "refuses" else f"refuses: {_local(r['mitsuba_reason'])}"
            lines.append(f"| {r['scene']} | {ours} | {theirs} | | | | {r['status']}"
                         f"{'' if r.get('one_line', True) else ' (**the refusal is not one line naming the file**)'} |")
    return "\n".join(lines) + "\n"


def summary_table() -> str:
    """The README's block: the scenes both renderers render, and what became of the others."""
    with open(os.path.splitext(DOC)[0] + ".json") as f:
        doc = json.load(f)
    lines = ["| scene | pixel-channels passing | mean ratio (ours / Mitsuba) | result |", "|---|---:|---:|---|"]
    for r in doc["rows"]:
        if "fraction_passing" in r:
            black = " (empty: both black)" if "both images black" in r.get("note", "") else ""
            lines.append(f"| {r['scene']}{black} | {r['fraction_passing'] * 100:.2f} % | {r['mean_ratio']:.4f} ± "
                         f"{r['mean_ratio_se']:.4f} | {'pass' if r['status'] == 'pass' else '**FAIL**'} |")
    rows = doc["rows"]
    no_sensor = [r for r in rows if r["status"].startswith("no sensor")]
    both = [r for r in rows if r["status"] == "both refuse"]
    ours_only = [r for r in rows if r["status"] == "refused"]
    lines += ["", f"Of the others, {len(no_sensor)} have no sensor (material fixtures; Mitsuba cannot render them "
                  f"either), {len(both)} are refused by Mitsuba 3.9 as well (the page gives its reasons), "
                  f"and {len(ours_only)} by the tracer alone, in one line naming the plugin: "
                  + "; ".join(f"{r['scene']} ({r['reason']})" for r in ours_only) + "."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation mitsuba-wild")
    ap.add_argument("--budget", type=int, default=1 << 22, help="samples a renderer per scene (all runs)")
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--extra", action="append", default=[], help="another folder of scenes to include")
    ap.add_argument("--only", nargs="*", default=[], help="scene names (a substring each) to run")
    ap.add_argument("--docs", default=None, help="the page (default: docs/validation/mitsuba-wild.md for a full run)")
    a = ap.parse_args(argv)
    import mitsuba as mi
    from tracer.atomic import atomic_write_text
    from .mitsuba.convert import variant
    from .timing import cpu_name
    extra = tuple(a.extra)
    rows = []
    for name, path in corpus_scenes(extra):
        source = name.split(os.sep)[0]
        if a.only and not any(o in name for o in a.only):
            continue
        row = {"scene": name, "source": source, **run_scene(path, a.budget, a.runs)}
        rows.append(row)
        print(f"{row['status']:>8s}  {name}" + (f"  {row['fraction_passing'] * 100:.2f} %, mean ratio "
                                                f"{row['mean_ratio']:.4f} ± {row['mean_ratio_se']:.4f}, efficiency "
                                                f"{row['efficiency'] or 0:.2f}" if "fraction_passing" in row else
                                                f"  ours: {row.get('reason', row['ours'])}; Mitsuba: "
                                                f"{row.get('mitsuba_reason', row['mitsuba'])}"), flush=True)
    doc = {"budget": a.budget, "runs": a.runs, "rows": rows, "extra": [os.path.basename(os.path.normpath(e)) for e in extra],
           "machine": {"cpu": cpu_name(), "mitsuba": mi.__version__, "variant": variant(), "date": time.strftime("%Y-%m-%d")}}
    docs = a.docs or (None if a.only else DOC)
    if docs:
        atomic_write_text(os.path.splitext(docs)[0] + ".json", json.dumps(doc, indent=1))
        atomic_write_text(docs, markdown(doc))
        print("wrote", docs)
    failed = [r for r in rows if r["status"] == "FAIL" or not r.get("one_line", True)]
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
