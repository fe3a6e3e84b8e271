"""Physically based materials and the path tracer: chi-square tests of every sampling routine,
energy and consistency of sample / eval / pdf, and analytic furnace scenes."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G
from validation.chi2 import bsdf_probe, chi2_directions


probe = bsdf_probe


def chi2_test(material, wo, n=1_000_000, res=(51, 102), ires=12):
    """Mitsuba's chi-square recipe (validation/chi2.py) on a material's sampling routine."""
    wi, _, pdf, _, _ = probe(material, wo, n, seed=1)
    return chi2_directions(wi[pdf > 0], lambda dirs: probe(material, wo, 0, at=dirs)[4], n, res, ires)


WO = [(0.0, 0.0, 1.0), (math.sin(0.6), 0.0, math.cos(0.6)), (math.sin(1.3), 0.2, math.cos(1.3))]
N_TESTS = 9


def test_the_azimuth_sine_and_cosine_match_the_exact_values():
    """tr_sincos_turn (core.h), the sin and cos of 2 pi u behind every azimuth sample: within
    3e-16 of the exact values (math.sin of the angle carries the angle's own rounding, up to
    2 pi u 2^-53, so the comparison uses a reduced angle in [-pi/4, pi/4] where that is tiny),
    on either side of every octant boundary, exact at the quarter turns, and on the unit circle."""
    rng = np.random.default_rng(3)
    us = np.concatenate([rng.random(20000), np.arange(0, 129) / 128, np.nextafter(np.arange(1, 8) / 8, 0),
                         np.nextafter(np.arange(0, 8) / 8, 1)])
    worst = 0.0
    for u in us:
        s, c = _core.sincos_turn(float(u))
        k = round(4 * u)                   # the nearest multiple of a quarter turn
        b = 2 * math.pi * (u - k / 4)      # u - k/4 is exact; |b| <= pi/4, its rounding ~1e-17
        es, ec = ((math.sin(b), math.cos(b)), (math.cos(b), -math.sin(b)), (-math.sin(b), -math.cos(b)),
                  (-math.cos(b), math.sin(b)))[k % 4]
        worst = max(worst, abs(s - es), abs(c - ec))
    assert worst < 3e-16, worst
    for u, exact in ((0.0, (0, 1)), (0.25, (1, 0)), (0.5, (0, -1)), (0.75, (-1, 0)), (1.0, (0, 1))):
        assert _core.sincos_turn(u) == exact
    assert max(abs(math.hypot(*_core.sincos_turn(float(u))) - 1) for u in us) < 4e-16
    with pytest.raises(ValueError):
        _core.sincos_turn(1.5)


@pytest.mark.parametrize("wo", WO)
def test_chi2_diffuse_sampling(wo):
    p, frac = chi2_test(T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)), wo)
    assert frac > 0.999
    assert p > 0.01 / N_TESTS, p   # significance 0.01, corrected for the number of tests


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.7])
@pytest.mark.parametrize("wo", WO[:2])
def test_chi2_ggx_sampling(alpha, wo):
    p, _ = chi2_test(T.RoughConductorMaterial(alpha=alpha), wo)
    assert p > 0.01 / N_TESTS, p


def test_chi2_detects_a_wrong_pdf():
    """The chi-square test has power: GGX samples of roughness 0.3 pass against their own density
    and fail against the density of roughness 0.33 (10 % off), by the same recipe and cells as
    the sampling tests; and the probe's densities are the samples' own."""
    m_sample, m_pdf = T.RoughConductorMaterial(alpha=0.3), T.RoughConductorMaterial(alpha=0.33)
    n = 200_000
    wi, _, pdf, _, _ = probe(m_sample, WO[1], n, seed=2)
    ok = pdf > 0
    _, _, _, _, p_same = probe(m_sample, WO[1], 0, at=wi[ok])
    assert np.allclose(p_same, pdf[ok])

    def density(material):
        return lambda d: probe(material, WO[1], 0, at=d)[4]
    p_right, _ = chi2_directions(wi[ok], density(m_sample), n)
    p_wrong, _ = chi2_directions(wi[ok], density(m_pdf), n)
    assert p_right > 0.01 / N_TESTS, p_right
    assert p_wrong < 1e-6, p_wrong


@pytest.mark.parametrize("material", [T.DiffuseMaterial(reflectance=(0.3, 0.6, 0.9)),
                                      T.RoughConductorMaterial(alpha=0.25, eta=(0.2, 0.4, 1.4), k=(3.9, 2.4, 1.6))])
def test_sample_eval_pdf_are_consistent(material):
    wi, w, pdf, _, _ = probe(material, WO[1], 5000, seed=3)
    ok = pdf > 0
    _, _, _, f, p = probe(material, WO[1], 0, at=wi[ok])
    assert np.allclose(p, pdf[ok], rtol=1e-9)
    assert np.allclose(w[ok], f / p[:, None], rtol=1e-9)


def test_diffuse_albedo_and_one_sidedness():
    _, w, pdf, _, _ = probe(T.DiffuseMaterial(reflectance=(0.3, 0.6, 0.9)), WO[1], 20000)
    assert np.allclose(w[pdf > 0].mean(0), (0.3, 0.6, 0.9))
    # one-sided: seen from below it reflects nothing; two-sided mirrors the lobe
    below = (0.3, 0.0, -0.95)
    _, w1, p1, _, _ = probe(T.DiffuseMaterial(two_sided=False), below, 100)
    _, w2, p2, _, _ = probe(T.DiffuseMaterial(two_sided=True), below, 100)
    assert (p1 == 0).all() and (p2 > 0).all()


def test_conductor_and_dielectric_delta_lobes():
    wo = WO[1]
    wi, w, pdf, _, _ = probe(T.ConductorMaterial(specular_reflectance=(0.9, 0.8, 0.7)), wo, 10)
    assert np.all(pdf == -1) and np.allclose(w, (0.9, 0.8, 0.7))
    assert np.allclose(wi, (-wo[0], -wo[1], wo[2]))
    # gold: the conductor Fresnel at normal incidence ((n-1)^2 + k^2) / ((n+1)^2 + k^2)
    eta, k = np.array([0.143, 0.374, 1.442]), np.array([3.983, 2.385, 1.603])
    _, w, _, _, _ = probe(T.ConductorMaterial(eta=tuple(eta), k=tuple(k)), (0, 0, 1.0), 1)
    assert np.allclose(w[0], ((eta - 1) ** 2 + k ** 2) / ((eta + 1) ** 2 + k ** 2))
    # glass: reflect with probability F, refract otherwise with weight 1 / eta^2
    n = 200000
    wi, w, _, _, _ = probe(T.DielectricMaterial(int_ior=1.5), wo, n, seed=4)
    refl = wi[:, 2] > 0
    F = _core.fresnel(wo[2], 1.0, 1.5, True)
    assert abs(refl.mean() - F) < 4 * math.sqrt(F * (1 - F) / n)
    assert np.allclose(w[~refl], 1 / 1.5 ** 2) and np.allclose(w[refl], 1.0)
    sin_t = np.hypot(wi[~refl, 0], wi[~refl, 1])
    assert np.allclose(sin_t, math.sin(0.6) / 1.5)


def inside_furnace(rho, Le, max_depth, rr_depth=1 << 20, spp=64):
    """Camera inside a closed, inward-emitting diffuse sphere: L = Le sum_{k < max_depth} rho^k."""
    ball = G.icosphere(3, 1.0)
    ball = T.TriangleMesh(positions=ball.positions, faces=ball.faces[:, ::-1].copy())   # normals inward
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, 0, 0), look_at=(0, 1, 0), fov=60),
                objects=[T.Object(shape=T.Mesh(data=ball, smooth=False), material=T.DiffuseMaterial(reflectance=(rho,) * 3),
                                  emitter=T.AreaEmitter(radiance=(Le,) * 3))],
                render=T.RenderSettings(width=8, height=8, spp=spp, integrator="path", max_depth=max_depth,
                                        rr_depth=rr_depth, sampler="independent"))
    return tracer.render(s)


@pytest.mark.parametrize("max_depth", [1, 2, 5])
def test_closed_furnace_truncated_series(max_depth):
    r = inside_furnace(0.5, 1.0, max_depth, spp=256)
    expect = sum(0.5 ** k for k in range(max_depth))
    se = math.sqrt(r.variance_of_mean.mean() / r.image[..., 0].size + 1e-30)
    assert abs(r.image.mean() - expect) < 5 * se + 1e-6, (r.image.mean(), expect, se)


def test_closed_furnace_with_russian_roulette_is_unbiased():
    r = inside_furnace(0.8, 1.0, 40, rr_depth=2, spp=512)
    expect = sum(0.8 ** k for k in range(40))
    se = math.sqrt(r.variance_of_mean.sum()) / r.image.size * math.sqrt(3)
    assert abs(r.image.mean() - expect) < 5 * se, (r.image.mean(), expect, se)


def test_convex_diffuse_object_in_constant_environment():
    # a convex object sees only the environment: L = rho * L_env, at every depth >= 2
    s = T.Scene(camera=T.OrthographicCamera(position=(0, -5, 0), look_at=(0, 0, 0), size=0.5),
                background=T.ConstantBackground(color=(1.0, 1.0, 1.0)),
                objects=[T.Object(shape=T.Sphere(radius=1.0), material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)))],
                render=T.RenderSettings(width=8, height=8, spp=256, integrator="path", max_depth=6, sampler="independent"))
    r = tracer.render(s)
    se = math.sqrt(r.variance_of_mean.sum()) / r.image.size
    assert abs(r.image.mean() - 0.5) < 5 * se + 1e-6


def test_diffuse_plane_under_a_point_light_closed_form():
    quad = G.quads([[(-5, -5, 0), (5, -5, 0), (5, 5, 0), (-5, 5, 0)]])
    s = T.Scene(camera=T.OrthographicCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), size=1e-6),
                objects=[T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0.6, 0.6, 0.6)))],
                lights=[T.PointLight(position=(1, 0, 2), intensity=7.0)],
                render=T.RenderSettings(width=1, height=1, spp=4, integrator="path", max_depth=2))
    v = tracer.render(s).image[0, 0, 0]
    assert v == pytest.approx(0.6 / math.pi * 7.0 / 5.0 * 2 / math.sqrt(5), rel=1e-6)   # rho/pi * I cos / r^2


def test_whitted_on_pbr_materials_matches_path_for_direct_light():
    # a diffuse plane lit by a point light: Whitted (direct only) equals path at max_depth 2
    quad = G.quads([[(-5, -5, 0), (5, -5, 0), (5, 5, 0), (-5, 5, 0)]])
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, -3, 2), look_at=(0, 0, 0), fov=40),
                objects=[T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial()),
                         T.Object(shape=T.Sphere(center=(0, 0, 0.5), radius=0.4), material=T.ConductorMaterial())],
                lights=[T.PointLight(position=(1, -1, 3), intensity=10.0)],
                render=T.RenderSettings(width=24, height=16, spp=1, max_depth=2))
    w = tracer.render(s, integrator="whitted", max_depth=0).image
    p = tracer.render(s, integrator="path", max_depth=2).image
    assert np.abs(w - p).max() < 1e-5


def test_path_rejects_non_physical_scenes():
    with pytest.raises(ValueError, match="rect lights"):
        tracer.render(T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial())],
                              lights=[T.RectLight()]), integrator="path", width=4, height=4, spp=1)
    from tracer.scene import SceneError, scene_from_dict
    with pytest.raises(SceneError, match="only spheres, disks, facing disks and meshes can be area emitters"):
        scene_from_dict({"format": "tracer-scene", "version": 1,
                         "objects": [{"shape": {"type": "plane"}, "emitter": {"radiance": [1, 1, 1]}}]})


def test_builtin_pbr_scenes_render_without_nan():
    for name in ("cornell-pbr", "materials"):
        r = tracer.render(tracer.builtin(name), width=32, height=24, spp=4)
        assert np.isfinite(r.image).all() and r.image.mean() > 0.01


@pytest.mark.parametrize("tangent, sign, ratio", [
    (None, 1, 1.0),                       # Mitsuba's frame: s = dp/du = +x, t = n x s = +y
    ((1, 0, 0), 1, 1.0),                  # the same frame given as a vertex tangent
    ((1, 0, 0), -1, "mirror"),            # bitangent sign -1: t = -y
    ((0, 1, 0), 1, "turned")])            # tangent +y: t = n x s = -x
def test_normal_map_frame_follows_vertex_tangents(tangent, sign, ratio):
    """A tangent-space map that tilts the normal by a toward the bitangent, lit from angle b
    in the y-z plane: n'.l is cos(a - b) in the dp/du frame, cos(a + b) with the bitangent
    sign flipped, cos a cos b with the tangent turned to +y (the bump-terminator factor depends
    on n.n' and n.l only, the same in all four)."""
    a, b = math.radians(30), math.radians(40)
    quad = G.quads([[(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]])
    quad.uvs = ((quad.positions[:, :2] + 1) / 2).astype(np.float32)
    if tangent is not None:
        quad.attributes["vertex_tangent"] = np.tile(np.array([*tangent, sign], np.float32), (len(quad.positions), 1))
    nmap = T.ImageTexture(pixels=np.full((2, 2, 3), (0.5, 0.5 + 0.5 * math.sin(a), 0.5 + 0.5 * math.cos(a)),
                                         np.float32), colorspace="linear")
    mat = T.NormalMapMaterial(normal_map=nmap, material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)))
    s = T.Scene(camera=T.OrthographicCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), size=0.5),
                objects=[T.Object(shape=T.Mesh(data=quad, smooth=False), material=mat)],
                lights=[T.DirectionalLight(direction=(0, -math.sin(b), -math.cos(b)), irradiance=2.0)],
                render=T.RenderSettings(width=4, height=4, spp=1, integrator="path", max_depth=2))
    v = tracer.render(s).image
    assert np.ptp(v) < 1e-6 * v.max()
    expect = {1.0: 1.0, "mirror": math.cos(a + b) / math.cos(a - b),
              "turned": math.cos(a) * math.cos(b) / math.cos(a - b)}[ratio]
    quad.attributes.pop("vertex_tangent", None)
    base = tracer.render(s).image
    assert v.mean() / base.mean() == pytest.approx(expect, rel=1e-6)


