"""Malformed arrays handed to the C core are rejected before C reads them."""
from __future__ import annotations

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.scene import types as T
from tracer.scene.pack import pack_scene


def base_args():
    s = T.Scene(objects=[T.Object(shape=T.Mesh(data=T.TriangleMesh(
        positions=np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0)], np.float32), faces=np.array([(0, 1, 2)], np.uint32))))])
    return list(pack_scene(s).args())


def test_good_arrays_build():
    assert _core.stats(_core.scene(*base_args()))["triangles"] == 1


@pytest.mark.parametrize("mangle,kind,match", [
    (lambda a: a[1].__setitem__(0, (a[1][0][0].astype(np.float64), *a[1][0][1:])), TypeError, "mesh positions"),
    (lambda a: a[1].__setitem__(0, (a[1][0][0], a[1][0][1].astype(np.float32), *a[1][0][2:])), TypeError, "mesh faces"),
    (lambda a: a[1].__setitem__(0, (a[1][0][0], np.array([(0, 1, 7)], np.uint32), None, None)), ValueError, "refers to vertex 7"),
    (lambda a: a[1].__setitem__(0, (np.zeros(7, np.float32), *a[1][0][1:])), ValueError, "whole rows"),
    (lambda a: a[1].__setitem__(0, (np.asfortranarray(np.zeros((3, 3), np.float32))[::2], *a[1][0][1:])), TypeError, "contiguous"),
    (lambda a: a.__setitem__(0, a[0][:, :10].copy()), ValueError, "objects"),
    (lambda a: a[0].__setitem__((0, 1), 99), ValueError, "material"),
    (lambda a: a[0].__setitem__((0, 2), 5), ValueError, "mesh"),
    (lambda a: a[0].__setitem__((0, 0), 42), ValueError, "shape type"),
    (lambda a: a[2].__setitem__((0, 1), -3), ValueError, "texture"),
    (lambda a: a.__setitem__(8, [(np.array([[999, 0]], np.int32), np.zeros(4), np.zeros(18))]), ValueError, "sdf"),
    (lambda a: a.__setitem__(8, [(np.array([[1, 0]], np.float32), np.zeros(4), np.zeros(18))]), TypeError, "sdf ops"),
    (lambda a: a.__setitem__(9, [(None, np.zeros(26))]), ValueError, "heightfield"),
    (lambda a: a.__setitem__(4, [(np.zeros((2, 2, 3), np.float32), 1000, 1000)]), ValueError, "image pixels"),
    (lambda a: a.__setitem__(6, np.zeros(3)), ValueError, "background"),
])
def test_malformed_scene_arrays_are_rejected(mangle, kind, match):
    a = base_args()
    a[1] = list(a[1])
    mangle(a)
    with pytest.raises(kind, match=match):
        _core.scene(*a)


def test_render_and_query_buffers_are_checked():
    c = tracer.compile_scene(tracer.builtin("point"))
    from tracer.scene.pack import K_CAMERA
    cam = np.zeros(K_CAMERA)
    small = np.zeros((2, 2, _core.FILM_CHANNELS))
    flag = np.zeros(1, np.int32)
    with pytest.raises(ValueError, match="film"):
        _core.render_tile(c.handle, cam, 4, 4, 0, 0, 4, 4, 1, 0, 1, 0, 1, 1, 0.0, small, None, None, None, None, flag)
    with pytest.raises(TypeError, match="film"):       # the film's sums are doubles
        _core.render_tile(c.handle, cam, 2, 2, 0, 0, 2, 2, 1, 0, 1, 0, 1, 1, 0.0, small.astype(np.float32), None,
                          None, None, None, flag)
    with pytest.raises(TypeError, match="cancel"):
        _core.render_tile(c.handle, cam, 2, 2, 0, 0, 2, 2, 1, 0, 1, 0, 1, 1, 0.0, small, None, None, None, None,
                          np.zeros(1, np.float32))
    with pytest.raises(ValueError, match="bad tile"):
        _core.render_tile(c.handle, cam, 2, 2, 0, 0, 3, 2, 1, 0, 1, 0, 1, 1, 0.0, small, None, None, None, None, flag)
    with pytest.raises(ValueError, match="mask"):     # a pass's mask must cover the image
        _core.render_tile(c.handle, cam, 2, 2, 0, 0, 2, 2, 1, 0, 1, 0, 1, 1, 0.0, small, None, None, None, None,
                          flag, 1, (0, 0, 0.0, 0.0, 0.0), np.ones(3, np.uint8))
    for bad in ((7, 1, 1.0, 0.0, 0.0), (1, 1, 0.0, 0.0, 0.0), (2, 1, 0.0, -1.0, 0.0), (1, 1, 40.0, 0.0, 0.0),
                (3, 1, 0.0, float("nan"), 0.0)):    # unknown kind, no radius, no stddev, too wide, NaN
        with pytest.raises(ValueError, match="pixel filter"):
            _core.render_tile(c.handle, cam, 2, 2, 0, 0, 2, 2, 1, 0, 1, 0, 1, 1, 0.0, small, None, None, None, None,
                              flag, 1, bad)
    with pytest.raises(TypeError, match="writable"):
        ro = np.zeros((2, 2, _core.FILM_CHANNELS))
        ro.setflags(write=False)
        _core.render_tile(c.handle, cam, 2, 2, 0, 0, 2, 2, 1, 0, 1, 0, 1, 1, 0.0, ro, None, None, None, None, flag)
    with pytest.raises(ValueError, match="directions"):
        tracer.intersect(c, np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(TypeError, match="compiled scene"):
        _core.stats(object())


def test_absurd_requests_get_clear_errors():
    s = tracer.builtin("point")
    with pytest.raises(ValueError, match="GiB"):
        tracer.render(s, width=30000, height=30000, spp=1)
    with pytest.raises(ValueError, match="max_depth"):
        tracer.render(s, max_depth=100000, width=4, height=4)
    from tracer.scene import SceneError, scene_from_dict
    with pytest.raises(SceneError, match="render.spp: must be <="):
        scene_from_dict({"format": "tracer-scene", "version": 1, "render": {"spp": 10 ** 12}})
    with pytest.raises(SceneError, match=r"intensity: must be <= 1e\+30"):
        scene_from_dict({"format": "tracer-scene", "version": 1, "lights": [{"type": "point", "intensity": 1e300}]})
