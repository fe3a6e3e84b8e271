"""The rough and coated materials (rough dielectric, plastic, rough plastic, Beckmann
microfacets, principled): each material's f cos equals Mitsuba 3's own BSDF evaluation, and each
sampling routine passes the chi-square test against its own pdf."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tracer.scene import types as T
from validation.chi2 import bsdf_probe, chi2_directions


probe = bsdf_probe


def rgb(c):
    return {"type": "rgb", "value": list(c)}


# (ours, Mitsuba's dict, relative tolerance of f cos against Mitsuba's maximum)
CASES = {
    "roughconductor beckmann": (
        T.RoughConductorMaterial(alpha=0.3, distribution="beckmann", eta=(0.2, 0.9, 1.1), k=(3.9, 2.4, 2.1), two_sided=False),
        {"type": "roughconductor", "distribution": "beckmann", "alpha": 0.3, "eta": rgb((0.2, 0.9, 1.1)),
         "k": rgb((3.9, 2.4, 2.1))}, 1e-5),
    "roughconductor ggx anisotropic": (
        T.RoughConductorMaterial(alpha=0.25, alpha_v=0.05, eta=(1.66, 0.88, 0.52), k=(9.22, 6.27, 4.84), two_sided=False),
        {"type": "roughconductor", "distribution": "ggx", "alpha_u": 0.25, "alpha_v": 0.05, "eta": rgb((1.66, 0.88, 0.52)),
         "k": rgb((9.22, 6.27, 4.84))}, 1e-5),
    "roughdielectric beckmann anisotropic": (
        T.RoughDielectricMaterial(alpha=0.1, alpha_v=0.4, distribution="beckmann", int_ior=1.5, ext_ior=1.0),
        {"type": "roughdielectric", "distribution": "beckmann", "alpha_u": 0.1, "alpha_v": 0.4, "int_ior": 1.5,
         "ext_ior": 1.0}, 1e-5),
    "roughdielectric ggx": (
        T.RoughDielectricMaterial(alpha=0.2, int_ior=1.5, ext_ior=1.0),
        {"type": "roughdielectric", "distribution": "ggx", "alpha": 0.2, "int_ior": 1.5, "ext_ior": 1.0}, 1e-5),
    "roughdielectric beckmann": (
        T.RoughDielectricMaterial(alpha=0.3, distribution="beckmann", int_ior=1.5046, ext_ior=1.000277,
                                  specular_transmittance=(0.9, 0.8, 0.7)),
        {"type": "roughdielectric", "distribution": "beckmann", "alpha": 0.3, "int_ior": 1.5046, "ext_ior": 1.000277,
         "specular_transmittance": rgb((0.9, 0.8, 0.7))}, 1e-5),
    "plastic": (
        T.PlasticMaterial(diffuse_reflectance=(0.1, 0.27, 0.36), int_ior=1.9),
        {"type": "plastic", "diffuse_reflectance": rgb((0.1, 0.27, 0.36)), "int_ior": 1.9}, 1e-5),
    "plastic nonlinear": (
        T.PlasticMaterial(diffuse_reflectance=(0.6, 0.3, 0.2), nonlinear=True),
        {"type": "plastic", "diffuse_reflectance": rgb((0.6, 0.3, 0.2)), "nonlinear": True}, 1e-5),
    # the coat's transmittance and internal reflectance are integrals: ours is Mitsuba's rule (the
    # same Gauss-Legendre nodes on the same visible-normal map, microfacet.c), so they agree to
    # Mitsuba's float32, Beckmann's too (its map inverts an erf by Newton steps)
    "roughplastic beckmann": (
        T.RoughPlasticMaterial(alpha=0.1, distribution="beckmann", diffuse_reflectance=(0.5, 0.5, 0.5)),
        {"type": "roughplastic", "distribution": "beckmann", "alpha": 0.1, "diffuse_reflectance": rgb((0.5, 0.5, 0.5))},
        1e-5),
    "roughplastic ggx nonlinear": (
        T.RoughPlasticMaterial(alpha=0.3, diffuse_reflectance=(0.2, 0.6, 0.3), nonlinear=True),
        {"type": "roughplastic", "distribution": "ggx", "alpha": 0.3, "diffuse_reflectance": rgb((0.2, 0.6, 0.3)),
         "nonlinear": True}, 1e-5),
    # principled: every lobe, the tints and flatness; anisotropy; transmission from both sides
    "principled metallic clearcoat sheen": (
        T.PrincipledMaterial(base_color=(0.8, 0.3, 0.2), roughness=0.3, metallic=0.4, clearcoat=0.7,
                             clearcoat_gloss=0.3, sheen=0.6, sheen_tint=0.5, spec_tint=0.4, specular=0.6, flatness=0.3),
        {"type": "principled", "base_color": rgb((0.8, 0.3, 0.2)), "roughness": 0.3, "metallic": 0.4, "clearcoat": 0.7,
         "clearcoat_gloss": 0.3, "sheen": 0.6, "sheen_tint": 0.5, "spec_tint": 0.4, "specular": 0.6, "flatness": 0.3},
        1e-5),
    "principled anisotropic": (
        T.PrincipledMaterial(base_color=(0.2, 0.5, 0.8), roughness=0.4, anisotropic=0.7, sheen=0.3),
        {"type": "principled", "base_color": rgb((0.2, 0.5, 0.8)), "roughness": 0.4, "anisotropic": 0.7,
         "sheen": 0.3}, 1e-5),
    "principled transmissive": (
        T.PrincipledMaterial(base_color=(0.9, 0.7, 0.5), roughness=0.25, spec_trans=0.6, eta=1.4, metallic=0.1,
                             clearcoat=0.5),
        {"type": "principled", "base_color": rgb((0.9, 0.7, 0.5)), "roughness": 0.25, "spec_trans": 0.6, "eta": 1.4,
         "metallic": 0.1, "clearcoat": 0.5}, 1e-5),
    "principledthin transmissive": (
        T.PrincipledThinMaterial(base_color=(0.7, 0.2, 0.3), roughness=0.35, anisotropic=0.3, spec_trans=0.4,
                                 diff_trans=0.8, eta=1.33, sheen=0.5, sheen_tint=0.3, spec_tint=0.4, flatness=0.2),
        {"type": "principledthin", "base_color": rgb((0.7, 0.2, 0.3)), "roughness": 0.35, "anisotropic": 0.3,
         "spec_trans": 0.4, "diff_trans": 0.8, "eta": 1.33, "sheen": 0.5, "sheen_tint": 0.3, "spec_tint": 0.4,
         "flatness": 0.2}, 1e-5),
    "principledthin translucent": (
        T.PrincipledThinMaterial(base_color=(0.3, 0.6, 0.2), roughness=0.6, diff_trans=1.4),
        {"type": "principledthin", "base_color": rgb((0.3, 0.6, 0.2)), "roughness": 0.6, "diff_trans": 1.4}, 1e-5),
}
WO = [(0.0, 0.0, 1.0), (math.sin(1.0), 0.0, math.cos(1.0)), (math.sin(2.2), 0.1, math.cos(2.2)),
      (math.sin(1.45), 0.0, math.cos(1.45))]


def _mitsuba_f_cos(mi, bsdf, wo, at):
    """Mitsuba's f cos of `bsdf` for the viewer wo (local frame, z the normal) toward each row of at."""
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(*wo)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.n = mi.Normal3f(0, 0, 1)
    ctx = mi.BSDFContext()
    return np.array([np.array(bsdf.eval(ctx, si, mi.Vector3f(*a))) for a in at])


