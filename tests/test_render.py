"""Sampling: determinism across threads and tiles, exact merging of sample ranges, AOVs, cancel."""
from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

import tracer
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G


@pytest.fixture(scope="module")
def cornell():
    return tracer.compile_scene(tracer.builtin("cornell"))


def test_image_independent_of_thread_count_and_tiles(cornell):
    a = tracer.render(cornell, width=64, height=48, spp=8, threads=1, tile_size=64)
    b = tracer.render(cornell, width=64, height=48, spp=8, threads=2, tile_size=7)
    assert np.array_equal(a.image, b.image)
    assert np.array_equal(a.m2, b.m2)


def test_seed_changes_the_noise_not_the_mean(cornell):
    a = tracer.render(cornell, width=32, height=32, spp=16, seed=1)
    b = tracer.render(cornell, width=32, height=32, spp=16, seed=2)
    assert not np.array_equal(a.image, b.image)
    # the two image means agree within their combined standard errors
    se = np.sqrt(a.variance_of_mean.sum() + b.variance_of_mean.sum()) / a.image.size
    assert abs(a.image.mean() - b.image.mean()) < 5 * se


def test_sample_ranges_merge_exactly(cornell):
    full = tracer.render(cornell, width=40, height=30, spp=12, aovs=["depth", "normal", "object"])
    parts = [tracer.render(cornell, width=40, height=30, spp=12, sample_range=rng, aovs=["depth", "normal", "object"])
             for rng in [(0, 5), (5, 6), (6, 12)]]
    m1 = tracer.merge(tracer.merge(parts[0], parts[1]), parts[2])
    m2 = tracer.merge(parts[2], tracer.merge(parts[1], parts[0]))   # order-independent
    for m in (m1, m2):
        assert m.samples == 12 and m.sample_range == (0, 12)
        assert np.allclose(m.image, full.image, rtol=1e-5, atol=1e-7)
        assert np.allclose(m.m2, full.m2, rtol=1e-4, atol=1e-7)
        assert np.array_equal(m.aovs["depth"], full.aovs["depth"])
        assert np.array_equal(m.aovs["object"], full.aovs["object"])
        assert np.allclose(m.aovs["normal"], full.aovs["normal"], atol=1e-6)


@pytest.mark.parametrize("sampler,lo,hi", [("independent", 0.75, 1.3), ("stratified", 0.05, 1.0)])
def test_variance_estimate_against_spread_between_seeds(sampler, lo, hi):
    # independent samples: the reported variance of the mean predicts the spread of
    # independent renders; stratified samples: it is an upper bound
    s = tracer.compile_scene(tracer.builtin("rect"))
    imgs, vars_ = [], []
    for seed in range(12):
        r = tracer.render(s, width=24, height=18, spp=16, seed=seed, sampler=sampler)
        imgs.append(r.image)
        vars_.append(r.variance_of_mean)
    ratio = np.var(np.array(imgs), axis=0, ddof=1).mean() / np.mean(vars_)
    assert lo < ratio < hi, ratio


def test_aovs_depth_normal_albedo_object():
    red = T.PhongMaterial(color=(1, 0, 0), diffuse=0.5)
    s = T.Scene(camera=T.OrthographicCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), size=2.0),
                objects=[T.Object(shape=T.Plane(point=(0, 0, 0)), material="default"),
                         T.Object(shape=T.Sphere(center=(1, 0, 1), radius=0.8), material=red)],
                render=T.RenderSettings(width=8, height=8, spp=4))
    r = tracer.render(s, aovs=("depth", "normal", "albedo", "object"))
    d, n, a, o = (r.aovs[k] for k in ("depth", "normal", "albedo", "object"))
    assert np.allclose(d[0, 0], 5.0) and np.allclose(n[0, 0], (0, 0, 1)) and o[0, 0] == 0
    assert np.allclose(a[0, 0], 0.8)          # default material: colour 0.8, kd 1
    # pixel (row 4, col 6) covers x in [1, 1.5], y in [-0.5, 0] (the view is 4 wide): all of it on the
    # sphere (its farthest corner 0.71 from the centre, the radius 0.8), so every sample's albedo is the
    # sphere's
    assert o[4, 6] == 1 and d[4, 6] < 4.5 and np.allclose(a[4, 6], (0.5, 0, 0))


