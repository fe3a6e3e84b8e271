"""Every BSDF's directional albedo against Mitsuba 3's, over a grid of parameters and angles.

The albedo toward the viewer wo is A(wo) = the integral of f cos over the sphere, each renderer's own
f (ours through the core's bsdf_probe, Mitsuba's through mi.BSDF.eval), its luminance, at three
angles (0, 45 and 80 degrees from the normal).  For a BSDF without delta lobes both integrals are
estimated at the same directions (paired): n of them, nine tenths drawn by our sampling routine and one
tenth uniformly over the sphere (so that every direction where either f is nonzero can be drawn),
weighted by the mixture's density; the difference's standard error is then that of f_ours - f_Mitsuba
alone.  A BSDF with a delta lobe (a smooth conductor, dielectric or plastic) has no f to integrate
there: its albedo is the mean weight of its own samples, each renderer's (ours through the path
tracer's sampling routine, Mitsuba's through mi.BSDF.sample).  A row passes when the two agree within
four standard errors plus 1e-4.

Beside them, each renderer's mean sample weight: a sampler whose draws follow its pdf gives the
integral of its own f; one that does not (Mitsuba's Beckmann visible normals are drawn exactly but their
pdf carries Smith's rational fit of G1) is off by the difference.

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
    """The mean luminance of our sampling routine's weights, with its standard error."""
    from .chi2 import bsdf_probe
    _, w, _, _, _ = bsdf_probe(material, tuple(wo), n, seed=seed)
    y = np.nan_to_num(w) @ LUM
    return float(y.mean()), float(y.std(ddof=1) / math.sqrt(n))


def _surface(mi, wo, n: int):
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(np.full(n, wo[0]), np.full(n, wo[1]), np.full(n, wo[2]))
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.n = mi.Normal3f(0, 0, 1)
    return si


def _lanes(mi, c, n: int) -> np.ndarray:
    """A Color3f of n lanes as (n, 3) (drjit gives one lane, (3,) or (3, 1), when every lane agrees)."""
    c = np.nan_to_num(np.array(c, float)).reshape(3, -1).T
    return np.broadcast_to(c, (n, 3))


def mitsuba_albedo(mi, bsdf, wo, n: int, seed: int = 0) -> tuple[float, float]:
    """The mean luminance of Mitsuba's sample weights (a vectorised variant), with its standard error."""
    u = np.random.default_rng(seed).random((n, 3))
    _, w = bsdf.sample(mi.BSDFContext(), _surface(mi, wo, n), mi.Float(u[:, 0]), mi.Point2f(mi.Float(u[:, 1]), mi.Float(u[:, 2])))
    y = _lanes(mi, w, n) @ LUM
    return float(y.mean()), float(y.std(ddof=1) / math.sqrt(n))


def mitsuba_f_cos(mi, bsdf, wo, d: np.ndarray) -> np.ndarray:
    """Mitsuba's f cos for the viewer wo toward each row of d, (len(d), 3)."""
    n = len(d)
    f = bsdf.eval(mi.BSDFContext(), _surface(mi, wo, n), mi.Vector3f(mi.Float(d[:, 0]), mi.Float(d[:, 1]), mi.Float(d[:, 2])))
    return _lanes(mi, f, n)


def paired_albedos(mi, material, bsdf, wo, n: int, seed: int = 0) -> dict:
    """Both integrals of f cos at the same n directions (nine tenths from our sampling routine, one
    tenth uniform on the sphere, weighted by the mixture density): ours, Mitsuba's, their difference
    and its standard error."""
    from .chi2 import bsdf_probe
    n1 = (9 * n) // 10
    wi, _, _, _, _ = bsdf_probe(material, tuple(wo), n1, seed=seed)
    u = np.random.default_rng(seed + 1).normal(size=(n - n1, 3))
    d = np.concatenate([wi, u / np.linalg.norm(u, axis=1, keepdims=True)])
    _, _, _, f, pdf = bsdf_probe(material, tuple(wo), at=d)
    q = (n1 / n) * pdf + (1 - n1 / n) / (4 * math.pi)
    yo, ym = (f @ LUM) / q, (mitsuba_f_cos(mi, bsdf, wo, d) @ LUM) / q
    return {"ours": float(yo.mean()), "mitsuba": float(ym.mean()), "diff": float((yo - ym).mean()),
            "se": float((yo - ym).std(ddof=1) / math.sqrt(n))}


def has_delta_lobe(material, wo, n: int = 4096) -> bool:
    from .chi2 import bsdf_probe
    _, _, pdf, _, _ = bsdf_probe(material, tuple(wo), n, seed=7)
    return bool((pdf < 0).any())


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
            row = {"bsdf": name, "angle": deg, "ours_sampled": a, "ours_sampled_se": sa,
                   "mitsuba_sampled": m, "mitsuba_sampled_se": sm}
            if has_delta_lobe(ours, wo):
                row.update(by="samples", ours=a, mitsuba=m, diff=a - m, se=math.hypot(sa, sm))
            else:
                row.update(by="f cos", **paired_albedos(mi, ours, b, wo, n, seed=3))
            row["pass"] = abs(row["diff"]) <= 4 * row["se"] + 1e-4
            rows.append(row)
    return rows


def markdown(doc: dict) -> str:
    m = doc["machine"]
    rows = doc["rows"]
    lines = ["# Directional albedo of every BSDF: ours against Mitsuba 3", "",
             f"Generated by `python -m validation albedo` on {m['cpu']}, {m['date']} (Mitsuba {m['mitsuba']}, {m['variant']}): "
             "the albedo A(wo) = the integral of f cos, its luminance, at 0, 45 and 80 degrees from the normal. "
             f"By f cos: both renderers' f at the same {doc['samples']:,} directions (nine tenths drawn by our "
             "sampling routine, one tenth uniform), the difference's standard error that of the paired "
             "difference; by samples (BSDFs with a delta lobe): the mean weight of each renderer's own "
             f"{doc['samples']:,} samples. A row passes within four standard errors plus 1e-4. "
             "The last two columns are each renderer's mean sample weight: where it departs from the "
             "integral of its own f, its sampler does not draw by its pdf. "
             f"{sum(r['pass'] for r in rows)} of {len(rows)} rows pass.", "",
             "| BSDF | angle | by | ours | Mitsuba | ours - Mitsuba | standard error | result | "
             "ours, mean sample weight | Mitsuba, mean sample weight |",
             "|---|---:|---|---:|---:|---:|---:|---|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['bsdf']} | {r['angle']:g} | {r['by']} | {r['ours']:.5f} | {r['mitsuba']:.5f} | "
                     f"{r['diff']:+.6f} | {r['se']:.6f} | {'pass' if r['pass'] else '**FAIL**'} | "
                     f"{r['ours_sampled']:.5f} ± {r['ours_sampled_se']:.5f} | "
                     f"{r['mitsuba_sampled']:.5f} ± {r['mitsuba_sampled_se']:.5f} |")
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