@pytest.mark.parametrize("name", list(CASES))
def test_eval_equals_mitsubas(name):
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    ours, theirs, tol = CASES[name]
    b = mi.load_dict(theirs)
    at = np.random.default_rng(1).normal(size=(300, 3))
    at /= np.linalg.norm(at, axis=1, keepdims=True)
    for wo in WO:
        wo = np.array(wo) / np.linalg.norm(wo)
        _, _, _, f, _ = probe(ours, wo, at=at)
        g = _mitsuba_f_cos(mi, b, wo, at)
        scale = max(np.abs(g).max(), 1e-12)
        assert np.abs(f - g).max() <= tol * scale, (name, wo, np.abs(f - g).max() / scale)


@pytest.mark.parametrize("distribution", ["ggx", "beckmann"])
@pytest.mark.parametrize("alpha", [0.01, 0.05, 0.3, 1.0])
@pytest.mark.parametrize("ior", [1.2, 2.0])
@pytest.mark.parametrize("nonlinear", [False, True])
def test_roughplastic_equals_mitsubas_over_its_parameters(distribution, alpha, ior, nonlinear):
    # the #21 grid: GGX and Beckmann, alpha 0.01-1, int_ior 1.2-2.0, diffuse_reflectance 0 to 1,
    # nonlinear on and off; f cos (coat and base) against Mitsuba's own BSDF, within its float32
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    rho = (1.0, 0.0, 0.5)
    ours = T.RoughPlasticMaterial(alpha=alpha, distribution=distribution, int_ior=ior, diffuse_reflectance=rho,
                                  nonlinear=nonlinear)
    b = mi.load_dict({"type": "roughplastic", "distribution": distribution, "alpha": alpha, "int_ior": ior,
                      "diffuse_reflectance": rgb(rho), "nonlinear": nonlinear})
    at = np.random.default_rng(2).normal(size=(200, 3))
    at[:, 2] = np.abs(at[:, 2])
    at /= np.linalg.norm(at, axis=1, keepdims=True)
    for wo in (WO[0], WO[1], WO[3]):
        wo = np.array(wo) / np.linalg.norm(wo)
        _, _, _, f, _ = probe(ours, wo, at=at)
        g = _mitsuba_f_cos(mi, b, wo, at)
        assert np.abs(f - g).max() <= 1e-5 * np.abs(g).max(), (wo, np.abs(f - g).max() / np.abs(g).max())


