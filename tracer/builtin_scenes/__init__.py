"""Built-in scenes: `tracer scenes` lists them, `tracer render NAME` renders one.

card      the lecture's business-card ray tracer (Kensler's card, the seed's bit pattern)
cornell   a Cornell box (the Cornell data's geometry, in metres, Z up) with an area light
knot      mesh-heavy: a 250k-triangle torus knot over a checker floor (knot-1m: 1M triangles)
point, spot, directional, rect, sphere, envmap
          one scene per light type, the same objects each time
mirrors   two facing mirrors (the recursion-depth test scene)
glass     refraction with exact Fresnel and total internal reflection
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..scene import types as T
from . import geometry as G

_REGISTRY: dict[str, tuple[Callable[[], T.Scene], str]] = {}


def _scene(name: str, doc: str):
    def deco(fn):
        _REGISTRY[name] = (fn, doc)
        return fn
    return deco


def builtin_names() -> list[tuple[str, str]]:
    return [(k, v[1]) for k, v in _REGISTRY.items()]


def builtin(name: str) -> T.Scene:
    if name not in _REGISTRY:
        raise KeyError(f"no built-in scene named {name!r} (have: {', '.join(_REGISTRY)})")
    s = _REGISTRY[name][0]()
    s.name = name
    return s


# --------------------------------------------------------------------------- the business card

# The seed's bit pattern: row j (z = j + 4) has a sphere at x = k where bit k is set.
CARD_G = (133022, 133266, 133266, 133022, 254096, 131216, 131984, 131072, 258048)
CARD_FOV = math.degrees(2 * math.atan(256 * 0.002))  # half width 0.512 at unit distance


@_scene("card", "the lecture's business-card ray tracer (soft shadows, depth of field, reflections)")
def card() -> T.Scene:
    eye = (17.0, 16.0, 8.0)
    g = (-6.0, -16.0, 0.0)
    floor = T.PhongMaterial(color=T.CheckerTexture(color0=(3.0, 3.0, 3.0), color1=(3.0, 1.0, 1.0),
                                                   scale=(0.2, 0.2)),
                            ambient=0.1, diffuse=0.2)
    ball = T.PhongMaterial(color=(0.0, 0.0, 0.0), diffuse=0.0, specular=(1.0, 1.0, 1.0), shininess=99.0,
                           reflectivity=(0.5, 0.5, 0.5))
    objects = [T.Object(name="floor", shape=T.Plane(point=(0, 0, 0), normal=(0, 0, 1)), material="floor")]
    for j, row in enumerate(CARD_G):
        for k in range(19):
            if row & (1 << k):
                objects.append(T.Object(name=f"ball_{k}_{j}", shape=T.Sphere(center=(k, 0, j + 4), radius=1.0),
                                        material="ball"))
    return T.Scene(
        camera=T.PerspectiveCamera(position=eye, look_at=tuple(e + d for e, d in zip(eye, g)), up=(0, 0, 1),
                                   fov=CARD_FOV, fov_axis="x", aperture_radius=99 * 0.002 / 2,
                                   aperture_shape="square", focus_distance=16.0),
        render=T.RenderSettings(width=512, height=512, spp=64, integrator="whitted", max_depth=64,
                                min_contribution=0.0),
        background=T.SkyBackground(color=(0.7, 0.6, 1.0), exponent=4.0),
        ambient=(1.0, 1.0, 1.0),
        materials={"floor": floor, "ball": ball},
        objects=objects,
        lights=[T.RectLight(corner=(9, 9, 16), edge_u=(1, 0, 0), edge_v=(0, 1, 0), intensity=1.0,
                            falloff="none", samples=1)],
    )


# --------------------------------------------------------------------------- Cornell box

def _mm(*p: float) -> tuple[float, float, float]:
    # Cornell data: millimetres, y up, the camera looking along +z, so +x points to the
    # camera's left (the red wall).  Ours: metres, Z up, right-handed; mirroring x keeps
    # the red wall on the left when the camera looks along +y.
    x, y, z = p
    return ((556.0 - x) / 1000.0, z / 1000.0, y / 1000.0)


@_scene("cornell", "a Cornell box with a rectangular area light and soft shadows")
def cornell() -> T.Scene:
    W, D, H = 556.0, 559.2, 548.8
    white = T.PhongMaterial(color=(0.73, 0.73, 0.73), ambient=1.0)
    red = T.PhongMaterial(color=(0.63, 0.065, 0.05), ambient=1.0)
    green = T.PhongMaterial(color=(0.14, 0.45, 0.091), ambient=1.0)
    walls = {
        "floor": ([_mm(0, 0, 0), _mm(W, 0, 0), _mm(W, 0, D), _mm(0, 0, D)], "white"),
        "ceiling": ([_mm(0, H, 0), _mm(0, H, D), _mm(W, H, D), _mm(W, H, 0)], "white"),
        "back": ([_mm(0, 0, D), _mm(W, 0, D), _mm(W, H, D), _mm(0, H, D)], "white"),
        "left": ([_mm(W, 0, 0), _mm(W, H, 0), _mm(W, H, D), _mm(W, 0, D)], "red"),
        "right": ([_mm(0, 0, 0), _mm(0, 0, D), _mm(0, H, D), _mm(0, H, 0)], "green"),
    }
    objects = [T.Object(name=n, shape=T.Mesh(data=G.quads([q]), smooth=False), material=m)
               for n, (q, m) in walls.items()]
    short = [(130, 65), (82, 225), (240, 272), (290, 114)]
    tall = [(423, 247), (265, 296), (314, 456), (472, 406)]
    for name, top, h in (("short_block", short, 165.0), ("tall_block", tall, 330.0)):
        poly = [((556.0 - x) / 1000.0, z / 1000.0) for x, z in top]
        if _signed_area(poly) < 0:
            poly = poly[::-1]
        objects.append(T.Object(name=name, shape=T.Mesh(data=G.prism(poly, 0.0, h / 1000.0), smooth=False),
                                material="white"))
    # the visible lamp: an emissive quad at the ceiling; the light itself sits just below it
    lamp = T.PhongMaterial(color=(0, 0, 0), diffuse=0.0, emission=(1.0, 1.0, 1.0))
    lx0, lx1, lz0, lz1 = 213.0, 343.0, 227.0, 332.0
    objects.append(T.Object(name="lamp", material=lamp, shape=T.Mesh(smooth=False, data=G.quads(
        [[_mm(lx0, H - 0.1, lz0), _mm(lx1, H - 0.1, lz0), _mm(lx1, H - 0.1, lz1), _mm(lx0, H - 0.1, lz1)]]))))
    return T.Scene(
        camera=T.PerspectiveCamera(position=_mm(278, 273, -800), look_at=_mm(278, 273, 0), up=(0, 0, 1),
                                   fov=math.degrees(2 * math.atan(0.0125 / 0.035)), fov_axis="y"),
        render=T.RenderSettings(width=512, height=512, spp=64, integrator="whitted", max_depth=4),
        background=T.ConstantBackground(color=(0, 0, 0)),
        ambient=(0.06, 0.06, 0.06),
        materials={"white": white, "red": red, "green": green},
        objects=objects,
        lights=[T.RectLight(corner=_mm(lx1, H - 0.5, lz0), edge_u=(0.13, 0, 0), edge_v=(0, 0.105, 0),
                            color=(1.0, 0.85, 0.65), intensity=0.28, samples=2)],
    )


def _signed_area(poly: list[tuple[float, float]]) -> float:
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1]))


# --------------------------------------------------------------------------- mesh-heavy

def _knot_scene(n_triangles: int) -> T.Scene:
    knot = G.knot_for_triangles(n_triangles, radius=1.0, tube=0.22)
    gold = T.PhongMaterial(color=(0.9, 0.6, 0.2), specular=(0.6, 0.6, 0.6), shininess=60.0,
                           reflectivity=(0.15, 0.12, 0.08), ambient=1.0)
    floor = T.PhongMaterial(color=T.CheckerTexture(color0=(0.85, 0.85, 0.85), color1=(0.25, 0.25, 0.3),
                                                   scale=(2.0, 2.0)), ambient=1.0)
    return T.Scene(
        camera=T.PerspectiveCamera(position=(0.0, -3.6, 2.0), look_at=(0.0, 0.0, 0.45), fov=45.0),
        render=T.RenderSettings(width=640, height=480, spp=4, integrator="whitted", max_depth=3),
        background=T.SkyBackground(color=(0.55, 0.6, 0.8), exponent=2.0),
        ambient=(0.1, 0.1, 0.12),
        materials={"gold": gold, "floor": floor},
        objects=[T.Object(name="floor", shape=T.Plane(point=(0, 0, -0.45)), material="floor"),
                 T.Object(name="knot", shape=T.Mesh(data=knot, smooth=True), material="gold",
                          transform=(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.45, 0, 0, 0, 1))],
        lights=[T.PointLight(position=(2.0, -2.0, 4.0), intensity=20.0),
                T.PointLight(position=(-3.0, -1.0, 2.0), color=(0.5, 0.6, 1.0), intensity=4.0)],
    )


@_scene("knot", "mesh-heavy: a 250k-triangle torus knot (BVH) over a checker floor")
def knot() -> T.Scene:
    return _knot_scene(250_000)


@_scene("knot-1m", "a 1M-triangle torus knot: the BVH at scale")
def knot_1m() -> T.Scene:
    return _knot_scene(1_000_000)


# --------------------------------------------------------------------------- one scene per light type

def _showcase(lights: list, background: T.Background | None = None, ambient=(0.03, 0.03, 0.03)) -> T.Scene:
    mats = {
        "floor": T.PhongMaterial(color=T.CheckerTexture(color0=(0.8, 0.8, 0.8), color1=(0.3, 0.3, 0.3),
                                                        scale=(1.0, 1.0)), ambient=1.0),
        "red": T.PhongMaterial(color=(0.8, 0.15, 0.1), specular=(0.5, 0.5, 0.5), shininess=40.0, ambient=1.0),
        "blue": T.PhongMaterial(type="blinn_phong", color=(0.15, 0.25, 0.8), specular=(0.8, 0.8, 0.8),
                                shininess=120.0, ambient=1.0),
        "mirror": T.PhongMaterial(color=(0.0, 0.0, 0.0), diffuse=0.0, reflectivity=(0.9, 0.9, 0.9)),
        "white": T.PhongMaterial(color=(0.85, 0.85, 0.8), ambient=1.0),
    }
    objs = [
        T.Object(name="floor", shape=T.Plane(point=(0, 0, 0), normal=(0, 0, 1)), material="floor"),
        T.Object(name="red_ball", shape=T.Sphere(center=(-1.3, 0.3, 0.6), radius=0.6), material="red"),
        T.Object(name="mirror_ball", shape=T.Sphere(center=(0.1, 1.0, 0.7), radius=0.7), material="mirror"),
        T.Object(name="blue_ball", shape=T.Sphere(center=(1.3, 0.1, 0.5), radius=0.5), material="blue"),
        T.Object(name="gem", shape=T.Mesh(data=G.icosphere(1, 0.35), smooth=False), material="white",
                 transform=(1, 0, 0, 0.2, 0, 1, 0, -0.9, 0, 0, 1, 0.35, 0, 0, 0, 1)),
    ]
    return T.Scene(camera=T.PerspectiveCamera(position=(0.0, -5.5, 2.2), look_at=(0.0, 0.3, 0.5), fov=42.0),
                   render=T.RenderSettings(width=480, height=360, spp=16, max_depth=4),
                   background=background or T.ConstantBackground(color=(0.05, 0.05, 0.07)),
                   ambient=ambient, materials=mats, objects=objs, lights=lights)


@_scene("point", "point light (inverse-square falloff, hard shadows)")
def point() -> T.Scene:
    return _showcase([T.PointLight(position=(2.0, -2.5, 4.0), intensity=30.0)])


@_scene("spot", "spot light (Mitsuba's cutoff and linear falloff)")
def spot() -> T.Scene:
    return _showcase([T.SpotLight(position=(0.0, -2.0, 5.0), look_at=(0.0, 0.3, 0.0), cutoff_angle=30.0,
                                  beam_width=20.0, intensity=40.0)])


@_scene("directional", "directional light (irradiance, sharp parallel shadows)")
def directional() -> T.Scene:
    return _showcase([T.DirectionalLight(direction=(-0.4, 0.6, -1.0), irradiance=1.0)])


@_scene("rect", "rectangular area light (soft shadows)")
def rect() -> T.Scene:
    return _showcase([T.RectLight(corner=(0.5, -2.5, 3.5), edge_u=(1.5, 0, 0), edge_v=(0, 1.5, 0), intensity=25.0,
                                  samples=4)])


@_scene("sphere", "spherical area light (soft shadows)")
def sphere() -> T.Scene:
    return _showcase([T.SphereLight(center=(1.5, -2.0, 3.5), radius=0.6, intensity=25.0, samples=4)])


def _sky_image(width: int = 256, height: int = 128) -> np.ndarray:
    """A procedural HDR sky: zenith-to-horizon gradient, darker ground, a bright sun."""
    v = (np.arange(height) + 0.5) / height
    u = (np.arange(width) + 0.5) / width
    elev = (0.5 - v) * np.pi  # row 0 = zenith
    az = (0.5 - u) * 2 * np.pi
    el, a = np.meshgrid(elev, az, indexing="ij")
    d = np.stack([np.cos(el) * np.cos(a), np.cos(el) * np.sin(a), np.sin(el)], -1)
    sky = np.where(el[..., None] > 0,
                   np.array([0.35, 0.55, 1.0]) * (0.4 + 0.6 * np.sin(np.clip(el, 0, None)))[..., None],
                   np.array([0.25, 0.22, 0.2]) * np.ones_like(el)[..., None])
    sun_dir = np.array([np.cos(0.6) * np.cos(-0.8), np.cos(0.6) * np.sin(-0.8), np.sin(0.6)])
    sun = (d @ sun_dir) > np.cos(np.radians(4.0))
    sky[sun] = (40.0, 36.0, 30.0)
    return sky.astype(np.float32)


@_scene("envmap", "image environment map (a procedural HDR sky) seen in reflections and background")
def envmap() -> T.Scene:
    s = _showcase([T.DirectionalLight(direction=(-0.6, 0.5, -0.6), irradiance=0.8)],
                  background=T.EnvmapBackground(file="", pixels=_sky_image(), strength=1.0), ambient=(0.2, 0.22, 0.28))
    return s


# --------------------------------------------------------------------------- test scenes

@_scene("mirrors", "two facing mirrors: the depth and contribution cut-offs")
def mirrors() -> T.Scene:
    mirror = T.PhongMaterial(color=(1.0, 1.0, 1.0), ambient=0.2, diffuse=0.0, reflectivity=(0.8, 0.8, 0.8))
    return T.Scene(
        camera=T.PerspectiveCamera(position=(0.0, -0.9, 0.0), look_at=(0.0, 1.0, 0.0), fov=10.0),
        render=T.RenderSettings(width=64, height=64, spp=1, max_depth=8, min_contribution=0.0),
        ambient=(1.0, 1.0, 1.0),
        materials={"mirror": mirror},
        objects=[T.Object(name="front", shape=T.Plane(point=(0, 1, 0), normal=(0, -1, 0)), material="mirror"),
                 T.Object(name="back", shape=T.Plane(point=(0, -1, 0), normal=(0, 1, 0)), material="mirror")],
    )


@_scene("glass", "a glass sphere (exact Fresnel, total internal reflection) over a checker floor")
def glass() -> T.Scene:
    glass_m = T.PhongMaterial(color=(0, 0, 0), diffuse=0.0, specular=(1, 1, 1), shininess=200.0,
                              transmissivity=(0.95, 0.95, 0.95), ior=1.5, fresnel="exact")
    floor = T.PhongMaterial(color=T.CheckerTexture(color0=(0.9, 0.9, 0.9), color1=(0.1, 0.1, 0.1),
                                                   scale=(2.0, 2.0)), ambient=1.0)
    return T.Scene(
        camera=T.PerspectiveCamera(position=(0.0, -4.0, 1.6), look_at=(0.0, 0.0, 0.7), fov=40.0),
        render=T.RenderSettings(width=480, height=360, spp=16, max_depth=8),
        background=T.SkyBackground(color=(0.6, 0.7, 0.9), exponent=2.0),
        ambient=(0.15, 0.15, 0.15),
        materials={"glass": glass_m, "floor": floor},
        objects=[T.Object(name="floor", shape=T.Plane(point=(0, 0, 0)), material="floor"),
                 T.Object(name="ball", shape=T.Sphere(center=(0, 0, 0.8), radius=0.8), material="glass")],
        lights=[T.PointLight(position=(3.0, -3.0, 5.0), intensity=40.0)],
    )


# --------------------------------------------------------------------------- implicit surfaces

def _sdf_floor_scene(objects, camera, lights=None, size=(640, 400), spp=4, background=None) -> T.Scene:
    floor = T.PhongMaterial(color=T.CheckerTexture(color0=(0.75, 0.75, 0.75), color1=(0.45, 0.45, 0.5),
                                                   scale=(2.0, 2.0)), ambient=1.0)
    return T.Scene(camera=camera,
                   render=T.RenderSettings(width=size[0], height=size[1], spp=spp, max_depth=3),
                   background=background or T.SkyBackground(color=(0.55, 0.62, 0.85), exponent=2.0),
                   ambient=(0.12, 0.12, 0.14), materials={"floor": floor},
                   objects=[T.Object(name="floor", shape=T.Plane(point=(0, 0, 0)), material="floor"), *objects],
                   lights=lights or [T.PointLight(position=(-4.0, -8.0, 10.0), intensity=160.0),
                                     T.PointLight(position=(8.0, -4.0, 4.0), color=(0.6, 0.7, 1.0), intensity=20.0)])


def _hsv(h: float) -> tuple[float, float, float]:
    import colorsys
    return colorsys.hsv_to_rgb(h % 1.0, 0.55, 0.85)


# (label, node) for every primitive and operation, in the gallery's reading order
def sdf_gallery_items() -> list[tuple[str, object]]:
    from .. import sdf as S
    return [
        ("sphere", S.sphere(0.45)),
        ("box", S.box((0.35, 0.35, 0.35))),
        ("round_box", S.round_box((0.3, 0.3, 0.3), 0.1)),
        ("torus", S.torus(0.32, 0.12).rotate((1, 0, 0), 60)),
        ("cone", S.intersection(S.cone(25.0).translate(0, 0, -0.45), S.box((0.45, 0.45, 0.4)))),
        ("plane", S.intersection(S.plane((0.3, -0.4, 1.0), 0.0), S.sphere(0.45))),
        ("capsule", S.capsule((-0.25, 0, -0.25), (0.25, 0, 0.25), 0.16)),
        ("cylinder", S.cylinder(0.3, 0.4)),
        ("capped_cone", S.capped_cone(0.4, 0.4, 0.12)),
        ("ellipsoid", S.ellipsoid((0.45, 0.3, 0.25))),
        ("octahedron", S.octahedron(0.45)),
        ("hex_prism", S.hex_prism(0.3, 0.4).rotate((1, 0, 0), 90)),
        ("union", S.union(S.sphere(0.3).translate(-0.15, 0, 0), S.box((0.22, 0.22, 0.22)).translate(0.2, 0, 0))),
        ("subtraction", S.subtraction(S.box((0.35, 0.35, 0.35)), S.sphere(0.45))),
        ("intersection", S.intersection(S.box((0.35, 0.35, 0.35)), S.sphere(0.45))),
        ("smooth_union", S.smooth_union(S.sphere(0.3).translate(-0.18, 0, 0), S.sphere(0.25).translate(0.22, 0, 0.05), k=0.2)),
        ("smooth_subtraction", S.smooth_subtraction(S.box((0.35, 0.35, 0.35)), S.sphere(0.45), k=0.1)),
        ("smooth_intersection", S.smooth_intersection(S.box((0.35, 0.35, 0.35)), S.sphere(0.45), k=0.1)),
        ("repeat", S.repeat(S.sphere(0.09), (0.25, 0.25, 0.25), (1, 1, 1))),
        ("scale", S.scale(S.torus(0.5, 0.2), 0.7)),
        ("transform", S.box((0.3, 0.15, 0.3)).rotate((0, 0, 1), 35).rotate((1, 0, 0), 25)),
        ("twist", S.twist(S.box((0.3, 0.12, 0.42)), 3.0)),
        ("bend", S.bend(S.box((0.42, 0.12, 0.1)), 1.5)),
        ("displace", S.displace(S.sphere(0.38), 0.04, 14.0)),
    ]


@_scene("sdf_gallery", "every SDF primitive and operation (sphere traced)")
def sdf_gallery() -> T.Scene:
    items = sdf_gallery_items()
    objects = []
    for i, (label, node) in enumerate(items):
        row, col = divmod(i, 6)
        x, y = (col - 2.5) * 1.25, (1.5 - row) * 1.25
        mat = T.PhongMaterial(color=_hsv(i / len(items)), specular=(0.35, 0.35, 0.35), shininess=40.0, ambient=1.0)
        objects.append(T.Object(name=label, shape=T.Sdf(root=node), material=mat,
                                transform=(1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, 0.5, 0, 0, 0, 1)))
    cam = T.PerspectiveCamera(position=(0.0, -7.8, 6.6), look_at=(0.0, -0.3, 0.3), fov=48.0)
    return _sdf_floor_scene(objects, cam, size=(720, 520), spp=4)


@_scene("blend", "smooth union of spheres, like metaballs")
def blend_scene() -> T.Scene:
    from .. import sdf as S
    balls = [S.sphere(r).translate(*c) for r, c in [(0.55, (0, 0, 0)), (0.4, (0.7, 0.2, 0.3)), (0.35, (-0.6, 0.3, 0.45)),
                                                    (0.3, (0.1, -0.5, 0.6)), (0.28, (-0.2, 0.6, -0.3))]]
    node = S.smooth_union(*balls, k=0.35)
    mat = T.PhongMaterial(color=(0.85, 0.3, 0.45), specular=(0.7, 0.7, 0.7), shininess=80.0,
                          reflectivity=(0.12, 0.12, 0.12), ambient=1.0)
    cam = T.PerspectiveCamera(position=(0.0, -3.6, 1.7), look_at=(0.0, 0.0, 0.75), fov=42.0)
    return _sdf_floor_scene([T.Object(name="blob", shape=T.Sdf(root=node), material=mat,
                                      transform=(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.85, 0, 0, 0, 1))],
                            cam, size=(480, 360), spp=8)


@_scene("terrain", "a procedural fBm height field under a sky (ray marched)")
def terrain() -> T.Scene:
    ground = T.PhongMaterial(color=(0.42, 0.5, 0.3), specular=(0.05, 0.05, 0.05), shininess=8.0, ambient=1.0)
    field = T.Heightfield(size=(60.0, 60.0), function="fbm", height=2.2, frequency=0.12, octaves=5, seed=3,
                          method="adaptive", delt=0.04, adaptive=0.01)
    water = T.PhongMaterial(color=(0.05, 0.12, 0.2), diffuse=0.3, specular=(0.6, 0.6, 0.6), shininess=90.0,
                            reflectivity=(0.35, 0.4, 0.45), ambient=1.0)
    return T.Scene(
        camera=T.PerspectiveCamera(position=(0.0, -26.0, 4.0), look_at=(0.0, 0.0, 0.0), fov=55.0),
        render=T.RenderSettings(width=640, height=360, spp=2, max_depth=2),
        background=T.SkyBackground(color=(0.55, 0.65, 0.95), exponent=3.0),
        ambient=(0.2, 0.22, 0.28),
        objects=[T.Object(name="terrain", shape=field, material=ground),
                 T.Object(name="water", shape=T.Plane(point=(0, 0, -1.2)), material=water)],
        lights=[T.DirectionalLight(direction=(-0.5, 0.7, -0.45), color=(1.0, 0.95, 0.85), irradiance=1.2)],
    )


@_scene("twist", "the lecture's twist and cheap bend of a box (Lipschitz-corrected)")
def twist_scene() -> T.Scene:
    from .. import sdf as S
    mat = T.PhongMaterial(color=(0.3, 0.55, 0.85), specular=(0.5, 0.5, 0.5), shininess=50.0, ambient=1.0)
    mat2 = T.PhongMaterial(color=(0.85, 0.55, 0.25), specular=(0.5, 0.5, 0.5), shininess=50.0, ambient=1.0)
    twisted = S.twist(S.box((0.35, 0.2, 0.9)), 2.5)
    bent = S.bend(S.box((0.9, 0.2, 0.15)), 0.9)
    cam = T.PerspectiveCamera(position=(0.0, -4.6, 2.2), look_at=(0.0, 0.0, 0.9), fov=42.0)
    return _sdf_floor_scene([
        T.Object(name="twist", shape=T.Sdf(root=twisted), material=mat,
                 transform=(1, 0, 0, -0.9, 0, 1, 0, 0, 0, 0, 1, 0.92, 0, 0, 0, 1)),
        T.Object(name="bend", shape=T.Sdf(root=bent), material=mat2,
                 transform=(1, 0, 0, 1.0, 0, 1, 0, 0, 0, 0, 1, 0.6, 0, 0, 0, 1)),
    ], cam, size=(480, 360), spp=8)


# --------------------------------------------------------------------------- physically based

@_scene("cornell-pbr", "the Cornell box with physically based materials and an area emitter (path)")
def cornell_pbr() -> T.Scene:
    s = cornell()
    s.materials = {"white": T.DiffuseMaterial(reflectance=(0.73, 0.73, 0.73)),
                   "red": T.DiffuseMaterial(reflectance=(0.63, 0.065, 0.05)),
                   "green": T.DiffuseMaterial(reflectance=(0.14, 0.45, 0.091))}
    lamp = s.objects[-1]
    lamp.material = T.DiffuseMaterial(reflectance=(0.78, 0.78, 0.78))
    # area emitters are one-sided: make the lamp's winding face down, into the box
    pos = lamp.shape.data.positions.copy()
    faces = lamp.shape.data.faces.copy()
    a, b, c = pos[faces[0]].astype(float)
    if np.cross(b - a, c - a)[2] > 0:
        faces = faces[:, ::-1].copy()
    lamp.shape = T.Mesh(data=T.TriangleMesh(positions=pos, faces=faces), smooth=False)
    lamp.emitter = T.AreaEmitter(radiance=(17.0, 12.0, 4.0))
    s.lights = []
    s.ambient = (0.0, 0.0, 0.0)
    s.render = T.RenderSettings(width=256, height=256, spp=64, integrator="path", max_depth=8, rr_depth=5)
    return s


@_scene("materials", "diffuse, mirror, glass and rough metal spheres under a sky and a sun (path)")
def materials_scene() -> T.Scene:
    mats = {"floor": T.DiffuseMaterial(reflectance=(0.6, 0.6, 0.6)),
            "diffuse": T.DiffuseMaterial(reflectance=(0.8, 0.25, 0.2)),
            "mirror": T.ConductorMaterial(),
            "glass": T.DielectricMaterial(int_ior=1.5),
            "gold": T.RoughConductorMaterial(alpha=0.15, eta=(0.143, 0.374, 1.442), k=(3.983, 2.385, 1.603))}
    objs = [T.Object(name="floor", shape=T.Mesh(data=G.quads([[(-6, -6, 0), (6, -6, 0), (6, 6, 0), (-6, 6, 0)]]), smooth=False), material="floor")]
    for i, name in enumerate(["diffuse", "mirror", "glass", "gold"]):
        objs.append(T.Object(name=name, shape=T.Sphere(center=(-1.65 + 1.1 * i, 0, 0.5), radius=0.5), material=name))
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -5, 2), look_at=(0, 0, 0.45), fov=38),
                   render=T.RenderSettings(width=480, height=270, spp=64, integrator="path", max_depth=8),
                   background=T.ConstantBackground(color=(0.5, 0.6, 0.8)), materials=mats, objects=objs,
                   lights=[T.DirectionalLight(direction=(-0.4, 0.5, -0.8), irradiance=2.5)])
