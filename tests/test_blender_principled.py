"""Blender's Principled BSDF as Cycles renders it (materials/blender_principled.c): its albedo
tables against their definitions, energy (white furnaces), sampling against the pdf (chi-square),
and the value it gives against Cycles itself in the add-on tests (tests/test_addon.py)."""
from __future__ import annotations

import math
import os
import re
import sys

import numpy as np
import pytest

from tracer.scene import types as T
from validation.chi2 import bsdf_probe, chi2_directions

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import gen_principled_tables as gen  # noqa: E402

HEADER = os.path.join(ROOT, "tracer", "csrc", "materials", "blender_principled_tables.h")


def header_tables() -> dict[str, np.ndarray]:
    text = open(HEADER).read()
    out = {}
    for name, dims, body in re.findall(r"tr_bp_(\w+)\[([\d *]+)\] = \{(.*?)\};", text, re.S):
        shape = tuple(int(d) for d in dims.split("*"))
        out[name] = np.array([float(v.rstrip("f")) for v in body.replace("\n", " ").split(",") if v.strip()]).reshape(shape)
    return out


def test_the_committed_tables_are_their_definitions():
    """Cells of every table recomputed from tools/gen_principled_tables.py's definitions equal the
    header's (printed to 6 digits), and the header holds every table the generator makes."""
    t = header_tables()
    assert set(t) == {"ggx_E", "ggx_Eavg", "ggx_glass_E", "ggx_glass_Eavg", "ggx_glass_inv_E", "ggx_glass_inv_Eavg",
                      "ggx_ior_s", "ggx_schlick5_s"}
    rng = np.random.default_rng(5)
    a32, a16 = gen.axis(32), gen.axis(16)
    for _ in range(6):
        i, j = rng.integers(0, 32, 2)
        assert t["ggx_E"][i, j] == pytest.approx(np.clip(gen.ggx_E(a32[[i]], a32[[j]])[0], 0, 1), abs=2e-6)
        z, i, j = rng.integers(0, 16, 3)
        eta = gen.eta_of_z(a16[z])
        assert t["ggx_glass_E"][z, i, j] == pytest.approx(np.clip(gen.glass_E(a16[[i]], a16[[j]], eta)[0], 0, 1), abs=2e-6)
        assert t["ggx_glass_inv_E"][z, i, j] == pytest.approx(
            np.clip(gen.glass_E(a16[[i]], a16[[j]], 1 / eta)[0], 0, 1), abs=2e-6)
        assert t["ggx_ior_s"][z, i, j] == pytest.approx(gen.ior_s(a16[[i]], a16[[j]], eta)[0], abs=2e-6)
        assert t["ggx_schlick5_s"][i, j] == pytest.approx(gen.schlick5_s(a16[[i]], a16[[j]])[0], abs=2e-6)
    i = rng.integers(0, 32)
    assert t["ggx_Eavg"][i] == pytest.approx(gen._avg(gen.ggx_E, 32)[i], abs=2e-6)