SAMPLED = [(name, wo) for name in CASES
           for wo in (WO[1], WO[3]) + ((WO[2],) if any(k in name for k in ("dielectric", "transmissive", "translucent"))
                                       else ())]


@pytest.mark.parametrize("name, wo", SAMPLED)
def test_sampling_matches_its_pdf(name, wo):
    """(wo[2] lies below the surface: only the dielectric interfaces have lobes there.)"""
    ours = CASES[name][0]
    n = 500_000
    wi, w, pdf, _, _ = probe(ours, wo, n, seed=4)
    smooth = pdf > 0
    p, _ = chi2_directions(wi[smooth], lambda dirs: probe(ours, wo, at=dirs)[4], n)
    assert p > 0.01 / len(SAMPLED), (name, p)
    # weight = f cos / pdf on the smooth samples
    _, _, _, f, pat = probe(ours, wo, at=wi[smooth][:2000])
    assert np.allclose(pat, pdf[smooth][:2000], rtol=1e-6)
    assert np.allclose(w[smooth][:2000], f / pat[:, None], rtol=1e-6, atol=1e-12)


def test_plastic_mirror_lobe():
    """The smooth coat's mirror lobe: the mirrored direction, weight specular F / P(mirror),
    chosen with Mitsuba's probability F w / (F w + (1 - F)(1 - w))."""
    m = T.PlasticMaterial(diffuse_reflectance=(0.5, 0.5, 0.5), int_ior=1.5, ext_ior=1.0)
    wo = (math.sin(0.8), 0.0, math.cos(0.8))
    wi, w, pdf, _, _ = probe(m, wo, 200_000, seed=5)
    delta = pdf < 0
    assert np.allclose(wi[delta], (-wo[0], -wo[1], wo[2]))
    from tracer import _core as C
    F = C.fresnel(math.cos(0.8), 1.0, 1.5, True)
    sw = 1.0 / (0.5 + 1.0)
    p = F * sw / (F * sw + (1 - F) * (1 - sw))
    assert abs(delta.mean() - p) < 4 * math.sqrt(p * (1 - p) / len(pdf))
    assert np.allclose(w[delta], F / p)


