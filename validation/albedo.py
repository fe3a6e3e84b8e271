"""Every BSDF's directional albedo against Mitsuba 3's, over a grid of parameters and angles.

The albedo toward the viewer wo, A(wo) = the integral of f cos over the sphere, is the mean weight of
a BSDF's own samples: ours through the core's bsdf_probe (the path tracer's sampling routine), Mitsuba's
through mi.BSDF.sample, n samples each at three angles (0, 45 and 80 degrees from the normal), its
luminance. A row passes when the two agree within four combined standard errors plus 1e-4.

    python -m validation albedo [--samples N]

writes docs/validation/albedo.md and its JSON (tests/test_docs_fresh.py checks the pair)."""
from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DOC = os.path.join(os.path.dirname(HERE), "docs", "validation", "albedo.md")
ANGLES = (0.0, 45.0, 80.0)
LUM = np.array([0.2126, 0.7152, 0.0722])


def _rgb(c):
    return {"type": "rgb", "value": list(c)}


def cases():
    """(name, ours, Mitsuba's dict) for every BSDF the importer maps, over their main parameters."""
    from tracer.scene import types as T
    out = [("diffuse", T.DiffuseMaterial(reflectance=(0.7, 0.5, 0.3)), {"type": "diffuse", "reflectance": _rgb((0.7, 0.5, 0.3))})]
    au = dict(eta=(0.143, 0.374, 1.442), k=(3.983, 2.385, 1.603))
    out.append(("conductor (gold)", T.ConductorMaterial(**au, two_sided=False),
                {"type": "conductor", "eta": _rgb(au["eta"]), "k": _rgb(au["k"])}))
    for dist in ("ggx", "beckmann"):
        for a in (0.05, 0.3, 0.8):
            out.append((f"roughconductor {dist} alpha {a}", T.RoughConductorMaterial(alpha=a, distribution=dist, **au, two_sided=False),
                        {"type": "roughconductor", "distribution": dist, "alpha": a, "eta": _rgb(au["eta"]), "k": _rgb(au["k"])}))
    for ior in (1.33, 1.5, 2.0):
        out.append((f"dielectric ior {ior}", T.DielectricMaterial(int_ior=ior), {"type": "dielectric", "int_ior": ior, "ext_ior": 1.0}))
        out.append((f"thindielectric ior {ior}", T.ThinDielectricMaterial(int_ior=ior),
                    {"type": "thindielectric", "int_ior": ior, "ext_ior": 1.0}))
    for dist in ("ggx", "beckmann"):
        for a in (0.1, 0.5):
            out.append((f"roughdielectric {dist} alpha {a}", T.RoughDielectricMaterial(alpha=a, distribution=dist, int_ior=1.5),
                        {"type": "roughdielectric", "distribution": dist, "alpha": a, "int_ior": 1.5, "ext_ior": 1.0}))
    for nl in (False, True):
        for rho in (0.2, 0.9):
            out.append((f"plastic rho {rho}{' nonlinear' if nl else ''}",
                        T.PlasticMaterial(diffuse_reflectance=(rho,) * 3, int_ior=1.5, nonlinear=nl),
                        {"type": "plastic", "diffuse_reflectance": _rgb((rho,) * 3), "int_ior": 1.5, "nonlinear": nl}))
    for dist in ("ggx", "beckmann"):
        for a in (0.05, 0.3):
            for nl in (False, True):
                out.append((f"roughplastic {dist} alpha {a}{' nonlinear' if nl else ''}",
                            T.RoughPlasticMaterial(alpha=a, distribution=dist, diffuse_reflectance=(0.8,) * 3,
                                                   int_ior=1.46, nonlinear=nl),
                            {"type": "roughplastic", "distribution": dist, "alpha": a, "int_ior": 1.46,
                             "diffuse_reflectance": _rgb((0.8,) * 3), "nonlinear": nl}))
    out.append(("principled (metallic 0.4, clearcoat, sheen)",
                T.PrincipledMaterial(base_color=(0.8, 0.3, 0.2), roughness=0.3, metallic=0.4, clearcoat=0.7, sheen=0.6),
                {"type": "principled", "base_color": _rgb((0.8, 0.3, 0.2)), "roughness": 0.3, "metallic": 0.4,
                 "clearcoat": 0.7, "sheen": 0.6}))
    out.append(("principled (spec_trans 0.6)", T.PrincipledMaterial(base_color=(0.9, 0.7, 0.5), roughness=0.25, spec_trans=0.6),
                {"type": "principled", "base_color": _rgb((0.9, 0.7, 0.5)), "roughness": 0.25, "spec_trans": 0.6}))
    out.append(("principledthin (diff_trans 0.8)",
                T.PrincipledThinMaterial(base_color=(0.7, 0.2, 0.3), roughness=0.35, spec_trans=0.4, diff_trans=0.8),
                {"type": "principledthin", "base_color": _rgb((0.7, 0.2, 0.3)), "roughness": 0.35, "spec_trans": 0.4,
                 "diff_trans": 0.8}))
    return out