def test_cancel_stops_within_100_ms():
    s = tracer.compile_scene(tracer.builtin("cornell"))
    ev = threading.Event()
    out = {}

    def run():
        out["r"] = tracer.render(s, width=512, height=512, spp=256, cancel_event=ev)
        out["t"] = time.perf_counter()
    th = threading.Thread(target=run)
    th.start()
    time.sleep(0.3)
    t_set = time.perf_counter()
    ev.set()
    th.join(10)
    assert not th.is_alive()
    assert out["r"].cancelled
    assert out["t"] - t_set < 0.1, out["t"] - t_set


def test_progress_reaches_one():
    seen = []
    tracer.render(tracer.builtin("card"), width=64, height=64, spp=1, progress=seen.append)
    assert seen and seen[-1] == 1.0 and all(b >= a for a, b in zip(seen, seen[1:]))


def test_bad_render_arguments_are_clear_errors():
    s = tracer.builtin("card")
    with pytest.raises(ValueError, match="spp"):
        tracer.render(s, spp=0)
    with pytest.raises(ValueError, match="AOV"):
        tracer.render(s, spp=1, width=4, height=4, aovs=["nope"])
    with pytest.raises(ValueError, match="sample_range"):
        tracer.render(s, spp=4, width=4, height=4, sample_range=(3, 9))
    with pytest.raises(ValueError, match="physically based material"):
        tracer.render(s, integrator="path", width=4, height=4)
    # each call is refused, not only the first (render remembers only the compiled scenes that passed)
    c = tracer.compile_scene(s)
    for _ in range(2):
        with pytest.raises(ValueError, match="physically based material"):
            tracer.render(c, integrator="path", width=4, height=4)


def test_objects_hidden_from_the_camera_still_shadow_emit_and_reflect():
    """camera_visible=False (Blender's lights): camera rays pass through the object, and it still
    casts its shadow, lights the scene and shows in a mirror.  An emitting quad hangs between the
    camera and a diffuse floor: hidden, the floor shows through where the quad was, lit by the quad;
    a second, visible quad's shadow on the floor is unchanged by hiding the first."""
    floor = G.quads([[(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)]])
    light = G.quads([[(-0.5, -0.5, 1), (-0.5, 0.5, 1), (0.5, 0.5, 1), (0.5, -0.5, 1)]])   # faces down
    def scene(hidden: bool):
        return T.Scene(camera=T.OrthographicCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), size=1.0),
                       objects=[T.Object(shape=T.Mesh(data=floor, smooth=False), material=T.DiffuseMaterial(reflectance=(0.5,) * 3)),
                                T.Object(shape=T.Mesh(data=light, smooth=False), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                                         emitter=T.AreaEmitter(radiance=(3, 3, 3)), camera_visible=not hidden)],
                       render=T.RenderSettings(width=8, height=8, spp=256, integrator="path", max_depth=3, seed=2))
    seen, hidden = tracer.render(scene(False)).image, tracer.render(scene(True)).image
    centre = (slice(2, 6), slice(2, 6))                 # the pixels the quad covers (view [-1, 1]^2)
    assert seen[centre].max() < 1e-6                     # seen: the quad's dark back
    assert hidden[centre].min() > 0.1                    # hidden: the floor under it, lit by it
    assert hidden[centre].mean() > hidden.mean()         # ... brightest right under the light
    r = tracer.intersect(tracer.compile_scene(scene(True)), np.array([[0.0, 0, 5]]), np.array([[0.0, 0, -1]]))
    assert r["object"][0] == 1 and r["t"][0] == pytest.approx(4.0)   # the query API still hits it
    for integ in ("whitted", "raycast"):
        s = scene(True)
        s.objects[1].material = s.objects[0].material = T.PhongMaterial(color=(0.5, 0.5, 0.5))
        s.objects[1].emitter = None
        s.lights = [T.PointLight(position=(0, 0, 3), intensity=5.0)]
        s.render.integrator, s.render.spp = integ, 1
        img = tracer.render(s).image
        assert img[0, 0].min() > 0.0                     # outside the shadow: lit
        if integ == "whitted":
            assert img[centre].max() == 0.0              # the hidden quad still casts its shadow
        else:
            assert img[centre].min() > 0.0               # ray casting has no shadows


