"""Absorbing interiors (the scene format's Object.interior, tracer/csrc/integrators/path.c): light
crossing an object's inside keeps exp(-sigma_a t) of itself over a length t there (Beer-Lambert).
Checked analytically on paths (through an index-matched glass ball and through a ball whose surface
is a fully transparent mask), on shadow rays (a floor lit through such a ball), and against Cycles'
Volume Absorption in tests/test_addon.py."""
import math

import numpy as np
import pytest

import tracer
from tracer.builtin_scenes import geometry as G
from tracer.scene import types as T
from tracer.scene.errors import SceneError

SIGMA = (0.5, 1.0, 0.0)
CLEAR = T.MaskMaterial(opacity=0.0, material=T.DiffuseMaterial())


@pytest.mark.parametrize("surface", ["index-matched glass", "transparent mask"])
def test_a_path_through_an_interior_keeps_exp_minus_sigma_t(surface):
    """An orthographic ray through the centre of a unit ball before a white sky crosses 2 m of it:
    exp(-2 sigma_a) of the sky per channel (a channel of sigma 0 keeps all)."""
    mat = T.DielectricMaterial(int_ior=1.0) if surface == "index-matched glass" else CLEAR
    s = T.Scene(camera=T.OrthographicCamera(position=(0, -5, 0), look_at=(0, 0, 0), up=(0, 0, 1), size=0.01),
                objects=[T.Object(shape=T.Sphere(radius=1.0), material=mat, interior=T.AbsorbingMedium(sigma_a=SIGMA))],
                background=T.ConstantBackground(color=(1, 1, 1)),
                render=T.RenderSettings(width=4, height=4, spp=4, integrator="path", max_depth=8, pixel_filter="box"))
    got = tracer.render(s).image[..., :3].mean(axis=(0, 1))
    np.testing.assert_allclose(got, np.exp(-2 * np.array(SIGMA)), rtol=1e-4)
    plain = tracer.render(T.Scene(**{**s.__dict__, "objects": [T.Object(shape=T.Sphere(radius=1.0), material=mat)]}))
    np.testing.assert_allclose(plain.image[..., :3].mean(axis=(0, 1)), 1.0, rtol=1e-6)      # no interior: clear


def test_a_shadow_ray_through_an_interior_keeps_exp_minus_sigma_t():
    """A point light 4 m above a floor, a clear ball of absorbing interior (radius 1) on the way: the
    floor under it gets exp(-2 sigma_a) of the light it gets without the ball (transparent shadows
    count the interior the shadow ray crosses)."""
    floor = T.Object(shape=T.Mesh(data=G.quads([[(-5, -5, 0), (5, -5, 0), (5, 5, 0), (-5, 5, 0)]]), smooth=False),
                     material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)))
    ball = T.Object(shape=T.Sphere(center=(0, 0, 2), radius=1.0), material=CLEAR, interior=T.AbsorbingMedium(sigma_a=SIGMA))
    cam = T.OrthographicCamera(position=(0, 0, 0.5), look_at=(0, 0, 0), up=(0, 1, 0), size=0.01)

    def floor_light(objects):
        s = T.Scene(camera=cam, objects=objects, lights=[T.PointLight(position=(0, 0, 4), intensity=10.0)],
                    background=T.ConstantBackground(color=(0, 0, 0)),
                    render=T.RenderSettings(width=2, height=2, spp=4, integrator="path", max_depth=2, pixel_filter="box",
                                            transparent_shadows=True))
        return tracer.render(s).image[..., :3].mean(axis=(0, 1))
    bare = floor_light([floor])
    np.testing.assert_allclose(bare, 0.5 / math.pi * 10 / 16, rtol=1e-3)
    np.testing.assert_allclose(floor_light([floor, ball]), bare * np.exp(-2 * np.array(SIGMA)), rtol=1e-3)


def test_a_negative_absorption_is_refused():
    s = T.Scene(objects=[T.Object(shape=T.Sphere(), interior=T.AbsorbingMedium(sigma_a=(1, -1, 0)))])
    with pytest.raises(SceneError, match=r"objects\[0\]\.interior\.sigma_a\[1\]"):
        tracer.compile_scene(s)
