"""Cycles' light passes from the path tracer (tracer.render's LIGHT_PASSES AOVs): the light that
reaches the camera through the first hit's diffuse, glossy or transmission lobes, after one bounce
(direct) or more (indirect), and each kind's albedo there (color).  Checked: the passes sum with the
emission and environment AOVs to the image for every multi-lobe material (a lobe term left out of
its kind's share breaks the sum); each lobe lands in its own kind; direct is what one bounce brings;
the colour is the lobes' albedo, a Lambertian's exactly, a smooth plastic's coat its Fresnel
reflectance.  Against Cycles: tests/test_addon.py."""
import math

import numpy as np
import pytest

import tracer
from tracer.builtin_scenes import geometry as G
from tracer.result import LIGHT_PASSES
from tracer.result import divided_light_pass
from tracer.scene import types as T

FLOOR = G.quads([[(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)]])


def scene(material, ball=True, light=True, world=0.0, floor=None, camera=None, pixel_filter="box"):
    """A ball of `material` on a floor, under a point light (and a grey world, if any)."""
    objects = [T.Object(shape=T.Mesh(data=FLOOR, smooth=False), material=floor or T.DiffuseMaterial(reflectance=(0.5, 0.6, 0.7)))]
    if ball:
        objects.append(T.Object(shape=T.Sphere(center=(0, 0, 1), radius=1), material=material))
    return T.Scene(camera=camera or T.PerspectiveCamera(position=(0, -6, 3), look_at=(0, 0, 0.8), up=(0, 0, 1), fov=45),
                   objects=objects, lights=[T.PointLight(position=(3, -3, 5), intensity=60.0)] if light else [],
                   background=T.ConstantBackground(color=(world,) * 3),
                   render=T.RenderSettings(width=24, height=18, spp=16, integrator="path", max_depth=6,
                                           pixel_filter=pixel_filter))


def inside(obj, k):
    """The pixels whose neighbours all see object k too (no pixel that also sees another)."""
    m = obj == k
    return m & np.roll(m, 1, 0) & np.roll(m, -1, 0) & np.roll(m, 1, 1) & np.roll(m, -1, 1)


def passes(s, **kw):
    return tracer.render(s, aovs=LIGHT_PASSES + ("emission", "environment", "object"), threads=2, **kw)


MATERIALS = {
    "plastic": T.PlasticMaterial(diffuse_reflectance=(0.6, 0.2, 0.1)),
    "roughplastic": T.RoughPlasticMaterial(diffuse_reflectance=(0.6, 0.2, 0.1), alpha=0.2),
    "principled": T.PrincipledMaterial(base_color=(0.6, 0.2, 0.1), spec_trans=0.4, clearcoat=0.5, sheen=0.5,
                                       metallic=0.2, roughness=0.4),
    "principledthin": T.PrincipledThinMaterial(base_color=(0.6, 0.2, 0.1), spec_trans=0.3, sheen=0.3),
    "blender_principled": T.BlenderPrincipledMaterial(base_color=(0.6, 0.2, 0.1), metallic=0.3, transmission=0.3,
                                                      coat=0.5),
    "blend": T.BlendMaterial(weight=0.4, a=T.DiffuseMaterial(reflectance=(0.7, 0.7, 0.2)),
                             b=T.RoughDielectricMaterial(alpha=0.3)),
    "roughconductor": T.RoughConductorMaterial(alpha=0.3),
}


@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_the_passes_sum_to_the_image(name):
    r = passes(scene(MATERIALS[name], world=0.3))
    a = r.aovs
    total = sum(a[f"{k}_{p}"] for k in ("diffuse", "glossy", "transmission") for p in ("direct", "indirect"))
    total = total + a["emission"] + a["environment"]
    np.testing.assert_allclose(total, r.image[..., :3], rtol=1e-5, atol=1e-6)
    ball = inside(a["object"], 1)
    lit = {k: float(sum(a[f"{k}_{p}"][ball].sum() for p in ("direct", "indirect"))) for k in ("diffuse", "glossy", "transmission")}
    assert lit["diffuse"] > 0 or name == "roughconductor"                   # each kind the material has is there
    assert lit["glossy"] > 0
    assert (lit["transmission"] > 0) == (name in ("principled", "principledthin", "blender_principled", "blend"))