def test_transparent_lights_emit_and_let_everything_through():
    """AreaEmitter(transparent=True), Blender's lights as Cycles treats them: a ray collects the
    light's emission (its front only) and goes on through it; it casts no shadow.  A transparent
    emitting quad hangs between the camera and a floor lit by a point light above both: seen by
    the camera (whitted, facing up, away from the floor) it adds exactly its radiance to the floor
    behind it, which is lit exactly as without the quad (no shadow); facing the floor, the camera
    sees no emission from its back and the floor is lit by the point light and by it."""
    floor = G.quads([[(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)]])
    up = G.quads([[(-0.5, -0.5, 1), (0.5, -0.5, 1), (0.5, 0.5, 1), (-0.5, 0.5, 1)]])     # faces the camera
    down = G.quads([[(-0.5, -0.5, 1), (-0.5, 0.5, 1), (0.5, 0.5, 1), (0.5, -0.5, 1)]])   # faces the floor
    def render(quad, integrator="whitted"):
        objects = [T.Object(shape=T.Mesh(data=floor, smooth=False), material=T.DiffuseMaterial(reflectance=(0.5,) * 3))]
        if quad is not None:
            objects.append(T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                                    emitter=T.AreaEmitter(radiance=(2, 2, 2), transparent=True)))
        s = T.Scene(camera=T.OrthographicCamera(position=(0, 0, 5), look_at=(0, 0, 0), up=(0, 1, 0), size=1.0),
                    objects=objects, lights=[T.PointLight(position=(0, 0, 3), intensity=5.0)],
                    render=T.RenderSettings(width=8, height=8, spp=1, integrator=integrator, max_depth=2))
        return tracer.render(s).image
    bare, lit_up, lit_down = render(None), render(up), render(down)
    centre = (slice(2, 6), slice(2, 6))
    assert bare[centre].min() > 0.0
    np.testing.assert_allclose(lit_up[centre], bare[centre] + 2.0, rtol=1e-6)   # emission + the floor behind
    assert (lit_down[centre] > bare[centre] * 1.5).all()                       # lit by it too, not shadowed
    np.testing.assert_allclose(lit_up[0, 0], bare[0, 0], rtol=1e-6)
    # shadow rays ignore it; the query API still reports it
    sc = tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Mesh(data=down, smooth=False),
                                                        emitter=T.AreaEmitter(radiance=(1, 1, 1), transparent=True),
                                                        material=T.DiffuseMaterial())]))
    o, d = np.array([[0.0, 0, 3]]), np.array([[0.0, 0, -1]])
    assert not tracer.occluded(sc, o, d)[0] and tracer.intersect(sc, o, d)["t"][0] == pytest.approx(2.0)


def test_a_sun_with_an_angle_casts_soft_shadows_with_the_same_irradiance():
    """DirectionalLight(angle) is a distant disk: a surface facing it gets the same irradiance
    as from the delta light, and a plank's shadow gets a penumbra: straight under the plank's
    edge half the disk is hidden (half the light), where the delta light gives all or nothing."""
    floor = G.quads([[(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)]])
    plank = G.quads([[(-4, -4, 1), (0, -4, 1), (0, 4, 1), (-4, 4, 1)]])       # x < 0, one metre up
    def render(angle):
        s = T.Scene(camera=T.OrthographicCamera(position=(0, 0, 0.5), look_at=(0, 0, 0), up=(0, 1, 0), size=0.4),
                    objects=[T.Object(shape=T.Mesh(data=floor, smooth=False), material=T.DiffuseMaterial(reflectance=(0.5,) * 3)),
                             T.Object(shape=T.Mesh(data=plank, smooth=False), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                                      camera_visible=False)],
                    lights=[T.DirectionalLight(direction=(0, 0, -1), irradiance=2.0, angle=angle)],
                    render=T.RenderSettings(width=8, height=1, spp=4096, integrator="path", max_depth=2, seed=3))
        return tracer.render(s).image[0, :, 0]
    full = 0.5 / math.pi * 2.0
    hard, soft = render(0.0), render(20.0)
    np.testing.assert_allclose(hard[4:], full, rtol=1e-6)            # x > 0: lit
    assert hard[:4].max() == 0.0                                      # x < 0: in the shadow
    np.testing.assert_allclose(soft[3:5].mean(), 0.5 * full, rtol=0.05)   # at the edge: half the disk
    assert soft[0] < soft[3] < soft[4] < soft[7]                      # a ramp across the edge
    np.testing.assert_allclose(soft[7], full, rtol=0.02)