def _every_material_scene(lights, emitter=None, background=T.ConstantBackground()):
    checker = T.CheckerTexture(scale=(4, 4))
    mats = [T.DiffuseMaterial(reflectance=(0.7, 0.5, 0.3)), T.ConductorMaterial(), T.RoughConductorMaterial(alpha=0.3),
            T.DielectricMaterial(), T.RoughDielectricMaterial(alpha=0.3), T.PlasticMaterial(),
            T.RoughPlasticMaterial(alpha=0.2), T.PrincipledMaterial(metallic=0.3, roughness=0.4),
            T.BlendMaterial(weight=0.4, a=T.DiffuseMaterial(), b=T.ConductorMaterial()),
            T.MaskMaterial(opacity=checker, material=T.DiffuseMaterial())]
    objects = [T.Object(shape=T.Sphere(center=(0.9 * (i % 5) - 1.8, 0.9 * (i // 5), 0.4), radius=0.4), material=m)
               for i, m in enumerate(mats)]
    floor = G.quads([[(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)]])
    objects.append(T.Object(shape=T.Mesh(data=floor, smooth=False), material=T.DiffuseMaterial()))
    if emitter is not None:
        objects.append(emitter)
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -5, 3), look_at=(0, 0.5, 0.3), fov=45), objects=objects,
                   lights=lights, background=background,
                   render=T.RenderSettings(width=40, height=24, spp=8, integrator="path", max_depth=5))


LIGHTINGS = {
    "one point light": dict(lights=[T.PointLight(position=(1, -1, 4), intensity=20.0)]),
    "one spot light": dict(lights=[T.SpotLight(position=(0, -2, 4), look_at=(0, 0.5, 0), intensity=30.0)]),
    "a sun with a disk": dict(lights=[T.DirectionalLight(direction=(0.3, 0.5, -1), irradiance=3.0, angle=5.0)]),
    "one sphere emitter": dict(lights=[], emitter=T.Object(shape=T.Sphere(center=(0, -1, 3), radius=0.3), material=T.DiffuseMaterial(),
                                                           emitter=T.AreaEmitter(radiance=(20, 20, 20)))),
    "one quad emitter": dict(lights=[], emitter=T.Object(
        shape=T.Mesh(data=G.quads([[(-0.5, -1, 3), (0.5, -1, 3), (0.5, 0, 3), (-0.5, 0, 3)]]), smooth=False),
        material=T.DiffuseMaterial(), emitter=T.AreaEmitter(radiance=(10, 10, 10)))),
    "the environment alone": dict(lights=[], background=T.ConstantBackground(color=(0.8, 0.9, 1.0))),
    "two lights": dict(lights=[T.PointLight(position=(1, -1, 4), intensity=20.0),
                               T.PointLight(position=(-2, 0, 3), intensity=10.0)]),
}


@pytest.mark.parametrize("lighting", LIGHTINGS)
def test_the_numbers_no_light_or_material_reads_are_skipped_and_change_nothing(lighting):
    """The path tracer forms no stratified number that a bounce's light or material does not read
    (skip_unread, the default), but draws its random numbers all the same: with every material
    kind under every kind of lone light (and two lights), the image is bit-identical to forming
    all of them.  A number wrongly marked unread is left at 1/2 and would change it."""
    scene = _every_material_scene(**LIGHTINGS[lighting])
    skip, full = tracer.compile_scene(scene), tracer.compile_scene(scene, skip_unread=False)
    st = skip.stats()
    single = lighting not in ("two lights",)
    # the light's u0 is never read: the light, and a mesh emitter's triangle, are chosen by the
    # point's first number, stretched over the choice again
    assert not st["light_reads_u0"]
    # a point or spot light has no point to draw; a constant environment alone is light-sampled
    # (a direction on the sphere)
    assert st["light_reads_u12"] == (lighting not in ("one point light", "one spot light"))
    # unread BSDF numbers: the Lambertian sphere and floor (which lobe), the smooth conductor (all),
    # the rough conductor (which lobe), the smooth dielectric (which direction); the blend (its u0
    # picks the part, its diffuse part reads the direction) and the mask (its u0 lets the path
    # through) read all of them, as do the plastics, the rough dielectric and principled
    assert st["unread_bsdf_objects"] == 5 + ("emitter" in lighting)  # a Lambertian emitter too
    assert full.stats()["unread_bsdf_objects"] == 0 and full.stats()["light_reads_u0"]
    a = tracer.render(skip, threads=1).image
    assert a.max() > 0
    np.testing.assert_array_equal(a, tracer.render(full, threads=1).image)


@pytest.mark.parametrize("transparent", [False, True])
def test_shadow_rays_through_a_mask_are_blocked_or_attenuated(transparent):
    """A floor lit by a point light through a mask of opacity 0.25 (a plane between them, seen by
    no camera ray): with transparent_shadows (Cycles') the floor under it gets 0.75 of the light
    (up to the indirect light the mask's own surface adds); without (Mitsuba's) shadow rays are
    blocked and only light that passes stochastically along BSDF paths remains: much darker."""
    floor = T.Object(shape=T.Plane(), material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)))
    veil = T.Object(shape=T.Disk(radius=1.0), transform=(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1.0, 0, 0, 0, 1),
                    material=T.MaskMaterial(opacity=0.25, material=T.DiffuseMaterial(reflectance=(0, 0, 0))),
                    camera_visible=False)
    scene = T.Scene(camera=T.PerspectiveCamera(position=(0, 0, 0.5), look_at=(0, 0, 0), up=(0, 1, 0), fov=10),
                    objects=[floor, veil], lights=[T.PointLight(position=(0, 0, 2), intensity=10.0)],
                    render=T.RenderSettings(width=8, height=8, spp=64, integrator="path", max_depth=2,
                                            transparent_shadows=transparent))
    img = tracer.render(scene).image
    lit = 0.5 / math.pi * 10.0 / 4.0            # rho / pi * I / d^2, straight below the light
    if transparent:
        assert img.mean() == pytest.approx(0.75 * lit, rel=0.01)
    else:
        assert img.mean() < 0.05 * lit