@pytest.mark.parametrize("pixel_filter", ["gaussian", "blackman_harris", "mitchell"])
def test_the_passes_are_filtered_as_the_image_is(pixel_filter):
    """With a filter wider than the pixel (Blender's default Blackman-Harris of 1.5 px, Mitsuba's
    Gaussian, Mitchell's negative lobes) each pass is splatted with the image's own weights, so the
    passes still sum to the image pixel by pixel, also across an object's edge, and in a crop
    window (whose border pixels splat into it) as in the full image."""
    s = scene(MATERIALS["principled"], world=0.3, pixel_filter=pixel_filter)
    r = passes(s)
    a = r.aovs
    total = sum(a[f"{k}_{p}"] for k in ("diffuse", "glossy", "transmission") for p in ("direct", "indirect"))
    np.testing.assert_allclose(total + a["emission"] + a["environment"], r.image[..., :3], rtol=1e-5, atol=1e-6)
    w = tracer.render(s, aovs=("diffuse_color", "environment"), threads=2, region=(5, 4, 17, 13))
    np.testing.assert_allclose(w.aovs["diffuse_color"], a["diffuse_color"][4:13, 5:17], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(w.aovs["environment"], a["environment"][4:13, 5:17], rtol=1e-5, atol=1e-6)
    # two sample ranges merged (the add-on's progressive F12, the cluster's passes): the passes merge
    # as the image does, by each film's sum of weights, into the one render's
    halves = [passes(s, sample_range=rng) for rng in ((0, 5), (5, 16))]
    m = tracer.merge(*halves)
    for k in LIGHT_PASSES + ("emission", "environment"):
        np.testing.assert_allclose(m.aovs[k], a[k], rtol=1e-4, atol=1e-6, err_msg=k)


def test_each_lobe_is_its_own_kind():
    """A Lambertian ball: diffuse only, its colour the albedo exactly (a Lambertian sample's weight);
    a conductor ball: glossy only; a rough dielectric ball: glossy and transmission, no diffuse."""
    d = passes(scene(T.DiffuseMaterial(reflectance=(0.7, 0.4, 0.2))))
    ball = inside(d.aovs["object"], 1)
    np.testing.assert_allclose(d.aovs["diffuse_color"][ball], np.broadcast_to((0.7, 0.4, 0.2), (ball.sum(), 3)), rtol=1e-6)
    for k in ("glossy", "transmission"):
        assert not any(d.aovs[f"{k}_{p}"].any() for p in ("direct", "indirect", "color"))
    c = passes(scene(T.RoughConductorMaterial(alpha=0.2)))
    ball = inside(c.aovs["object"], 1)
    for p in ("direct", "indirect", "color"):
        assert not c.aovs[f"diffuse_{p}"][ball].any() and not c.aovs[f"transmission_{p}"][ball].any()
    assert c.aovs["glossy_direct"][ball].sum() > 0 and c.aovs["glossy_color"][ball].min() > 0.5
    g = passes(scene(T.RoughDielectricMaterial(alpha=0.2)))
    ball = inside(g.aovs["object"], 1)
    assert not g.aovs["diffuse_color"][ball].any()
    assert g.aovs["glossy_color"][ball].mean() > 0.02 and g.aovs["transmission_color"][ball].mean() > 0.5
    # the transmission colour is energy, as Cycles' (no 1 / eta^2): reflection and transmission near 1
    total = (g.aovs["glossy_color"] + g.aovs["transmission_color"])[ball].mean()
    assert 0.9 < total < 1.02, total


def test_direct_is_what_one_bounce_brings():
    """A floor alone under a point light: all its light is direct (nothing else to bounce off), and
    equals the analytic rho / pi * I cos / d^2 at the pixel under the light's foot; with the ball
    on it, the floor gets indirect light off the ball too."""
    cam = T.OrthographicCamera(position=(3, -3, 6), look_at=(3, -3, 0), up=(0, 1, 0), size=0.2)
    alone = passes(scene(None, ball=False, camera=cam))
    assert not alone.aovs["diffuse_indirect"].any()
    want = np.array((0.5, 0.6, 0.7)) / math.pi * 60 / 25
    np.testing.assert_allclose(alone.aovs["diffuse_direct"].mean(axis=(0, 1)), want, rtol=2e-3)
    np.testing.assert_allclose(divided_light_pass(alone.aovs, "diffuse_direct").mean(axis=(0, 1)),
                               np.full(3, 60 / 25 / math.pi), rtol=2e-3)
    both = passes(scene(T.DiffuseMaterial(reflectance=(0.8, 0.8, 0.8))))
    floor = both.aovs["object"] == 0
    assert both.aovs["diffuse_indirect"][floor].mean() > 0.01 * both.aovs["diffuse_direct"][floor].mean()


def test_a_smooth_plastics_glossy_colour_is_its_coats_fresnel_reflectance():
    """Seen straight on, the smooth plastic's coat reflects F(0) = ((eta - 1) / (eta + 1))^2 of the
    light (its delta lobe, chosen with its odds, carries F / odds): the glossy colour's mean over
    the pixels is F(0); the diffuse colour the rest of the albedo the substrate gets."""
    cam = T.OrthographicCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), size=0.5)
    eta = 1.49 / 1.000277
    r = passes(scene(None, ball=False, camera=cam, floor=T.PlasticMaterial(diffuse_reflectance=(0.5, 0.5, 0.5))),
               spp=64)
    f0 = ((eta - 1) / (eta + 1)) ** 2
    np.testing.assert_allclose(r.aovs["glossy_color"].mean(), f0, rtol=0.02)
    assert 0.3 < r.aovs["diffuse_color"].mean() < 0.5