@pytest.mark.parametrize("count,subcount", [(1, 1), (2, 1), (7, 1), (12, 1), (16, 1), (64, 1), (100, 1), (16, 4),
                                            (3, 5)])
def test_the_stratified_pattern_has_one_sample_per_cell_and_per_strip(count, subcount):
    """A pixel's count x subcount points of one dimension pair (rng.h): one in each cell of the
    nx x ny grid, and one in each of the N vertical and N horizontal strips of width 1/N
    (correlated multi-jittered: N-rooks in both 1-D projections), all in [0, 1)."""
    from tracer import _core
    n = count * subcount
    nx = max(d for d in range(1, int(math.isqrt(n)) + 1) if n % d == 0)
    ny = n // nx
    for pixel, dim in ((0, 0), (5, 1), (1234, 66), (99, 0x40000001)):
        p = np.array(_core.stratified_2d(count, subcount, dim, pixel, 3))
        assert p.shape == (n, 2) and (p >= 0).all() and (p < 1).all()
        cells = {(int(u * nx), int(v * ny)) for u, v in p}
        assert len(cells) == n
        assert sorted(np.floor(p[:, 0] * n).astype(int)) == list(range(n))
        assert sorted(np.floor(p[:, 1] * n).astype(int)) == list(range(n))


def test_the_stratified_pattern_is_uniform_sample_by_sample_and_differs_between_pixels_and_dimensions():
    """Each sample's point, over many pixels, is uniform on the square (so every estimate stays
    unbiased), and the patterns of two pixels or two dimensions are not the same arrangement."""
    from tracer import _core
    pts = np.array([_core.stratified_2d(16, 1, 2, pixel, 0)[5] for pixel in range(4000)])
    hist = np.histogram2d(pts[:, 0], pts[:, 1], bins=4, range=[[0, 1], [0, 1]])[0]
    chi2 = float(((hist - 250.0) ** 2 / 250.0).sum())          # 15 degrees of freedom
    assert chi2 < 37.7, chi2                                   # p = 0.001
    a, b, c = (np.array(_core.stratified_2d(16, 1, d, px, 0)) for d, px in ((2, 7), (2, 8), (3, 7)))
    cell = lambda p: [int(u * 4) + 4 * int(v * 4) for u, v in p]
    assert cell(a) != cell(b) and cell(a) != cell(c)


def test_whitted_light_samples_on_physically_based_surfaces_are_stratified():
    """Whitted's direct light at physically based surfaces (tr_direct_pbr) draws its emitter
    samples from the stratified pattern: under a constant sky the error at 64 spp is a fraction
    of the independent sampler's, and the mean is the same."""
    from validation.run import point_light_scene
    s = point_light_scene()
    s.background = T.ConstantBackground(color=(0.3, 0.35, 0.4))
    w, h = 32, 24
    ref = np.mean([tracer.render(s, width=w, height=h, spp=2048, seed=100 + k, sampler="independent",
                                 integrator="whitted").image for k in range(2)], 0).astype(float)

    def rel(sampler):
        errs = [np.mean((tracer.render(s, width=w, height=h, spp=64, seed=k, sampler=sampler,
                                       integrator="whitted").image - ref) ** 2 / (ref + 0.01) ** 2) for k in range(4)]
        return float(np.mean(errs))
    strat, ind = rel("stratified"), rel("independent")
    assert strat < 0.5 * ind, (strat, ind)
    mean = tracer.render(s, width=w, height=h, spp=1024, seed=9, integrator="whitted").image.mean()
    assert abs(mean / ref.mean() - 1) < 0.005


def test_stratified_light_and_bsdf_samples_lower_the_error_and_keep_the_mean():
    """The path tracer's light and BSDF samples (and the choices of light and lobe) of the first
    bounces are stratified over a pixel's
    samples (integrators/path.c): on a diffuse scene lit by a point light and a sky the error at 64 spp is
    well below the independent sampler's, and both converge to the same image (the independent
    sampler draws exactly the numbers it did before the change)."""
    from validation.run import point_light_scene
    s = point_light_scene()
    s.background = T.ConstantBackground(color=(0.3, 0.35, 0.4))      # two emitters: the choice too
    w, h = 32, 24
    ref = np.mean([tracer.render(s, width=w, height=h, spp=2048, seed=100 + k, sampler="independent").image
                   for k in range(2)], 0).astype(float)

    def rel(sampler):
        errs = [np.mean((tracer.render(s, width=w, height=h, spp=64, seed=k, sampler=sampler).image - ref) ** 2
                        / (ref + 0.01) ** 2) for k in range(4)]
        return float(np.mean(errs))
    strat, ind = rel("stratified"), rel("independent")
    assert strat < 0.7 * ind, (strat, ind)
    mean = tracer.render(s, width=w, height=h, spp=1024, seed=9).image.mean()
    assert abs(mean / ref.mean() - 1) < 0.005