def test_mask_passes_paths_through_as_mitsuba_does():
    """Mitsuba 3.9 renders (measured): a camera ray through a fully transparent mask sees the
    environment at full weight (the null lobe is a delta for MIS), half of it at opacity 0.5,
    and the pass-through is a path vertex: at max_depth 2 a floor seen through the mask gets
    no direct light (its shadow rays are blocked by the mask too)."""
    import tracer
    quad = T.TriangleMesh(positions=np.array([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], np.float32),
                          faces=np.array([(0, 1, 2), (0, 2, 3)], np.uint32))
    black = T.DiffuseMaterial(reflectance=(0.0, 0.0, 0.0))

    def scene(opacity, floor):
        objs = [T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.MaskMaterial(opacity=opacity, material=black),
                         transform=(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1.0, 0, 0, 0, 1))]
        if floor:
            objs.append(T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0.5,) * 3),
                                 transform=(5, 0, 0, 0, 0, 5, 0, 0, 0, 0, 5, 0, 0, 0, 0, 1)))
        s = T.Scene(objects=objs, background=T.ConstantBackground(color=(1.0, 1.0, 1.0)),
                    camera=T.PerspectiveCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), fov=10))
        s.render.integrator, s.render.sampler = "path", "independent"
        return s
    for opacity, want in ((0.0, 1.0), (0.5, 0.5)):
        r = tracer.render(scene(opacity, False), width=2, height=2, spp=4000, max_depth=2)
        assert abs(r.image.mean() - want) < 0.02, (opacity, r.image.mean())
    assert tracer.render(scene(0.0, True), width=2, height=2, spp=64, max_depth=2).image.max() == 0.0
    lit = tracer.render(scene(0.0, True), width=2, height=2, spp=4000, max_depth=4).image.mean()
    assert abs(lit - 0.5) < 0.03, lit


def test_blend_of_two_diffuse_materials_is_the_diffuse_of_the_blended_albedo():
    """blend((1 - w) A + w B) of two Lambertian materials has the expectation of one
    Lambertian with the blended albedo; a textured weight (a mesh attribute) blends per face.
    (Against Mitsuba's blendbsdf: validation/run.py's coated scene and the mesh_attributes test.)"""
    import tracer
    a, b, w = (0.8, 0.2, 0.1), (0.1, 0.3, 0.9), 0.3
    mixed = tuple((1 - w) * x + w * y for x, y in zip(a, b))

    def scene(material):
        s = T.Scene(objects=[T.Object(shape=T.Sphere(radius=1.0), material=material)],
                    background=T.ConstantBackground(color=(1.0, 1.0, 1.0)),
                    camera=T.PerspectiveCamera(position=(0, -4, 0), look_at=(0, 0, 0), up=(0, 0, 1), fov=35))
        s.render.integrator, s.render.sampler, s.render.max_depth = "path", "independent", 3
        return s
    r1 = tracer.render(scene(T.BlendMaterial(weight=w, a=T.DiffuseMaterial(reflectance=a),
                                             b=T.DiffuseMaterial(reflectance=b))), width=10, height=10, spp=512, seed=1)
    r2 = tracer.render(scene(T.DiffuseMaterial(reflectance=mixed)), width=10, height=10, spp=512, seed=2)
    z = (r1.image - r2.image) / np.sqrt(r1.variance_of_mean + r2.variance_of_mean + 1e-12)
    assert np.mean(np.abs(z) < 4) > 0.99 and abs(r1.image.mean() / r2.image.mean() - 1) < 0.01


