"""Next-event estimation's light sampling (tracer/csrc/lights/emitter.c): chi-square tests of
every light kind's directions against the density the path tracer's MIS weights use, the
densities against numerical integration, the choice of light by power, and the estimator
choices (ESTIMATOR_CHOICES) unbiased and doing what they claim."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.render import ESTIMATOR_CHOICES
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G
from validation.chi2 import bsdf_probe, chi2_directions, light_probe
from validation.metrics import block_means, same_blocks

P = (0.3, -0.2, 0.1)   # the shading point of the probes


def _scene(objects=(), lights=(), background=None, **kw):
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -5, 0), look_at=(0, 0, 0), fov=40), objects=list(objects),
                   lights=list(lights), background=background or T.ConstantBackground(color=(0, 0, 0)),
                   render=T.RenderSettings(width=8, height=8, spp=4, integrator="path"))


def _emitter(shape, radiance=(5.0, 5.0, 5.0), transform=T.IDENTITY):
    return T.Object(shape=shape, material=T.DiffuseMaterial(reflectance=(0, 0, 0)), transform=tuple(transform),
                    emitter=T.AreaEmitter(radiance=radiance))


def _quad(corners):
    return T.Mesh(data=G.quads([corners]), smooth=False)


SPHERE_NEAR = _emitter(T.Sphere(center=(0.5, 0.4, 1.2), radius=0.6))
SPHERE_FAR = _emitter(T.Sphere(center=(40.0, 30.0, -20.0), radius=0.05))    # sin theta_max ~ 1e-3
QUAD = _emitter(_quad([(-1, -1, 2), (-1, 1, 2), (1, 1, 2), (1, -1, 2)]))      # faces -z, toward P
DISK = _emitter(T.Disk(radius=1.0), transform=(1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 2.5, 0, 0, 0, 1))
DISK_ASIDE = _emitter(T.Disk(radius=0.8), transform=(0.8, 0, 0.6, 3.0, 0, -1, 0, 0, 0.6, 0, -0.8, 1.5, 0, 0, 0, 1))
SPHERE_ASIDE = _emitter(T.Sphere(center=(-2.0, 1.0, 0.5), radius=0.5), radiance=(1.0, 2.0, 3.0))
FACING = _emitter(T.FacingDisk(center=(0.2, 0.9, 1.1), radius=0.7))          # turned to P, 1.4 m away

# (the lights of one set do not hide each other from P: light sampling draws directions to every
# light, the density of a direction is that of the light the ray meets first)
LIGHT_SETS = {
    "sphere near": [SPHERE_NEAR],
    "quad": [QUAD],
    "disk": [DISK],
    "facing disk": [FACING],
    "sphere, quad and disk, by power at P": [SPHERE_ASIDE, QUAD, DISK_ASIDE],
}


@pytest.mark.parametrize("name", LIGHT_SETS)
def test_light_sampling_matches_its_pdf(name):
    """Mitsuba's chi-square recipe on the light sampling at P: every sample's pdf is the density
    tr_area_pdf gives its direction (what the emission hit's MIS weight uses), and the histogram
    of the directions fits that density.  The densities end at the lights' silhouettes, which the
    cells' midpoint integration resolves only to 1 / ires of a cell: fine cells' integrals
    (ires 64) and 100k samples keep that error below the test's noise.  (A sphere far away, whose
    cone is far smaller than a cell, is tested by integrating its density instead.)"""
    c = tracer.compile_scene(_scene(LIGHT_SETS[name]))
    n = 100_000
    wi, pdf, _, _ = light_probe(c, P, n, seed=1)
    ok = pdf > 0
    assert ok.mean() > 0.99
    _, _, _, at = light_probe(c, P, at=wi[ok][:5000])
    np.testing.assert_allclose(at, pdf[ok][:5000], rtol=1e-6)
    p, frac = chi2_directions(wi[ok], lambda d: light_probe(c, P, at=d)[3], n, res=(25, 50), ires=64)
    assert p > 0.01 / len(LIGHT_SETS), (name, p)


def test_a_facing_disk_lights_a_floor_as_cycles_soft_falloff_does():
    """A facing disk (Cycles' point light with Soft Falloff) of radius r and radiance L at height h
    over a diffuse floor of albedo rho: the disk turned to each floor point p at distance D fills the
    cone of sin^2 theta = r^2 / (D^2 + r^2) about the axis, so p receives E = (h / D) pi L r^2 /
    (D^2 + r^2) (the whole disk above the floor) and shows rho E / pi.  Every 8 x 8 block of a view
    from above is within 2 % of that (a sphere of the same radius gives (h / D) pi L r^2 / D^2,
    64 % more under the light), rendered by light and BSDF samples together."""
    h, r, L, rho = 0.5, 0.4, 3.0, 0.5
    light = T.Object(shape=T.FacingDisk(center=(0.0, 0.0, h), radius=r), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                     emitter=T.AreaEmitter(radiance=(L, L, L), transparent=True), camera_visible=False)
    floor = T.Object(shape=T.Plane(point=(0, 0, 0), normal=(0, 0, 1)), material=T.DiffuseMaterial(reflectance=(rho,) * 3))
    n, half = 64, 1.5
    s = T.Scene(camera=T.OrthographicCamera(position=(0, 0, 3), look_at=(0, 0, 0), up=(0, 1, 0), size=half),
                objects=[floor, light], background=T.ConstantBackground(color=(0, 0, 0)),
                render=T.RenderSettings(width=n, height=n, spp=256, integrator="path", max_depth=2, pixel_filter="box"))
    img = tracer.render(s).image[..., 0]
    c = (np.arange(n) + 0.5) / n * 2 * half - half
    X, Y = np.meshgrid(c, -c)
    D2 = X * X + Y * Y + h * h
    want = rho / math.pi * (h / np.sqrt(D2)) * math.pi * L * r * r / (D2 + r * r)
    blocks = lambda a: a.reshape(8, 8, 8, 8).mean((1, 3))
    np.testing.assert_allclose(blocks(img), blocks(want), rtol=0.02)


def test_an_emitters_spot_cone_scales_what_each_point_sends_by_cycles_edge():
    """A sphere emitter with a spot cone (a Blender spot light with a radius): each light sample's
    radiance is the radiance times smoothstep((cos theta - cos cutoff) / ((1 - cos cutoff) blend)),
    theta between the axis and the direction from the sampled point to the shading point (Cycles'
    spot.h), and nothing reaches a point outside the cone; the sampling density is the sphere's."""
    cut, blend = 30.0, 0.5
    spot = T.EmitterSpot(direction=(0, 0, -1), cutoff_angle=cut, blend=blend)
    o = T.Object(shape=T.Sphere(center=(0, 0, 2), radius=0.3), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                 emitter=T.AreaEmitter(radiance=(2.0, 2.0, 2.0), spot=spot))
    c = tracer.compile_scene(_scene([o]))
    cc = math.cos(math.radians(cut))
    for p in [(0.0, 0.0, 0.0), (0.7, 0.2, 0.5), (0.6, 0.0, 0.9)]:     # on the axis, in the edge's ramp
        wi, pdf, L, _ = light_probe(c, p, 2000, seed=3)
        cos_t = wi[:, 2]                   # the axis . (-wi), -wi running from the sampled point to p
        x = np.clip((cos_t - cc) / ((1 - cc) * blend), 0, 1)
        want = np.where(cos_t > cc, x * x * (3 - 2 * x), 0.0) * 2.0
        ok = pdf > 0
        np.testing.assert_allclose(L[ok, 0], want[ok], rtol=1e-9, atol=1e-12)
    wi, pdf, L, _ = light_probe(c, (2.5, 0.0, 0.5), 500, seed=4)         # outside the cone
    assert not L.any()
    plain = tracer.compile_scene(_scene([T.Object(shape=o.shape, material=o.material,
                                                  emitter=T.AreaEmitter(radiance=(2.0, 2.0, 2.0)))]))
    _, pdf2, _, _ = light_probe(plain, (0.7, 0.2, 0.5), 2000, seed=3)
    _, pdf1, _, _ = light_probe(c, (0.7, 0.2, 0.5), 2000, seed=3)
    np.testing.assert_allclose(pdf1, pdf2)


def test_the_chi2_test_rejects_uniform_area_densities_for_a_cone_sampled_sphere():
    """The test has power: the sphere's cone samples checked against the uniform-area density
    (the strategy the cone replaced) fail."""
    cone = tracer.compile_scene(_scene([SPHERE_NEAR]))
    area = tracer.compile_scene(_scene([SPHERE_NEAR]), estimator_off=("sphere_cone",))
    n = 100_000
    wi, pdf, _, _ = light_probe(cone, P, n, seed=2)
    p, _ = chi2_directions(wi[pdf > 0], lambda d: light_probe(area, P, at=d)[3], n, res=(25, 50), ires=64)
    assert p < 1e-6, p


@pytest.mark.parametrize("sphere", [SPHERE_NEAR, SPHERE_FAR])
def test_the_sphere_cone_density_integrates_to_one(sphere):
    """The density over every direction from P is 1 / (2 pi (1 - cos theta_max)) inside the cone
    the sphere subtends and 0 outside: integrated over a fine grid of the cone's own polar angle
    it is 1, and it equals the closed form."""
    c = tracer.compile_scene(_scene([sphere]))
    centre, r = np.array(sphere.shape.center), sphere.shape.radius
    axis = centre - P
    d = np.linalg.norm(axis)
    axis /= d
    cos_max = math.sqrt(1 - (r / d) ** 2)
    # directions about the axis on a (cos theta, phi) midpoint grid spanning a little more than the cone
    lo = 1 - 1.2 * (1 - cos_max)
    k = 400
    ct = lo + (1 - lo) * (np.arange(k) + 0.5) / k
    ph = 2 * math.pi * (np.arange(64) + 0.5) / 64
    C, PH = np.meshgrid(ct, ph, indexing="ij")
    S = np.sqrt(1 - C * C)
    b1 = np.cross(axis, [0.0, 0.0, 1.0]); b1 /= np.linalg.norm(b1)
    b2 = np.cross(axis, b1)
    dirs = (S * np.cos(PH))[..., None] * b1 + (S * np.sin(PH))[..., None] * b2 + C[..., None] * axis
    _, _, _, pdf = light_probe(c, P, at=dirs.reshape(-1, 3))
    integral = pdf.sum() * ((1 - lo) / k) * (2 * math.pi / 64)
    assert integral == pytest.approx(1.0, rel=2e-3)
    inside = pdf[pdf > 0]
    np.testing.assert_allclose(inside, 1 / (2 * math.pi * (1 - cos_max)), rtol=1e-9)


def test_a_quad_is_sampled_uniformly_in_the_solid_angle_it_subtends():
    """Seen from a point on its axis at distance d, a 2a x 2b rectangle subtends
    4 asin(a b / sqrt((a^2 + d^2)(b^2 + d^2))): every sample of the quad emitter (two triangles,
    each drawn in proportion to its own solid angle) has pdf 1 / that, as has every direction
    toward it; by area (switched off) the pdf varies as d^2 / cos."""
    c = tracer.compile_scene(_scene([QUAD]))
    omega = 4 * math.asin(1 / math.sqrt((1 + 4) * (1 + 4)))
    wi, pdf, L, _ = light_probe(c, (0, 0, 0), 5000, seed=8)
    np.testing.assert_allclose(pdf, 1 / omega, rtol=1e-9)
    # the sampled points are on the quad: rays toward them meet it at z = 2
    t = tracer.intersect(c, np.zeros((len(wi), 3)), wi)["t"]
    np.testing.assert_allclose(wi[:, 2] * t, 2.0, rtol=1e-6)
    assert np.abs(wi[:, :2] * t[:, None]).max() <= 1 + 1e-9
    _, pdf_area, _, _ = light_probe(tracer.compile_scene(_scene([QUAD]), estimator_off=("solid_angle",)), (0, 0, 0), 5000)
    assert np.ptp(pdf_area) > 0.5 * pdf_area.mean()


def _solid_angle(p, a, b, c):
    """Van Oosterom and Strackee's solid angle of triangle a b c seen from p."""
    x, y, z = (np.subtract(v, p) / np.linalg.norm(np.subtract(v, p)) for v in (a, b, c))
    return 2 * math.atan2(abs(np.dot(x, np.cross(y, z))), 1 + np.dot(x, y) + np.dot(y, z) + np.dot(z, x))


@pytest.mark.parametrize("corners", [
    [(-0.5, -1.5, 2), (-0.5, 1, 2), (1.5, 1, 2), (1.5, -1.5, 2)],                    # a rectangle, off P's axis
    [(0, -1, 1.5), (-0.7, -0.3, 2.2), (0.7, 1.1, 2.2), (1.4, 0.4, 1.5)],              # a rectangle, turned
    [(-1, -1, 2), (-0.4, 1, 2), (1.6, 1, 2), (1, -1, 2)],                             # a parallelogram
    [(-1, -1, 2), (-0.5, 1, 2), (0.5, 1, 2), (1, -1, 2)],                             # a trapezoid
])
def test_a_quad_lights_by_its_solid_angle_whatever_its_shape(corners):
    """Rectangles off P's axis and turned, a parallelogram and a trapezoid, each two spherical
    triangles: every sample's pdf is 1 / the solid angle the two subtend at P (Van Oosterom's
    formula, here in numpy), every sampled point lies on the quad, and the directions fit that
    uniform density (chi-square)."""
    quad = _emitter(_quad(corners))
    c = tracer.compile_scene(_scene([quad]))
    omega = _solid_angle(P, corners[0], corners[1], corners[2]) + _solid_angle(P, corners[0], corners[2], corners[3])
    n = 50_000
    wi, pdf, L, _ = light_probe(c, P, n, seed=11)
    assert (pdf > 0).all()
    np.testing.assert_allclose(pdf, 1 / omega, rtol=1e-7)
    t = tracer.intersect(c, np.tile(P, (n, 1)), wi)["t"]
    assert np.isfinite(t).all()
    p, _ = chi2_directions(wi, lambda d: light_probe(c, P, at=d)[3], n, res=(25, 50), ires=64)
    assert p > 0.01 / 4, p


def test_a_quad_far_away_or_seen_edge_on_is_sampled_by_area():
    """Where a facing triangle subtends less than 3e-4 sr the quad falls back to area sampling:
    its pdf then still matches the density the MIS weight uses."""
    c = tracer.compile_scene(_scene([QUAD]))
    for p in ((0.0, 0.0, -200.0), (5.0, 0.0, 1.999)):
        wi, pdf, _, _ = light_probe(c, p, 2000, seed=9)
        ok = pdf > 0
        assert ok.mean() > 0.9
        _, _, _, at = light_probe(c, p, at=wi[ok])
        np.testing.assert_allclose(at, pdf[ok], rtol=1e-6)
        assert np.ptp(pdf[ok]) > 0       # by area: the pdf varies over the quad


def test_sphere_cone_samples_land_on_the_visible_cap():
    """Every sampled point is on the sphere's surface on P's side (its direction's ray from P
    meets the sphere at the sampled distance), for a near sphere and one a thousand times
    farther than it is large."""
    for sphere in (SPHERE_NEAR, SPHERE_FAR):
        c = tracer.compile_scene(_scene([sphere]))
        wi, pdf, L, _ = light_probe(c, P, 2000, seed=3)
        assert (pdf > 0).all() and np.allclose(L, 5.0)
        hits = tracer.intersect(c, np.tile(P, (len(wi), 1)), wi)
        assert np.isfinite(hits["t"]).all()


def test_lights_are_weighed_by_power():
    """Two point lights of intensities 10 and 30 and a quad of radiance 5 and area 4: their
    powers are 4 pi I, 4 pi I and pi A L (the choice by power alone, used beyond
    TR_SPATIAL_LIGHTS lights), uniform with the choice switched off; a constant world is never
    chosen (0) unless that choice is off too."""
    lights = [T.PointLight(position=(0, 0, 3), intensity=10.0), T.PointLight(position=(1, 0, 3), intensity=30.0)]
    s = _scene([QUAD], lights, background=T.ConstantBackground(color=(0.5, 0.5, 0.5)))
    power = np.array([4 * math.pi * 10, 4 * math.pi * 30, math.pi * 4 * 5, 0.0])
    pmf = tracer.compile_scene(s).stats()["light_pmf"]
    np.testing.assert_allclose(pmf, power / power.sum(), rtol=1e-6)
    uniform = tracer.compile_scene(s, estimator_off=("power_selection",)).stats()["light_pmf"]
    np.testing.assert_allclose(uniform, [1 / 3, 1 / 3, 1 / 3, 0.0])
    plain = tracer.compile_scene(s, estimator_off=("power_selection", "constant_world_bsdf")).stats()["light_pmf"]
    np.testing.assert_allclose(plain, [0.25] * 4)
    # the samples follow the choice at the point: the share of delta samples is the point lights'
    c = tracer.compile_scene(s)
    _, pdf, _, _ = light_probe(c, (0, 0, 0), 100_000, seed=4)
    share = (pdf == -1).mean()
    at = _core.light_choice(c.handle, (0.0, 0.0, 0.0))
    expect = at[0] + at[1]
    assert abs(share - expect) < 4 * math.sqrt(expect * (1 - expect) / 1e5)



def test_a_constant_world_is_light_sampled_only_where_it_is_the_only_light():
    """Beside a lamp the constant world takes no share of the choice (BSDF sampling finds it);
    alone it takes all of it (sampled over the sphere and MIS-combined, as Mitsuba does), and its
    samples are the uniform sphere's: pdf 1 / (4 pi) for every direction."""
    world = T.ConstantBackground(color=(0.5, 0.5, 0.5))
    ball = T.Object(shape=T.Sphere(center=(0, 2, 0), radius=1.0), material=T.DiffuseMaterial())
    beside = tracer.compile_scene(_scene([ball], [T.PointLight(position=(0, 0, 3), intensity=10.0)], background=world))
    assert beside.stats()["light_pmf"] == pytest.approx([1.0, 0.0])
    alone = tracer.compile_scene(_scene([ball], [], background=world))
    assert alone.stats()["light_pmf"] == pytest.approx([1.0])
    _, pdf, _, _ = light_probe(alone, (0, 0, 0), 1000, seed=2)
    np.testing.assert_allclose(pdf, 1 / (4 * math.pi), rtol=1e-9)

def test_the_choice_weighs_each_light_at_the_shading_point():
    """Up to TR_SPATIAL_LIGHTS lights the choice at p is proportional to 4 pi times the irradiance
    each light can send p at normal incidence, over max(d^2, r^2): a point light's and a
    sphere's power phi / d^2 (4 pi I; 4 pi L pi r^2), a one-sided planar emitter's 4 phi / d^2
    (4 pi L A: seen face on, all of its area), and 0 for a light that cannot reach p: behind a
    one-sided quad, outside a spot's cone, inside an emitting sphere; with the choice by power
    switched off it is uniform."""
    spot = T.SpotLight(position=(5, 0, 3), look_at=(5, 0, 0), intensity=20.0, cutoff_angle=20.0, beam_width=10.0)
    point = T.PointLight(position=(0, 0, 3), intensity=10.0)
    ball = _emitter(T.Sphere(center=(-3, 0, 0), radius=0.5), radiance=(2.0, 2.0, 2.0))
    s = _scene([QUAD, ball], [point, spot])          # order: point, spot (delta lights), quad, ball
    c = tracer.compile_scene(s)
    pw = c.stats()["light_pmf"]                      # power shares
    p = np.array((0.0, 0.0, 0.0))
    d2 = [9.0, None, None, 9.0]
    w = np.array([pw[0] / 9.0, 0.0,                  # the spot points away from p
                  4 * pw[2] / max(np.sum((p - (0, 0, 2)) ** 2), 2.0), pw[3] / 9.0])
    np.testing.assert_allclose(_core.light_choice(c.handle, tuple(p)), w / w.sum(), rtol=1e-5)
    # above the quad (it emits downward), inside the ball, under the spot
    got = _core.light_choice(c.handle, (0.0, 0.0, 2.5))
    assert got[2] == 0 and got[0] > 0
    assert _core.light_choice(c.handle, (-3.0, 0.1, 0.0))[3] == 0
    assert _core.light_choice(c.handle, (5.0, 0.0, 0.0))[1] > 0
    uniform = tracer.compile_scene(s, estimator_off=("power_selection",))
    np.testing.assert_allclose(_core.light_choice(uniform.handle, tuple(p)), [0.25] * 4)


def test_an_image_world_is_chosen_by_its_power():
    """By power (environment_share off) an image environment's probability is pi R^2 times its
    radiance integrated over the sphere (R the bounding sphere's radius of the scene's objects)
    against a point light's 4 pi I: a uniform map of value v integrates to 4 pi v.  With the
    share on, the map takes half."""
    img = np.full((16, 32, 3), 0.25, np.float32)
    ball = T.Object(shape=T.Sphere(center=(0, 0, 0), radius=2.0), material=T.DiffuseMaterial())
    s = _scene([ball], [T.PointLight(position=(0, 0, 5), intensity=3.0)],
               background=T.EnvmapBackground(pixels=img))
    pmf = tracer.compile_scene(s, estimator_off=("environment_share",)).stats()["light_pmf"]
    R = math.sqrt(3) * 2.0      # half the diagonal of the ball's bounding box
    env, point = math.pi * R * R * 4 * math.pi * 0.25, 4 * math.pi * 3.0
    # (the table's midpoint rule over 16 rows of sin theta is 0.3 % off the integral)
    np.testing.assert_allclose(pmf, [point / (env + point), env / (env + point)], rtol=5e-3)
    np.testing.assert_allclose(tracer.compile_scene(s).stats()["light_pmf"], [0.5, 0.5], rtol=1e-12)


def test_an_image_world_and_a_lamp_are_weighed_by_the_irradiance_they_send():
    """The estimate the choice weighs a light by at a point: for a uniform image world of radiance
    v and a point light of intensity I at distance d, the irradiances they send a surface, pi v
    against I / d^2 (with environment_share off; on, the map takes half and the estimate shares
    the rest among the other lights)."""
    img = np.full((16, 32, 3), 0.25, np.float32)
    ball = T.Object(shape=T.Sphere(center=(0, 0, 0), radius=2.0), material=T.DiffuseMaterial())
    s = _scene([ball], [T.PointLight(position=(0, 0, 5), intensity=3.0)], background=T.EnvmapBackground(pixels=img))
    c = tracer.compile_scene(s, estimator_off=("environment_share",))
    point, env = _core.light_choice(c.handle, (0.0, 0.0, 2.0))        # 3 m below the lamp
    expect = (3.0 / 9.0) / (math.pi * 0.25)
    assert point / env == pytest.approx(expect, rel=5e-3)             # (the table's 0.3 %)


# a scene where every choice matters: a Principled cube and floor under a small sphere light, a
# quad light and a point light, in a grey world
def _choices_scene(spp):
    cube = G.quads([[(-0.5, -0.5, 0.5), (0.5, -0.5, 0.5), (0.5, 0.5, 0.5), (-0.5, 0.5, 0.5)],
                    [(-0.5, -0.5, -0.5), (0.5, -0.5, -0.5), (0.5, -0.5, 0.5), (-0.5, -0.5, 0.5)],
                    [(0.5, -0.5, -0.5), (0.5, 0.5, -0.5), (0.5, 0.5, 0.5), (0.5, -0.5, 0.5)]])
    floor = G.quads([[(-5, -5, -0.5), (5, -5, -0.5), (5, 5, -0.5), (-5, 5, -0.5)]])
    pr = T.PrincipledMaterial(base_color=(0.8, 0.8, 0.8), roughness=0.5)
    objects = [T.Object(shape=T.Mesh(data=cube, smooth=False), material=pr),
               T.Object(shape=T.Mesh(data=floor, smooth=False), material=T.RoughConductorMaterial(alpha=0.3)),
               _emitter(T.Sphere(center=(1.5, -1.0, 2.0), radius=0.1), radiance=(800.0, 800.0, 800.0)),
               _emitter(_quad([(-2, -1, 2.5), (-2, 0, 2.5), (-1, 0, 2.5), (-1, -1, 2.5)]), radiance=(3.0, 3.0, 3.0))]
    return T.Scene(camera=T.PerspectiveCamera(position=(2.5, -4, 2), look_at=(0, 0, 0), fov=40), objects=objects,
                   lights=[T.PointLight(position=(-1, 2, 2), intensity=2.0)],
                   background=T.ConstantBackground(color=(0.05, 0.05, 0.05)),
                   render=T.RenderSettings(width=24, height=16, spp=spp, integrator="path", max_depth=5))


@pytest.mark.parametrize("off", [tuple(ESTIMATOR_CHOICES)] +
                         [(name,) for name in ESTIMATOR_CHOICES])
def test_each_estimator_choice_switched_off_keeps_the_image(off):
    """Every choice is unbiased: the image with it switched off (and with all of them off)
    agrees with the default's within noise, block by block and in the image's mean: Welch's
    t-test on eight independent renders of each (their block means), at 1 % over the blocks
    and the mean together (Sidak).  The renders' variances come from the renders themselves,
    hence Student's t with Welch-Satterthwaite's degrees of freedom rather than a normal z."""
    s = _choices_scene(64)
    on, alt = tracer.compile_scene(s), tracer.compile_scene(s, estimator_off=off)
    k = 8
    p, alpha = same_blocks([tracer.render(on, seed=i).image for i in range(k)],
                           [tracer.render(alt, seed=100 + i).image for i in range(k)])
    assert p > alpha, (off, p, alpha)


def test_the_choices_reduce_the_noise_of_a_small_sphere_light_in_a_grey_world():
    """What the choices are for: the factory-scene situation (a small, bright sphere light and a
    dim constant world over Principled surfaces) is at least 3x less noisy per sample with them
    than with all of them off (measured here about 6x), over independent renders."""
    s = _choices_scene(16)
    on = tracer.compile_scene(s)
    off = tracer.compile_scene(s, estimator_off=tuple(ESTIMATOR_CHOICES))
    def variance(c):
        imgs = np.stack([tracer.render(c, seed=k).image[..., :3] for k in range(6)])
        return imgs.var(0, ddof=1).mean()
    assert variance(off) > 3 * variance(on)


@pytest.mark.parametrize("distribution, bound", [("ggx", 1 + 1e-9), ("beckmann", 1.0035)])
def test_visible_normal_sampling_bounds_the_weight_of_a_white_rough_conductor(distribution, bound):
    """With the visible normals a white conductor's sample weight f cos / pdf is G1(wi, m)
    alone, never above 1 (Beckmann: its G1 is Walter's fit, within 0.35 % of the exact one that
    normalises the visible normals, so up to 1.0035); drawn from D cos (switched off) it is
    F G1 G1 (wo.m) / (cos_o cos_m) and exceeds 1 at grazing views."""
    m = T.RoughConductorMaterial(alpha=0.5, eta=(0, 0, 0), k=(1, 1, 1), distribution=distribution)
    wo = (math.sin(1.3), 0.0, math.cos(1.3))
    _, w, pdf, _, _ = bsdf_probe(m, wo, 20000, seed=5)
    assert w[pdf > 0].max() <= bound, w[pdf > 0].max()
    _, w2, pdf2, _, _ = bsdf_probe(m, wo, 20000, seed=5, estimator_off=("visible_normals",))
    assert w2[pdf2 > 0].max() > 1.2


def test_principled_lobes_follow_their_albedo():
    """Blender's default Principled (base 0.8, roughness 0.5, no metal): its specular lobe's albedo
    is a few percent of the diffuse one's, so its samples' weights vary less than with
    Mitsuba's odds (half of the samples to the specular lobe); a metal keeps all of them."""
    m = T.PrincipledMaterial(base_color=(0.8, 0.8, 0.8), roughness=0.5)
    wo = (math.sin(0.5), 0.0, math.cos(0.5))
    _, w, pdf, _, _ = bsdf_probe(m, wo, 50000, seed=6)
    _, w2, pdf2, _, _ = bsdf_probe(m, wo, 50000, seed=6, estimator_off=("lobe_albedo",))
    ok, ok2 = pdf > 0, pdf2 > 0
    # the same albedo (the expectation of the weight), less spread
    assert w[ok, 0].sum() / len(w) == pytest.approx(w2[ok2, 0].sum() / len(w2), rel=0.03)
    assert w[ok, 0].var() < 0.5 * w2[ok2, 0].var()
    # most samples are diffuse now: the cosine lobe's directions are spread, the specular ones
    # bunch around the mirror direction
    mirror = np.array([-wo[0], -wo[1], wo[2]])
    near = lambda wi: (wi @ mirror > 0.95).mean()
    _, _, _, _, _ = bsdf_probe(m, wo, 0)
    wi, _, _, _, _ = bsdf_probe(m, wo, 50000, seed=7)
    wi2, _, _, _, _ = bsdf_probe(m, wo, 50000, seed=7, estimator_off=("lobe_albedo",))
    assert near(wi) < 0.5 * near(wi2)


def test_a_reflecting_surface_chooses_no_light_behind_it():
    """With the shading normal n at p (a surface that only reflects), each bounded light is also
    weighed by cos(max(0, theta - alpha)) (theta between n and the direction to its bounding
    sphere's centre, alpha its angular radius): a light wholly behind the surface gets 0, one
    straddling the horizon a share, one in front its full weight; facing_lights off: n ignored."""
    point_below = T.PointLight(position=(0, 0, -3), intensity=10.0)
    point_side = T.PointLight(position=(3, 0, 3), intensity=10.0)
    ball = _emitter(T.Sphere(center=(2.0, 0, 0.5), radius=1.0), radiance=(2.0, 2.0, 2.0))   # straddles z = 0
    s = _scene([ball], [point_below, point_side])
    c = tracer.compile_scene(s)
    p, n = (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    free = np.array(_core.light_choice(c.handle, p))
    bound = np.array(_core.light_choice(c.handle, p, n))
    d = np.array((2.0, 0.0, 0.5))
    theta, alpha = np.arccos(d[2] / np.linalg.norm(d)), np.arcsin(1.0 / np.linalg.norm(d))
    w = free * np.array([0.0, np.cos(np.pi / 4), np.cos(max(0.0, theta - alpha))])
    np.testing.assert_allclose(bound, w / w.sum(), rtol=1e-6)
    off = tracer.compile_scene(s, estimator_off=("facing_lights",))
    np.testing.assert_allclose(_core.light_choice(off.handle, p, n), free, rtol=1e-12)


def test_light_sampling_with_the_facing_bound_matches_its_pdf():
    """The chi-square recipe of test_light_sampling_matches_its_pdf with a shading normal: the
    samples' pdfs are the densities tr_area_pdf gives with the same normal, and fit them."""
    c = tracer.compile_scene(_scene(LIGHT_SETS["sphere, quad and disk, by power at P"]))
    nrm = tuple(np.array((0.6, 0.0, 0.8)))
    n = 100_000
    u = np.random.default_rng(5).random((n, 3))
    wi, pdf, L = np.empty((n, 3)), np.empty(n), np.empty((n, 3))
    _core.light_probe(c.handle, P, u, wi, pdf, L, np.zeros((0, 3)), np.empty(0), nrm)
    ok = pdf > 0
    assert ok.mean() > 0.99 and (wi[ok] @ np.array(nrm) > -0.999).all()

    def density(d):
        d = np.ascontiguousarray(d, float)
        out = np.empty(len(d))
        _core.light_probe(c.handle, P, np.zeros((0, 3)), np.empty((0, 3)), np.empty(0), np.empty((0, 3)), d, out, nrm)
        return out
    np.testing.assert_allclose(density(wi[ok][:5000]), pdf[ok][:5000], rtol=1e-6)
    # the bound changed the choice here: the aside sphere, below the normal's horizon, lost its share
    free = np.array(_core.light_choice(c.handle, P))
    assert not np.allclose(np.array(_core.light_choice(c.handle, P, nrm)), free)
    p, _ = chi2_directions(wi[ok], density, n, res=(25, 50), ires=64)
    assert p > 0.01, p


# a tangent-space normal map of two normals, one tilted 53 degrees: light from below the true
# normal's horizon can reach the tilted facets' side, which the bound must take from the mapped frame
TILTED = T.NormalMapMaterial(normal_map=T.CheckerTexture(color0=(0.5, 0.5, 1.0), color1=(0.9, 0.5, 0.8),
                                                         scale=(8.0, 8.0)),
                             material=T.DiffuseMaterial(reflectance=(0.7, 0.7, 0.7)))


@pytest.mark.parametrize("floor_material", [T.DiffuseMaterial(reflectance=(0.7, 0.7, 0.7)), TILTED],
                         ids=["diffuse", "normal-mapped"])
def test_the_facing_bound_keeps_a_floor_under_a_big_lamp_unbiased(floor_material):
    """A floor under a large emitting quad, with a bright point light beneath it: on the floor the
    bound gives the quad every light sample, and the emission that BSDF samples find must be
    weighed with that same choice (the normal carried to the next hit, path.c's mis_n).  The
    floor's mean with the bound on and off agrees (Welch's t on eight renders each)."""
    from scipy import stats
    floor = T.Object(shape=_quad([(-3, -3, 0), (3, -3, 0), (3, 3, 0), (-3, 3, 0)]), material=floor_material)
    lamp = _emitter(_quad([(-1.5, -1.5, 1), (-1.5, 1.5, 1), (1.5, 1.5, 1), (1.5, -1.5, 1)]), radiance=(4.0, 4.0, 4.0))
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, -0.2, 0.9), look_at=(0, 0, 0), fov=60),
                objects=[floor, lamp], lights=[T.PointLight(position=(0, 0, -1), intensity=400.0)],
                background=T.ConstantBackground(color=(0, 0, 0)),
                render=T.RenderSettings(width=16, height=16, spp=32, integrator="path", max_depth=2))
    on, off = tracer.compile_scene(s), tracer.compile_scene(s, estimator_off=("facing_lights",))
    a = [float(tracer.render(on, seed=i).image.mean()) for i in range(8)]
    b = [float(tracer.render(off, seed=50 + i).image.mean()) for i in range(8)]
    assert stats.ttest_ind(a, b, equal_var=False).pvalue > 0.01, (np.mean(a), np.mean(b))
    assert np.std(a) < np.std(b)      # and the bound removes noise: no samples wasted on the lamp below


