"""Self-intersection of spawned rays (surface acne) on the surfaces where the hit point's own error
bound, not the floor relative to |p|, is what keeps a shadow ray off its surface: a marched height
field (the march's residual), a sphere of radius 1e6 (the rounding of its centre and radius, seen near
the origin where |p| is small), a large triangle far from the origin (its vertices' rounding, in the
world mesh and in its own space).  Each scene is lit by a directional light that no visible point can
be shadowed from (a convex or planar surface, or a field whose slopes are all below the light's
elevation), so every pixel on the surface is lit and its value is known from its normal: a pixel darker
than that is acne.  tracer/csrc/core.h, tr_offset_origin, says how the offset is formed."""
import math

import numpy as np
import pytest

import tracer
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G
from validation.bench_marching import eye_rays

ELEVATION = 30.0  # degrees: above every slope of the height field below (tan 30 deg = 0.58 > 0.3)


def _light_dir(elev_deg: float) -> np.ndarray:
    e = math.radians(elev_deg)
    return np.array([0.0, math.cos(e), -math.sin(e)])  # the direction the light travels


def _acne(scene: T.Scene, light: np.ndarray, flatten=True) -> tuple[int, int]:
    """(acne pixels, lit surface pixels): a Lambertian Phong surface (no ambient, no specular) under one
    directional light; at 1 spp each pixel's value and its normal AOV come from the same camera ray, so
    the expected value is k max(0, n . -light) with k the one constant of the scene (the median of
    value / cos over the lit pixels).  A pixel darker than half that is acne.  Left out: pixels whose
    normal is within 3 degrees of the light's horizon (a pixel's footprint straddles the terminator) or
    of the camera's (a marcher's near miss of a ridge is a hit on its far slope, seen from behind)."""
    res = tracer.render(tracer.compile_scene(scene, flatten=flatten), aovs=("normal",))
    img, n = res.image[..., 0], res.aovs["normal"]
    h, w = img.shape
    cos = n @ -light
    _, d = eye_rays(scene.camera, w, h)   # the core's own camera rays through the pixel centres
    facing = np.einsum("yxk,yxk->yx", n, -d.reshape(h, w, 3))
    lit = (np.linalg.norm(n, axis=-1) > 0.5) & (cos > 0.05) & (facing > 0.05)
    k = float(np.median(img[lit] / cos[lit]))
    assert k > 0.1, "the lit pixels are black: the test's light is wrong"
    acne = lit & (img < 0.5 * k * cos)
    return int(acne.sum()), int(lit.sum())


def _scene(shape, camera, light, transform=None, size=(64, 48)):
    place = {} if transform is None else {"transform": transform}
    return T.Scene(camera=camera,
                   objects=[T.Object(shape=shape, material=T.PhongMaterial(color=(1, 1, 1), diffuse=1.0, ambient=0.0,
                                                                          specular=(0, 0, 0)), **place)],
                   lights=[T.DirectionalLight(direction=tuple(light), irradiance=1.0)],
                   render=T.RenderSettings(width=size[0], height=size[1], spp=1, max_depth=1))


@pytest.mark.parametrize("method", ["fixed", "adaptive", "safe"])
def test_no_acne_on_a_marched_height_field(method):
    # slopes at most height * frequency = 0.3, below the light's tan(30 deg): nothing can shadow anything
    field = T.Heightfield(size=(40.0, 40.0), function="sines", height=0.3, frequency=1.0, method=method,
                          delt=0.02)
    cam = T.PerspectiveCamera(position=(0.0, -19.0, 1.5), look_at=(0.0, 0.0, 0.0), fov=50.0)
    light = _light_dir(ELEVATION)
    acne, lit = _acne(_scene(field, cam, light), light)
    assert lit > 1000
    assert acne == 0, f"{acne} of {lit} lit pixels of the height field ({method}) shadowed by itself"


def test_no_acne_on_a_sphere_of_radius_1e6():
    # the camera sees the top of the sphere near the origin, where |p| is ~1 and the hit's error bound
    # (1e-15 of the centre's 1e6) is what lifts a shadow ray off the surface
    r = 1e6
    cam = T.PerspectiveCamera(position=(0.0, -4.0, 3.0), look_at=(0.0, 0.0, 0.0), fov=60.0)
    light = _light_dir(5.0)
    acne, lit = _acne(_scene(T.Sphere(center=(0.0, 0.0, -r), radius=r), cam, light), light)
    assert lit > 1000
    assert acne == 0, f"{acne} of {lit} lit pixels of the big sphere shadowed by itself"


@pytest.mark.parametrize("flatten", [True, False])
@pytest.mark.parametrize("where", ["far", "spanning"])
def test_no_acne_on_a_large_triangle(where, flatten):
    # far: a quad 1e5 across whose centre is 1e6 from the origin, placed there by a transform;
    # spanning: a tilted quad 2e6 across about the origin, seen near the origin, where |p| is ~1 and the
    # rounding of its 1e6 vertices (the hit's error bound) is what lifts a shadow ray off it.
    # flatten=False: in its own space; True: in the world mesh where the precision rule lets it.
    # Seen from 2 m above, light at 5 degrees.
    half, c = (5e4, np.array([1e6, 1e6, 0.0])) if where == "far" else (1e6, np.zeros(3))
    z = lambda x, y: 0.25 * x / half + 0.15 * y / half  # tilted: no coordinate plane rounds exactly
    quad = G.quads([[(x, y, z(x, y)) for x, y in ((-half, -half), (half, -half), (half, half), (-half, half))]])
    m = (1, 0, 0, c[0], 0, 1, 0, c[1], 0, 0, 1, c[2], 0, 0, 0, 1)
    cam = T.PerspectiveCamera(position=tuple(c + (3.0, -7.0, 2.0)), look_at=tuple(c + (0.0, 0.0, 0.0)), fov=60.0)
    light = _light_dir(5.0)
    acne, lit = _acne(_scene(T.Mesh(data=quad), cam, light, transform=m), light, flatten=flatten)
    assert lit > 1000
    assert acne == 0, f"{acne} of {lit} lit pixels of the {where} quad shadowed by itself"
