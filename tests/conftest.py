"""Shared helpers: tiny scenes built in code."""
from __future__ import annotations

import numpy as np
import pytest

import tracer
from tracer.scene import types as T


def scene_of(*objects: T.Object, lights=(), materials=None, **kw) -> T.Scene:
    return T.Scene(objects=list(objects), lights=list(lights), materials=materials or {}, **kw)


def hit(scene, o, d, tmin=0.0, tmax=np.inf):
    r = tracer.intersect(scene, np.array([o], float), np.array([d], float), tmin, tmax)
    return {k: v[0] for k, v in r.items()}


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