def _sky(w=64, h=32):
    """A map with a bright spot and a dim rest, smooth over a few texels (the chi-square test's
    midpoint integration of its piecewise-constant density stays accurate)."""
    y, x = np.mgrid[0:h, 0:w]
    spot = 30.0 * np.exp(-((x - w / 3) ** 2 + (y - h / 4) ** 2) / (2 * 3.0 ** 2))
    return (0.1 + spot[..., None] * np.array((1.0, 0.8, 0.6))).astype(np.float32)


def _with_sky(objects=(), lights=()):
    return _scene(objects, lights, background=T.EnvmapBackground(pixels=_sky(), layout="mitsuba"))


def test_an_environment_map_takes_half_of_the_light_choice():
    """With an environment map and other lights, the map is chosen with probability 1/2 at every
    point and for every facing normal, and the other lights share the other half in the ratio the
    choice by importance gives them; environment_share off: the map by its power."""
    lights = [T.PointLight(position=(0, 0, 3), intensity=50.0)]
    on = tracer.compile_scene(_with_sky([QUAD, SPHERE_ASIDE], lights))
    off = tracer.compile_scene(_with_sky([QUAD, SPHERE_ASIDE], lights), estimator_off=("environment_share",))
    for p, n in [(P, None), (P, (0.0, 0.0, 1.0)), ((2.0, 1.0, -1.0), (0.6, 0.0, 0.8))]:
        args = (p,) if n is None else (p, n)
        a, b = np.array(_core.light_choice(on.handle, *args)), np.array(_core.light_choice(off.handle, *args))
        assert a[-1] == pytest.approx(0.5, abs=1e-12) and a.sum() == pytest.approx(1.0, abs=1e-12)
        assert not b[-1] == pytest.approx(0.5, abs=0.05)      # by power the map's share is another
        np.testing.assert_allclose(a[:-1] / a[:-1].sum(), b[:-1] / b[:-1].sum(), rtol=1e-9)
    alone = tracer.compile_scene(_with_sky())                  # the map alone: all of the choice
    assert _core.light_choice(alone.handle, P) == pytest.approx([1.0])


