"""Mitsuba's own render tests (shared/mitsuba-tests): load the XML with our importer, render
with our path tracer, and z-test against the stored reference mean and variance the way
Mitsuba's test_renders.py does: spp = 2e6 // pixels, z = |mean - ref| sqrt(spp / max(var, 1e-4)),
Sidak correction at 0.01 over the pixels, pass when 99.75 % of pixel-channels pass, in XYZ
as Mitsuba does: our image, the reference and its variance image are all taken through the
linear sRGB -> XYZ matrix (Mitsuba's srgb_to_xyz) first.  That matters: the stored variance
images were written by Mitsuba 2 through XYZ -> RGB, so a third of their R values are
negative, and only their XYZ form is a variance.

    python -m validation mitsuba-suite [SCENE ...]

A first slice: the scenes whose plugins the importer supports; the others are listed as
unsupported with the reason, not skipped silently.
"""
from __future__ import annotations

import glob
import os

import numpy as np

import tracer
from tracer.scene import SceneError
from tracer.scene.mitsuba_xml import load_mitsuba

HERE = os.path.dirname(os.path.abspath(__file__))
SUITE = [os.path.join(HERE, "..", "..", "shared", "mitsuba-tests", "tests", "scenes"),
         os.path.join(HERE, "..", "shared", "mitsuba-tests", "tests", "scenes")]


def suite_dir() -> str | None:
    env = os.environ.get("TRACER_MITSUBA_TESTS")
    for d in ([env] if env else []) + SUITE:
        if d and os.path.isdir(d):
            return os.path.abspath(d)
    return None


def reference_for(xml: str) -> tuple[str, str] | None:
    base = os.path.splitext(os.path.basename(xml))[0]
    base = base.rsplit("_", 1)[0] if base.split("_")[-1] in ("path", "direct", "ptracer", "volpath") else base
    ref = os.path.join(os.path.dirname(xml), "refs", f"{base}_ref_rgb.exr")
    var = os.path.join(os.path.dirname(xml), "refs", f"{base}_ref_rgb_var.exr")
    return (ref, var) if os.path.exists(ref) and os.path.exists(var) else None


# Mitsuba's srgb_to_xyz (linear Rec.709 primaries, D65 white)
SRGB_TO_XYZ = np.array([[0.412453, 0.357580, 0.180423],
                        [0.212671, 0.715160, 0.072169],
                        [0.019334, 0.119193, 0.950227]])


def to_xyz(rgb: np.ndarray) -> np.ndarray:
    return rgb.astype(np.float64) @ SRGB_TO_XYZ.T


PASS_FRACTION = 0.9975      # Mitsuba's rule: the share of pixel-channels that must pass