@pytest.mark.parametrize("integrator", ["path", "whitted", "raycast"])
def test_film_transparent_hides_the_background_from_camera_rays_only(integrator):
    """film_transparent: a camera ray that escapes sees no background (black, alpha 0); every
    pixel whose camera rays all meet the sphere is the same bits as without it (the background
    still lights it: the same paths, the same numbers); the alpha AOV is the fraction of a
    pixel's camera rays that meet a surface (1 inside the sphere, 0 outside, between at its edge)."""
    pbr = integrator == "path"
    s = T.Scene(camera=T.PerspectiveCamera(position=(0, -4, 0), look_at=(0, 0, 0), fov=40),
                objects=[T.Object(shape=T.Sphere(radius=1.0),
                                  material=T.DiffuseMaterial(reflectance=(0.6, 0.6, 0.6)) if pbr else T.PhongMaterial())],
                lights=[] if pbr else [T.PointLight(position=(2, -3, 2), intensity=20.0)],
                background=T.ConstantBackground(color=(0.5, 0.6, 0.7)),
                render=T.RenderSettings(width=24, height=16, spp=16, integrator=integrator, max_depth=4))
    plain = tracer.render(s, aovs=("alpha",))
    s.render.film_transparent = True
    clear = tracer.render(s, aovs=("alpha",))
    a = clear.aovs["alpha"]
    np.testing.assert_array_equal(a, plain.aovs["alpha"])           # alpha does not depend on the flag
    assert a.min() == 0.0 and a.max() == 1.0 and ((a > 0) & (a < 1)).any()
    assert (clear.image[a == 0] == 0).all() and (plain.image[a == 0] > 0.4).all()
    np.testing.assert_array_equal(clear.image[a == 1], plain.image[a == 1])
    if pbr:
        assert clear.image[a == 1].mean() > 0.2                      # lit by the world it no longer shows


def test_the_emission_and_environment_aovs_hold_what_the_camera_sees_directly():
    """The emission AOV (Blender's Emit pass) is the emission camera rays collect at their first
    hit, the environment AOV (the Env pass) the background they see: a black emitting quad on the
    left half shows its radiance in both the image and the emission AOV and nothing in the
    environment's, the sky on the right the reverse, and a diffuse ball in front of both (lit, so the
    image is not black there) has neither; the two sum to the image wherever nothing is reflected."""
    import tracer
    from tracer.builtin_scenes import geometry as G
    quad = T.Object(shape=T.Mesh(data=G.quads([[(-3, 2, -3), (0, 2, -3), (0, 2, 3), (-3, 2, 3)]]), smooth=False),
                    material=T.DiffuseMaterial(reflectance=(0, 0, 0)), emitter=T.AreaEmitter(radiance=(3.0, 2.0, 1.0)))
    ball = T.Object(shape=T.Sphere(center=(0.0, 0.5, 0.0), radius=0.4), material=T.DiffuseMaterial(reflectance=(0.6,) * 3))
    s = T.Scene(camera=T.OrthographicCamera(position=(0, -2, 0), look_at=(0, 0, 0), up=(0, 0, 1), size=1.0),
                objects=[quad, ball], background=T.ConstantBackground(color=(0.2, 0.3, 0.4)),
                render=T.RenderSettings(width=16, height=16, spp=16, integrator="path", pixel_filter="box"))
    r = tracer.render(s, aovs=("emission", "environment", "object"))
    e, v, o = r.aovs["emission"], r.aovs["environment"], r.aovs["object"]
    left, right = (slice(2, 5), slice(0, 3)), (slice(2, 5), slice(13, 16))
    assert np.allclose(e[left], (3, 2, 1)) and np.allclose(v[left], 0) and np.allclose(r.image[left], (3, 2, 1))
    assert np.allclose(v[right], (0.2, 0.3, 0.4)) and np.allclose(e[right], 0)
    on_ball = o == 1
    near = on_ball | np.roll(on_ball, 1, 0) | np.roll(on_ball, -1, 0) | np.roll(on_ball, 1, 1) | np.roll(on_ball, -1, 1)
    inside = on_ball & np.roll(on_ball, 1, 0) & np.roll(on_ball, -1, 0) & np.roll(on_ball, 1, 1) & np.roll(on_ball, -1, 1)
    assert inside.sum() >= 4 and np.allclose(e[inside], 0) and np.allclose(v[inside], 0) and r.image[inside].min() > 0
    np.testing.assert_allclose(r.image[~near], (e + v)[~near], atol=1e-5)