def test_light_sampling_with_an_environment_map_matches_its_pdf():
    """The chi-square recipe of test_light_sampling_matches_its_pdf with a map beside a quad: the
    map's half of the choice is in both the samples' pdfs and the density the MIS weights use.
    The map lies behind the quad too: there the samples' density is the quad's (what an emission
    hit is weighed with) plus the map's half times its own density (samples the quad hides)."""
    c = tracer.compile_scene(_with_sky([QUAD]))
    n = 100_000
    wi, pdf, _, _ = light_probe(c, P, n, seed=3)
    ok = pdf > 0
    assert ok.mean() > 0.99

    def behind_quad(d):                      # the quad: z = 2, |x|, |y| <= 1, seen from P
        t = (2.0 - P[2]) / np.where(d[:, 2] > 0, d[:, 2], np.inf)
        x, y = P[0] + t * d[:, 0], P[1] + t * d[:, 1]
        return (d[:, 2] > 0) & (np.abs(x) <= 1) & (np.abs(y) <= 1)

    def map_pdf(d):
        out = np.empty(len(d))
        _core.envmap_probe(c.handle, np.zeros((0, 2)), np.empty((0, 3)), np.empty(0), np.ascontiguousarray(d), out)
        return out

    def density(d):
        return light_probe(c, P, at=d)[3] + np.where(behind_quad(d), 0.5 * map_pdf(d), 0.0)

    clear = ok & ~behind_quad(wi)
    _, _, _, at = light_probe(c, P, at=wi[clear][:5000])
    np.testing.assert_allclose(at, pdf[clear][:5000], rtol=1e-6)
    assert (behind_quad(wi[ok]) & (pdf[ok] > 0)).mean() > 0.1     # the quad's own samples are tested too
    p, _ = chi2_directions(wi[ok], density, n, res=(25, 50), ires=64)
    assert p > 0.01, p


