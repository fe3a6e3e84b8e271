"""Build SDF trees conveniently: tracer.sdf.sphere(0.5) | tracer.sdf.box(...) etc.

Every function returns a node of tracer.scene.types (Sd*), so trees built here
are plain scene data: they save to JSON, load back and validate like the rest.
Operators: a | b union, a & b intersection, a - b subtraction.

    from tracer import sdf
    shape = sdf.smooth_union(sdf.sphere(0.5), sdf.box((0.3, 0.3, 0.6)).translate(0.4, 0, 0), k=0.2)
    obj = tracer.Object(shape=tracer.Sdf(root=shape), material="red")
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .scene import types as T

__all__ = ["sphere", "box", "round_box", "torus", "cone", "plane", "capsule", "cylinder", "capped_cone",
           "ellipsoid", "octahedron", "hex_prism", "union", "intersection", "subtraction", "smooth_union",
           "smooth_intersection", "smooth_subtraction", "blend", "transform", "translate", "rotate", "scale",
           "repeat", "twist", "bend", "displace", "evaluate"]


def sphere(radius: float = 0.5): return T.SdSphere(radius=radius)
def box(half_size=(0.5, 0.5, 0.5)): return T.SdBox(half_size=tuple(half_size))
def round_box(half_size=(0.4, 0.4, 0.4), radius: float = 0.1): return T.SdRoundBox(half_size=tuple(half_size), radius=radius)
def torus(major: float = 0.5, minor: float = 0.15): return T.SdTorus(major_radius=major, minor_radius=minor)
def cone(angle: float = 30.0): return T.SdCone(angle=angle)
def plane(normal=(0, 0, 1), offset: float = 0.0): return T.SdPlane(normal=tuple(normal), offset=offset)
def capsule(a=(0, 0, -0.4), b=(0, 0, 0.4), radius: float = 0.2): return T.SdCapsule(a=tuple(a), b=tuple(b), radius=radius)
def cylinder(radius: float = 0.4, half_height: float = 0.5): return T.SdCylinder(radius=radius, half_height=half_height)
def capped_cone(half_height: float = 0.5, r_bottom: float = 0.5, r_top: float = 0.1):
    return T.SdCappedCone(half_height=half_height, radius_bottom=r_bottom, radius_top=r_top)
def ellipsoid(radii=(0.6, 0.4, 0.3)): return T.SdEllipsoid(radii=tuple(radii))
def octahedron(size: float = 0.5): return T.SdOctahedron(size=size)
def hex_prism(radius: float = 0.4, half_length: float = 0.5): return T.SdHexPrism(radius=radius, half_length=half_length)

def union(*nodes): return T.SdUnion(children=list(nodes))
def intersection(*nodes): return T.SdIntersection(children=list(nodes))
def subtraction(base, *cut): return T.SdSubtraction(children=[base, *cut])
def smooth_union(*nodes, k: float = 0.1): return T.SdSmoothUnion(children=list(nodes), k=k)
def smooth_intersection(*nodes, k: float = 0.1): return T.SdSmoothIntersection(children=list(nodes), k=k)
def smooth_subtraction(base, *cut, k: float = 0.1): return T.SdSmoothSubtraction(children=[base, *cut], k=k)
blend = smooth_union  # the lecture's opBlend


def transform(node, matrix): return T.SdTransform(matrix=tuple(float(x) for x in np.asarray(matrix, float).ravel()), child=node)


def translate(node, x: float, y: float = 0.0, z: float = 0.0):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return transform(node, m)


def rotate(node, axis: Sequence[float], degrees: float):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    th = math.radians(degrees)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
    return transform(node, m)


def scale(node, factor: float): return T.SdScale(factor=factor, child=node)
def repeat(node, period, count=None): return T.SdRepeat(period=tuple(period), count=None if count is None else tuple(count), child=node)
def twist(node, rate: float = 2.0): return T.SdTwist(rate=rate, child=node)
def bend(node, rate: float = 0.5): return T.SdBend(rate=rate, child=node)
def displace(node, amplitude: float = 0.05, frequency: float = 10.0, function: str = "sines", **kw):
    return T.SdDisplace(child=node, amplitude=amplitude, frequency=frequency, function=function, **kw)


def evaluate(node, points: np.ndarray, lipschitz: bool = True) -> np.ndarray:
    """The compiled field at points (n, 3), evaluated by the C core (for tests and tools)."""
    from . import _core
    from .scene.sdf_program import compile_sdf, sdf_settings
    ops, params, box = compile_sdf(node, lipschitz)
    pts = np.ascontiguousarray(points, np.float64).reshape(-1, 3)
    out = np.empty(len(pts))
    _core.sdf_eval(ops, params, sdf_settings(T.Sdf(root=node), box), pts, out)
    return out


# operator sugar on every node class
def _install() -> None:
    for cls in [c for c in vars(T).values() if isinstance(c, type) and c.__name__.startswith("Sd")]:
        cls.__or__ = lambda a, b: union(a, b)
        cls.__and__ = lambda a, b: intersection(a, b)
        cls.__sub__ = lambda a, b: subtraction(a, b)
        cls.translate = lambda self, x, y=0.0, z=0.0: translate(self, x, y, z)
        cls.rotate = lambda self, axis, degrees: rotate(self, axis, degrees)
        cls.scaled = lambda self, f: scale(self, f)


_install()