def ours_albedo(material, wo, n: int, seed: int = 0) -> tuple[float, float]:
    from .chi2 import bsdf_probe
    _, w, _, _, _ = bsdf_probe(material, tuple(wo), n, seed=seed)
    y = np.nan_to_num(w) @ LUM
    return float(y.mean()), float(y.std(ddof=1) / math.sqrt(n))


def mitsuba_albedo(mi, bsdf, wo, n: int, seed: int = 0) -> tuple[float, float]:
    """The mean luminance of Mitsuba's sample weights, n samples at once (a vectorised variant) or one
    by one (scalar)."""
    rng = np.random.default_rng(seed)
    u = rng.random((n, 3))
    ctx = mi.BSDFContext()
    if mi.variant().startswith("scalar"):
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(*wo)
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        si.n = mi.Normal3f(0, 0, 1)
        y = np.array([float(np.array(bsdf.sample(ctx, si, float(a), mi.Point2f(float(b), float(c)))[1]) @ LUM)
                      for a, b, c in u])
    else:
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(np.full(n, wo[0]), np.full(n, wo[1]), np.full(n, wo[2]))
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        si.n = mi.Normal3f(0, 0, 1)
        _, w = bsdf.sample(ctx, si, mi.Float(u[:, 0]), mi.Point2f(mi.Float(u[:, 1]), mi.Float(u[:, 2])))
        w = np.nan_to_num(np.array(w, float))      # a Color3f of n lanes: (3, n); one (3,) when every lane agrees
        y = np.broadcast_to(w.T @ LUM if w.ndim == 2 else w @ LUM, (n,))
    return float(y.mean()), float(y.std(ddof=1) / math.sqrt(n))


def run(n: int) -> list[dict]:
    import mitsuba as mi
    from .mitsuba.convert import variant
    variant()
    rows = []
    for name, ours, theirs in cases():
        b = mi.load_dict(theirs)
        for deg in ANGLES:
            th = math.radians(deg)
            wo = (math.sin(th), 0.0, math.cos(th))
            a, sa = ours_albedo(ours, wo, n, seed=1)
            m, sm = mitsuba_albedo(mi, b, wo, n, seed=2)
            se = math.hypot(sa, sm)
            rows.append({"bsdf": name, "angle": deg, "ours": a, "ours_se": sa, "mitsuba": m, "mitsuba_se": sm,
                         "diff": a - m, "pass": abs(a - m) <= 4 * se + 1e-4})
    return rows


def markdown(doc: dict) -> str:
    m = doc["machine"]
    rows = doc["rows"]
    lines = ["# Directional albedo of every BSDF: ours against Mitsuba 3", "",
             f"Generated by `python -m validation albedo` on {m['cpu']}, {m['date']} (Mitsuba {m['mitsuba']}, {m['variant']}): "
             f"the albedo A(wo) = the integral of f cos, as the mean luminance of {doc['samples']:,} of each BSDF's own "
             "samples (ours through the path tracer's sampling routine, Mitsuba's through mi.BSDF.sample), at "
             "0, 45 and 80 degrees from the normal; a row passes within four combined standard errors plus 1e-4. "
             f"{sum(r['pass'] for r in rows)} of {len(rows)} rows pass.", "",
             "| BSDF | angle | ours | Mitsuba | ours - Mitsuba | standard error | result |", "|---|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        se = math.hypot(r["ours_se"], r["mitsuba_se"])
        lines.append(f"| {r['bsdf']} | {r['angle']:g} | {r['ours']:.5f} | {r['mitsuba']:.5f} | {r['diff']:+.5f} | "
                     f"{se:.5f} | {'pass' if r['pass'] else '**FAIL**'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation albedo")
    ap.add_argument("--samples", type=int, default=1 << 20)
    ap.add_argument("--docs", default=DOC)
    a = ap.parse_args(argv)
    import mitsuba as mi
    from tracer.atomic import atomic_write_text
    from .mitsuba.convert import variant
    from .timing import cpu_name
    rows = run(a.samples)
    for r in rows:
        print(f"{'pass' if r['pass'] else 'FAIL':4s} {r['bsdf']:45s} {r['angle']:4g}  ours {r['ours']:.5f}  "
              f"Mitsuba {r['mitsuba']:.5f}  diff {r['diff']:+.5f}", flush=True)
    doc = {"samples": a.samples, "rows": rows,
           "machine": {"cpu": cpu_name(), "mitsuba": mi.__version__, "variant": variant(), "date": time.strftime("%Y-%m-%d")}}
    atomic_write_text(os.path.splitext(a.docs)[0] + ".json", json.dumps(doc, indent=1))
    atomic_write_text(a.docs, markdown(doc))
    print("wrote", a.docs)
    return 0 if all(r["pass"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