def test_the_environment_share_keeps_the_image_unbiased():
    """A diffuse floor under a map, a lamp and a point light: the mean of eight renders with the
    map's half share and with the choice by power agree (Welch's t)."""
    from scipy import stats
    floor = T.Object(shape=_quad([(-3, -3, 0), (3, -3, 0), (3, 3, 0), (-3, 3, 0)]),
                     material=T.DiffuseMaterial(reflectance=(0.7, 0.7, 0.7)))
    lamp = _emitter(_quad([(-0.5, -0.5, 1.5), (-0.5, 0.5, 1.5), (0.5, 0.5, 1.5), (0.5, -0.5, 1.5)]),
                    radiance=(4.0, 4.0, 4.0))
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, -2.5, 1.5), look_at=(0, 0, 0), fov=60),
                objects=[floor, lamp], lights=[T.PointLight(position=(1, 0, 1), intensity=5.0)],
                background=T.EnvmapBackground(pixels=_sky(), layout="mitsuba"),
                render=T.RenderSettings(width=16, height=16, spp=32, integrator="path", max_depth=3))
    on, off = tracer.compile_scene(s), tracer.compile_scene(s, estimator_off=("environment_share",))
    a = [float(tracer.render(on, seed=i).image.mean()) for i in range(8)]
    b = [float(tracer.render(off, seed=50 + i).image.mean()) for i in range(8)]
    assert stats.ttest_ind(a, b, equal_var=False).pvalue > 0.01, (np.mean(a), np.mean(b))