def load_case(xml: str, budget: int = 2_000_000) -> dict:
    """A suite scene ready to judge: {scene, ref, var, spp} (the reference mean and variance,
    and Mitsuba's sample count for the budget), or {status, reason} when it cannot be."""
    refs = reference_for(xml)
    if refs is None:
        return {"status": "no reference"}
    try:
        scene = load_mitsuba(xml)
    except SceneError as e:
        from tracer.scene.mitsuba_xml import missing
        return {"status": "unsupported", "reason": str(e), "missing": missing(xml)}
    ref = tracer.read_image(refs[0], "linear").astype(np.float64)
    var = tracer.read_image(refs[1], "linear").astype(np.float64)
    h, w = ref.shape[:2]
    return {"scene": scene, "ref": ref, "var": var, "spp": max(1, budget // (w * h))}


def run_scene(xml: str, budget: int = 2_000_000, case: dict | None = None) -> dict:
    """Our render of a suite scene judged by Mitsuba's rule (case: load_case's, to share it)."""
    case = case or load_case(xml, budget)
    if "scene" not in case:
        return {"scene": xml, **case}
    ref, var, spp = case["ref"], case["var"], case["spp"]
    h, w = ref.shape[:2]
    r = tracer.render(case["scene"], width=w, height=h, spp=spp, seed=0)
    frac = z_test(r.image, ref, var, spp)
    return {"scene": xml, "status": "pass" if frac >= PASS_FRACTION else "FAIL", "fraction_passing": frac, "spp": spp,
            "mean_ratio": float(r.image.mean() / max(ref.mean(), 1e-12)), "seconds": r.seconds,
            "image": r.image, "ref": ref, "var": var}


def round_trip(xml: str, budget: int = 2_000_000, original: bool = True, case: dict | None = None) -> dict:
    """The round trip: the XML read by our importer, written back by our converter
    (validation/mitsuba/convert.py) and rendered by Mitsuba, judged by the same rule against
    the same reference.  A convention the importer and the converter share wrongly (a uv
    flip, a fov axis, a light unit) fails here even where our own render could hide it.
    original: also render the XML itself in Mitsuba (the control: Mitsuba's own pass
    fraction on this reference), and the relMSE between the two Mitsuba images."""
    import mitsuba as mi
    from .mitsuba.convert import NotConvertible, to_mitsuba, variant
    case = case or load_case(xml, budget)
    if "scene" not in case:
        return dict(case)
    ref, var, spp = case["ref"], case["var"], case["spp"]
    h, w = ref.shape[:2]
    v = variant()
    try:
        d = to_mitsuba(case["scene"], spp=spp, width=w, height=h)
    except NotConvertible as e:
        return {"status": "not convertible", "reason": str(e), "variant": v}
    img = np.array(mi.render(mi.load_dict(d), seed=0, spp=spp), np.float64)[..., :3]
    frac = z_test(img, ref, var, spp)
    out = {"status": "pass" if frac >= PASS_FRACTION else "FAIL", "fraction_passing": frac, "variant": v, "spp": spp,
           "image": img, "ref": ref, "var": var}
    if original:
        img0 = np.array(mi.render(mi.load_file(xml), seed=0, spp=spp), np.float64)[..., :3]
        out.update(original_fraction=z_test(img0, ref, var, spp), relmse_to_original=relmse(img, img0))
    return out


def z_test(image: np.ndarray, ref: np.ndarray, var: np.ndarray, spp: int) -> float:
    """Mitsuba's rule: the fraction of XYZ pixel-channels whose two-sided p-value exceeds the
    Sidak-corrected alpha (the scene passes at >= PASS_FRACTION)."""
    from scipy import stats
    h, w = ref.shape[:2]
    z = np.abs(to_xyz(image) - to_xyz(ref)) * np.sqrt(spp / np.maximum(to_xyz(var), 1e-4))
    alpha = 1 - (1 - 0.01) ** (1 / (w * h))
    return float(np.mean(2 * stats.norm.sf(z) > alpha))


QUICK = ["floating_sphere/test_directional_direct.xml", "orthographic_sensor/test_orthographic_path.xml",
         "infinite_mirrors/scene_path.xml"]


def relmse(image: np.ndarray, ref: np.ndarray, eps: float = 0.01) -> float:
    return float(np.mean((image - ref) ** 2 / (ref ** 2 + eps)))


def main(argv=None) -> int:
    """python -m validation mitsuba-suite [--quick] [--out DIR] [--docs FILE] [SCENE.xml ...]"""
    import argparse
    import json
    ap = argparse.ArgumentParser(prog="python -m validation mitsuba-suite")
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    ap.add_argument("--out", default=os.path.join("out", "mitsuba-suite"))
    ap.add_argument("--no-round-trip", action="store_true",
                    help="skip the round trip (XML -> our scene -> our converter -> Mitsuba)")
    ap.add_argument("--docs", default=None, help="the Markdown table (default: docs/validation/mitsuba-suite.md "
                                                 "for a full run, none otherwise)")
    args = ap.parse_args(argv)
    d = suite_dir()
    if d is None:
        print("shared/mitsuba-tests not found (set TRACER_MITSUBA_TESTS)")
        return 2
    scenes = args.scenes or ([os.path.join(d, q) for q in QUICK] if args.quick
                             else sorted(glob.glob(os.path.join(d, "*", "*.xml"))))
    failed = 0
    rows = []
    for xml in scenes:
        case = load_case(xml)            # read once, judged by both renders
        res = run_scene(xml, case=case)
        name = os.path.relpath(xml, d)
        row = {"scene": name, "status": res["status"]}
        if res["status"] in ("pass", "FAIL"):
            failed += res["status"] == "FAIL"
            row.update(fraction_passing=res["fraction_passing"], mean_ratio=res["mean_ratio"], spp=res["spp"],
                       seconds=res["seconds"], relmse=relmse(res["image"], res["ref"]))
            print(f"{res['status']:5s} {name}: {res['fraction_passing'] * 100:.2f} % pass, mean ratio {res['mean_ratio']:.4f}, "
                  f"{res['spp']} spp, {res['seconds']:.2f} s", flush=True)
        else:
            row["reason"] = res.get("reason", "")
            row["missing"] = res.get("missing", [])
            print(f"{'-':5s} {name}: {res['status']}" + (f" ({res['reason']})" if "reason" in res else ""), flush=True)
        if not args.no_round_trip and res["status"] in ("pass", "FAIL"):
            rt = round_trip(xml, case=case)
            row["round_trip"] = {k: v for k, v in rt.items() if k not in ("image", "ref", "var")}
            failed += rt["status"] not in ("pass",)
            if "fraction_passing" in rt:
                print(f"      round trip in Mitsuba ({rt['variant']}): {rt['status']}, {rt['fraction_passing'] * 100:.2f} % "
                      f"pass (the XML itself: {rt['original_fraction'] * 100:.2f} %), relMSE to the XML's render "
                      f"{rt['relmse_to_original']:.2e}", flush=True)
            else:
                print(f"      round trip: {rt['status']} ({rt.get('reason', '')})", flush=True)
        rows.append(row)
    from tracer.atomic import atomic_write_text
    os.makedirs(args.out, exist_ok=True)
    atomic_write_text(os.path.join(args.out, "summary.json"), json.dumps(rows, indent=2))
    docs = args.docs or (None if (args.quick or args.scenes) else os.path.join("docs", "validation", "mitsuba-suite.md"))
    if docs:  # the page, and the rows it was made from beside it (tests/test_docs_fresh.py checks the pair)
        atomic_write_text(os.path.splitext(docs)[0] + ".json", json.dumps(rows, indent=2))
        atomic_write_text(docs, markdown(rows))
        print("wrote", docs)
    n_pass = sum(r["status"] == "pass" for r in rows)
    n_rt = sum(r.get("round_trip", {}).get("status") == "pass" for r in rows)
    print(f"{n_pass} of {len(rows)} scenes pass; {sum(r['status'] == 'FAIL' for r in rows)} fail; "
          f"{sum(r['status'] not in ('pass', 'FAIL') for r in rows)} not supported yet"
          + ("" if args.no_round_trip else f"; the round trip passes on {n_rt} of {n_pass + sum(r['status'] == 'FAIL' for r in rows)}"))
    return 1 if failed else 0


def markdown(rows: list[dict]) -> str:
    import re
    n_pass = sum(r["status"] == "pass" for r in rows)
    trips = [r["round_trip"] for r in rows if "round_trip" in r]
    n_rt = sum(t["status"] == "pass" for t in trips)
    variants = sorted({t["variant"] for t in trips if "variant" in t})
    lines = ["# Mitsuba's own render tests", "",
             "Generated by `python -m validation mitsuba-suite` (method in `validation/mitsuba_suite.py`): every scene "
             "of `shared/mitsuba-tests` (Mitsuba's test scenes with their reference mean and variance images) loaded by "
             "our Mitsuba importer, rendered by our path tracer at Mitsuba's budget (2e6 samples per image, seed 0) and "
             "judged by Mitsuba's rule (per-pixel z-test in XYZ against the reference's variance, Sidak-corrected at "
             "0.01, pass when 99.75 % of pixel-channels pass). relMSE has epsilon 0.01. A scene that uses something "
             "we do not support is listed with what is missing, not counted as a pass.", "",
             "The round trip: the same XML read by our importer, written back by our Mitsuba converter "
             "(`validation/mitsuba/convert.py`) and rendered by Mitsuba"
             + (f" ({', '.join(variants)})" if variants else "") + " at the same budget, judged by the same rule "
             "against the same reference; beside it, Mitsuba on the original XML (the control) and the relMSE "
             "between the two Mitsuba images.", "",
             f"**{n_pass} of {len(rows)} scenes pass" + (f"; the round trip passes on {n_rt} of {len(trips)}.**" if trips
                                                         else ".**"), "",
             "| scene | result | pixel-channels passing | mean ratio | relMSE | spp | our time (s) | round trip | "
             "round trip passing | the XML in Mitsuba | round trip vs XML relMSE | missing |",
             "|---|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---|"]
    for r in rows:
        t = r.get("round_trip", {})
        if "fraction_passing" in t:
            trip = (f"{'pass' if t['status'] == 'pass' else '**FAIL**'} | {t['fraction_passing'] * 100:.2f} % | "
                    f"{t['original_fraction'] * 100:.2f} % | {t['relmse_to_original']:.2e}")
        elif t:
            trip = f"{t['status']} | | | "
        else:
            trip = " | | | "
        if r["status"] in ("pass", "FAIL"):
            why = t.get("reason", "").replace("|", "/")
            lines.append(f"| {r['scene']} | {'pass' if r['status'] == 'pass' else '**FAIL**'} | "
                         f"{r['fraction_passing'] * 100:.2f} % | {r['mean_ratio']:.4f} | {r['relmse']:.2e} | {r['spp']} | "
                         f"{r['seconds']:.2f} | {trip} | {why} |")
        else:
            why = ("; ".join(r["missing"]) if r.get("missing") else
                   re.sub(r"^.*?\.xml: ", "", r.get("reason", ""))).replace("|", "/")
            lines.append(f"| {r['scene']} | not supported | | | | | | {trip} | {why} |")
    return "\n".join(lines) + "\n"