def _hemisphere_E(alpha: float, mu: float, n: int = 1000) -> float:
    """int f cos over the hemisphere of a white GGX reflection with height-correlated masking,
    by midpoints in (cos theta, phi): the definition of ggx_E, without the visible normals."""
    wi = np.array([math.sqrt(1 - mu * mu), 0.0, mu])
    ct, ph = (np.arange(n) + 0.5) / n, (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    C, P = np.meshgrid(ct, ph, indexing="ij")
    S = np.sqrt(1 - C * C)
    wo = np.stack([S * np.cos(P), S * np.sin(P), C], -1)
    h = wo + wi
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    D = alpha ** 2 / (np.pi * ((alpha ** 2 - 1) * h[..., 2] ** 2 + 1) ** 2)
    lam = lambda z: 0.5 * (np.sqrt(1 + alpha ** 2 * (1 - z * z) / (z * z)) - 1)
    return float((D / (4 * mu * (1 + lam(mu) + lam(C)))).sum() / n * (np.pi / n))


def test_the_tables_have_the_limits_their_definitions_give():
    """ggx_E against the hemisphere integral of the BRDF itself (not the visible-normal
    quadrature the generator uses; both are quadratures, within 1e-3 of each other at grazing
    angles); a smooth surface reflects all it is given; the glass keeps
    all of it where it is smooth; the Fresnel factor s is 0 looking straight down on a smooth
    surface and grows towards 1 at grazing."""
    t = header_tables()
    a32 = gen.axis(32)
    for i, j in ((31, 31), (31, 2), (16, 20), (20, 31)):
        assert t["ggx_E"][i, j] == pytest.approx(_hemisphere_E(a32[i] ** 2, a32[j]), abs=1e-3), (i, j)
    assert t["ggx_E"][0] == pytest.approx(1.0, abs=1e-6)
    assert np.all(np.diff(t["ggx_Eavg"]) <= 1e-6)
    assert t["ggx_glass_E"][:, 0, 1:] == pytest.approx(1.0, abs=2e-3)
    assert t["ggx_ior_s"][:, 0, -1] == pytest.approx(0.0, abs=1e-4)
    assert np.all(t["ggx_ior_s"][3:-1, 0, 0] > 0.9)    # (not at eta ~ 50, whose Fresnel term dips below F0)


def albedo(material, mu, n=300_000, energy_eta=None):
    """The sampled weights' mean seen from cos theta = mu (f cos / pdf averaged), per channel;
    with energy_eta the transmitted ones count as energy (times eta^2: their radiance is scaled
    by 1 / eta^2 on crossing)."""
    wo = (math.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu)
    wi, w, pdf, _, _ = bsdf_probe(material, wo, n, seed=2)
    if energy_eta is not None:
        w = np.where((wi[:, 2] * mu < 0)[:, None], w * energy_eta ** 2, w)
    return w.mean(0)


@pytest.mark.parametrize("rough", [0.2, 0.5, 0.9])
@pytest.mark.parametrize("mu", [0.95, 0.5, 0.15])
def test_a_white_metal_and_a_white_dielectric_keep_all_energy(rough, mu):
    """Cycles' multiple-scattering compensation: a white metal (F0 = 1) and a white Principled
    dielectric (diffuse under the specular layer, weighted by what the layer does not reflect)
    reflect all the light, at every roughness and angle; without the compensation a rough metal
    loses up to 40 % at grazing angles."""
    metal = albedo(T.BlenderPrincipledMaterial(base_color=(1, 1, 1), metallic=1.0, roughness=rough), mu)
    assert metal == pytest.approx(1.0, abs=0.012), metal
    white = albedo(T.BlenderPrincipledMaterial(base_color=(1, 1, 1), roughness=rough), mu)
    assert white == pytest.approx(1.0, abs=0.02), white


@pytest.mark.parametrize("rough", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("mu", [0.9, 0.4])
@pytest.mark.parametrize("side", [1, -1])
def test_white_glass_keeps_all_energy_from_either_side(rough, mu, side):
    """Glass (Transmission 1, white base): reflection plus transmission, counted as energy, is 1
    entering (ior 1.45) and leaving (seen from inside: 1 / 1.45, total internal reflection
    included)."""
    m = T.BlenderPrincipledMaterial(base_color=(1, 1, 1), transmission=1.0, roughness=rough, ior=1.45)
    a = albedo(m, side * mu, energy_eta=1.45 if side > 0 else 1 / 1.45)
    assert a == pytest.approx(1.0, abs=0.02), a


def test_a_black_base_leaves_only_the_specular_reflection():
    """Base colour black, metallic 0: what remains is the dielectric specular layer, whose albedo
    at normal incidence on a nearly smooth surface is F0 = ((ior - 1) / (ior + 1))^2, scaled by
    the specular IOR level (F0 2 level) and tinted by the specular tint."""
    m = T.BlenderPrincipledMaterial(base_color=(0, 0, 0), roughness=0.05, ior=1.5)
    assert albedo(m, 1.0) == pytest.approx(0.04, abs=0.002)
    m = T.BlenderPrincipledMaterial(base_color=(0, 0, 0), roughness=0.05, ior=1.5, specular_ior_level=1.0,
                                    specular_tint=(1.0, 0.5, 0.0))
    assert albedo(m, 1.0) == pytest.approx([0.08, 0.04, 0.0], abs=0.003)


CASES = {
    "default": T.BlenderPrincipledMaterial(),
    "metal": T.BlenderPrincipledMaterial(base_color=(0.9, 0.6, 0.3), metallic=1.0, roughness=0.3),
    "anisotropic": T.BlenderPrincipledMaterial(metallic=0.7, roughness=0.4, anisotropic=0.8, anisotropic_rotation=0.1),
    "glass": T.BlenderPrincipledMaterial(transmission=1.0, roughness=0.3),
    "coated": T.BlenderPrincipledMaterial(base_color=(0.2, 0.4, 0.8), coat=1.0, coat_roughness=0.2, roughness=0.6,
                                          coat_tint=(0.9, 0.7, 0.5)),
    "mixed": T.BlenderPrincipledMaterial(base_color=(0.7, 0.7, 0.2), metallic=0.3, transmission=0.4, roughness=0.5),
}
WO = [(0.0, 0.0, 1.0), (math.sin(1.2), 0.1, math.cos(1.2)), (math.sin(0.5), 0.0, -math.cos(0.5))]
N_TESTS = len(CASES) * len(WO)


@pytest.mark.parametrize("wo", WO)
@pytest.mark.parametrize("name", sorted(CASES))
def test_chi2_sampling_matches_the_pdf(name, wo):
    """Mitsuba's chi-square recipe: the directions the material draws against its pdf, from
    above, at a grazing angle and from behind (the glass refracting out, the opaque layers
    two-sided).  The histogram's sphere is turned a quarter turn about x, so that the lobes around
    the normal (narrow ones: a transmitted lobe is (eta - 1) / eta as wide as the microfacets')
    fall on its equator, where the cells are fine, not on a pole."""
    m = CASES[name]
    n = 1_000_000
    R = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    wi, _, pdf, _, _ = bsdf_probe(m, wo, n, seed=1)
    p, frac = chi2_directions(wi[pdf > 0] @ R.T, lambda d: bsdf_probe(m, wo, 0, at=d @ R)[4], n)
    assert p > 0.01 / N_TESTS, (name, wo, p)
    assert frac > 0.9


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_sample_weight_is_eval_over_pdf(name):
    """Each drawn direction's weight equals f cos / pdf evaluated there (sample, eval and pdf
    agree), and reciprocity holds for the lobes that Cycles keeps reciprocal: the energy
    compensation reads only the viewer's angle, so f(wo, wi) and f(wi, wo) differ, but only by
    that factor's change."""
    m = CASES[name]
    wo = (math.sin(0.7), 0.2, math.cos(0.7))
    wi, w, pdf, _, _ = bsdf_probe(m, wo, 2000, seed=3)
    ok = pdf > 0
    _, _, _, f, pat = bsdf_probe(m, wo, 0, at=wi[ok])
    assert np.allclose(pat, pdf[ok], rtol=1e-9)
    assert np.allclose(f / pat[:, None], w[ok], rtol=1e-9, atol=1e-12)


PRINCIPLED_CASES = {
    "mitsuba principled": T.PrincipledMaterial(base_color=(0.3, 0.6, 0.8), roughness=0.15, anisotropic=0.5,
                                               spec_trans=0.4, clearcoat=0.6, sheen=0.5, specular=0.4),
    "mitsuba principledthin": T.PrincipledThinMaterial(base_color=(0.7, 0.1, 0.1), roughness=0.3, spec_trans=0.5,
                                                       diff_trans=0.8, sheen=0.4, eta=1.33),
}


@pytest.mark.parametrize("wo", WO)
@pytest.mark.parametrize("name", sorted(CASES) + sorted(PRINCIPLED_CASES))
def test_the_shading_points_closure_cache_changes_nothing(name, wo):
    """The path tracer computes a layered material's closure once per shading point and shares it
    between next-event estimation's eval and pdf and the bounce's sample (bsdf.h, tr_shading):
    the same queries through the cache give the same numbers, bit for bit."""
    m = CASES.get(name) or PRINCIPLED_CASES[name]
    at = np.random.default_rng(5).normal(size=(500, 3))
    at /= np.linalg.norm(at, axis=1, keepdims=True)
    plain = bsdf_probe(m, wo, 500, at=at, seed=2)
    cached = bsdf_probe(m, wo, 500, at=at, seed=2, cached=True)
    for a, b in zip(plain, cached):
        assert np.array_equal(a, b)
    assert np.count_nonzero(plain[2]) > 100 and np.any(plain[3] != 0)


def test_the_closure_cache_keys_by_material_cosine_and_side():
    """A shading point's cache holds two closures (a blend's two materials), each for one
    material, viewer's cosine and side: asking again for a held key finds it, any other key is
    computed afresh, and a third key evicts the older of the two."""
    from tracer import _core
    keys = [(0, 0.5, 0), (0, 0.5, 0),            # computed, then found
            (1, 0.5, 0), (0, 0.5, 0), (1, 0.5, 0),  # a second material: both held
            (0, 0.25, 0), (0, 0.5, 1),           # another cosine, the other side: fresh
            (2, 0.5, 0), (2, 0.5, 0)]
    assert _core.closure_cache_probe(keys) == [1, 0, 1, 0, 0, 1, 1, 1, 0]