def _materials_scene(base=(0.8, 0.8, 0.8), roughness=0.5, checker=(0.9, 0.1, 0.1), x=0.0, extra=False):
    cube = G.quads([[(-0.5, -0.5, 0.5), (0.5, -0.5, 0.5), (0.5, 0.5, 0.5), (-0.5, 0.5, 0.5)],
                    [(-0.5, -0.5, -0.5), (0.5, -0.5, -0.5), (0.5, -0.5, 0.5), (-0.5, -0.5, 0.5)]])
    floor = G.quads([[(-5, -5, -0.5), (5, -5, -0.5), (5, 5, -0.5), (-5, 5, -0.5)]])
    objects = [T.Object(shape=T.Mesh(data=cube, smooth=False), transform=(1, 0, 0, x, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1),
                        material=T.PrincipledMaterial(base_color=base, roughness=roughness)),
               T.Object(shape=T.Mesh(data=floor, smooth=False),
                        material=T.DiffuseMaterial(reflectance=T.CheckerTexture(color0=checker, color1=(0.2, 0.2, 0.2)))),
               T.Object(shape=T.Sphere(center=(1.5, -1.0, 2.0), radius=0.2), material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                        emitter=T.AreaEmitter(radiance=(80.0, 80.0, 80.0)))]
    if extra:
        objects.append(T.Object(shape=T.Sphere(center=(-1.5, 0.0, 0.0), radius=0.3), material=T.RoughConductorMaterial(alpha=0.2)))
    return T.Scene(camera=T.PerspectiveCamera(position=(2.5, -4, 2), look_at=(0, 0, 0), fov=40), objects=objects,
                   lights=[T.PointLight(position=(-1, 2, 2), intensity=2.0)],
                   background=T.ConstantBackground(color=(0.05, 0.05, 0.05)),
                   render=T.RenderSettings(width=24, height=16, spp=4, integrator="path", max_depth=4))


def test_a_material_edit_compiles_over_the_old_geometry_and_renders_the_same():
    """compile_materials: a scene that differs in its materials and textures alone (a colour, a
    roughness, a checker's colour) is compiled over the base's geometry (no BVH built) and renders
    to the bit what compile_scene's full build renders; it keeps the base's C scene alive (the base
    dropped, a chain of edits still renders, holding the scene that owns the geometry alone); a moved object or an added one needs the full build
    (None)."""
    import gc
    import sys
    from tracer.render import compile_materials
    base = tracer.compile_scene(_materials_scene())
    before = tracer.render(base, seed=3).image
    edited = _materials_scene(base=(0.1, 0.6, 0.9), roughness=0.2, checker=(0.1, 0.9, 0.1))
    fast = compile_materials(base, edited)
    assert fast is not None and fast.geometry == base.geometry and fast.hash != base.hash
    full = tracer.compile_scene(edited)
    assert fast.hash == full.hash
    np.testing.assert_array_equal(tracer.render(fast, seed=3).image, tracer.render(full, seed=3).image)
    assert not np.array_equal(tracer.render(fast, seed=3).image, before)
    np.testing.assert_array_equal(tracer.render(base, seed=3).image, before)        # the base is untouched
    refs = sys.getrefcount(base.handle), sys.getrefcount(fast.handle)
    again = compile_materials(fast, _materials_scene(roughness=0.9))
    # an edit of an edit holds the scene that owns the geometry, not the one in between
    assert (sys.getrefcount(base.handle), sys.getrefcount(fast.handle)) == (refs[0] + 1, refs[1])
    del base, fast
    gc.collect()
    np.testing.assert_array_equal(tracer.render(again, seed=3).image,
                                  tracer.render(tracer.compile_scene(_materials_scene(roughness=0.9)), seed=3).image)
    assert compile_materials(again, _materials_scene(x=0.3)) is None
    assert compile_materials(again, _materials_scene(extra=True)) is None