@pytest.mark.parametrize("theta", [0.0, 0.7, 1.3, 1.55])
@pytest.mark.parametrize("side", [1, -1])
def test_thin_dielectric_samples_as_mitsubas(theta, side):
    """A thin sheet (Mitsuba's thindielectric, from a published scene that the importer refused):
    Mitsuba's own sample() gives the reflection's probability R (its delta pdf), its direction and
    weight, and the straight transmission; ours reflects with that probability (4 sigma over 100k
    samples), mirrors or passes straight through, from either side, weighted by the colours alone."""
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    m = T.ThinDielectricMaterial(int_ior=1.33, ext_ior=1.6789, specular_reflectance=(0.2, 0.25, 0.7),
                                 specular_transmittance=(0.24, 0.1, 0.5))
    b = mi.load_dict({"type": "thindielectric", "int_ior": 1.33, "ext_ior": 1.6789,
                      "specular_reflectance": {"type": "rgb", "value": [0.2, 0.25, 0.7]},
                      "specular_transmittance": {"type": "rgb", "value": [0.24, 0.1, 0.5]}})
    wo = np.array([math.sin(theta), 0.0, side * math.cos(theta)])
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(*wo)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    ctx = mi.BSDFContext()
    bs_r, w_r = b.sample(ctx, si, 0.0, mi.Point2f(0.5, 0.5))
    bs_t, w_t = b.sample(ctx, si, 1.0 - 1e-7, mi.Point2f(0.5, 0.5))
    R = float(bs_r.pdf)
    wi, w, pdf, _, _ = probe(m, tuple(wo), 100_000, seed=9)
    refl = np.isclose(wi[:, 2], wo[2])
    assert (pdf < 0).all()                                                     # delta lobes only
    assert abs(refl.mean() - R) < 4 * math.sqrt(R * (1 - R) / len(pdf)) + 1e-12, (refl.mean(), R)
    assert np.allclose(wi[refl], np.array(bs_r.wo)) and np.allclose(wi[~refl], np.array(bs_t.wo))
    assert np.allclose(w[refl], np.array(w_r)) and np.allclose(w[~refl], np.array(w_t))


def test_the_albedo_table_estimates_agree_on_equal_bsdfs_and_tell_unequal_ones_apart():
    """validation/albedo.py's estimators: the paired integral of f cos agrees on a rough conductor at 45
    degrees and tells a 1 % darker one apart by far more than its standard error; the two renderers'
    mean sample weights agree there within four standard errors and tell the darker one apart too."""
    mi = pytest.importorskip("mitsuba")
    from validation import albedo as A
    from validation.mitsuba.convert import variant
    variant()
    name, ours, theirs = next(c for c in A.cases() if c[0] == "roughconductor ggx alpha 0.3")
    wo = (math.sin(math.radians(45)), 0.0, math.cos(math.radians(45)))
    darker = mi.load_dict(dict(theirs, specular_reflectance=rgb((0.99, 0.99, 0.99))))
    same = A.paired_albedos(mi, ours, mi.load_dict(theirs), wo, 1 << 16, seed=3)
    assert abs(same["diff"]) <= 4 * same["se"] + 1e-5, same
    off = A.paired_albedos(mi, ours, darker, wo, 1 << 16, seed=3)
    assert abs(off["diff"] - 0.01 * off["ours"]) < 1e-4 and off["diff"] > 100 * off["se"], off
    assert not A.has_delta_lobe(ours, wo) and A.has_delta_lobe(T.ConductorMaterial(), wo)
    a, sa = A.ours_albedo(ours, wo, 1 << 17, seed=3)
    m, sm = A.mitsuba_albedo(mi, mi.load_dict(theirs), wo, 1 << 17, seed=4)
    assert abs(a - m) <= 4 * math.hypot(sa, sm) + 1e-4, (a, m)
    d, sd = A.mitsuba_albedo(mi, darker, wo, 1 << 17, seed=4)
    assert abs(a - d) > 4 * math.hypot(sa, sd) + 1e-4, (a, d)


@pytest.mark.parametrize("distribution", ["ggx", "beckmann"])
def test_rough_plastic_tables_stay_finite_at_extreme_parameters(distribution):
    """The coat's tables are integrated on Mitsuba's visible-normal map (Beckmann's inverts an erf by
    Newton steps, which could leave its domain): at the extremes of roughness and index, seen from
    the normal to grazing, f cos stays finite and non-negative."""
    at = np.random.default_rng(0).normal(size=(64, 3))
    at[:, 2] = np.abs(at[:, 2])
    at /= np.linalg.norm(at, axis=1, keepdims=True)
    for alpha in (1e-4, 5.0):
        for ior in (1.001, 3.0, 0.7):
            m = T.RoughPlasticMaterial(alpha=alpha, distribution=distribution, int_ior=ior)
            for th in (0.0, 1.0, 1.5707):
                f = probe(m, (math.sin(th), 0.0, math.cos(th)), at=at)[3]
                assert np.isfinite(f).all() and (f >= 0).all(), (alpha, ior, th)
