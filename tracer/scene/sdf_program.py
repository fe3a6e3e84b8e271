"""Compile an SDF tree (types.Sd*) into the flat postfix program the C core runs.

Also computes each node's bounding box (for the BVH and to clip rays) and the
Lipschitz corrections of the operations that do not preserve distance, so the
compiled field is a distance *bound* and sphere tracing never oversteps:

  transform   d * smallest singular value of the matrix (exact for similarities)
  scale s     d * s (exact)
  twist, bend divided per point by the local bound (tracer/csrc/shapes/sdf.c)
  displace    (d + A f) / (1 + A L_f), L_f = w sqrt(3) (sines) or
              sum_i gain^i * 3 sqrt(3) freq_i (value-noise fBm: smoothstep slope 1.5
              times the lattice range 2, per axis)
  smooth min/max, min, max, repeat: 1 (repeat exact only if the child fits its cell)

The opcodes mirror tracer/csrc/sdf.h.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from . import types as T
from .affine import affine_inverse

OP = {
    "sphere": 1, "box": 2, "round_box": 3, "torus": 4, "cone": 5, "plane": 6, "capsule": 7, "cylinder": 8,
    "capped_cone": 9, "ellipsoid": 10, "octahedron": 11, "hex_prism": 12,
    "union": 32, "subtraction": 33, "intersection": 34, "smooth_union": 35, "smooth_subtraction": 36,
    "smooth_intersection": 37,
    "push_transform": 64, "push_repeat": 65, "push_twist": 66, "push_bend": 67, "pop": 68,
    "pop_twist": 69, "pop_bend": 70, "displace": 96,
}
STACK = 32

Box = Optional[tuple[np.ndarray, np.ndarray]]  # None: unbounded


def _box(lo, hi) -> Box:
    return np.asarray(lo, float), np.asarray(hi, float)


def _corners(b: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    lo, hi = b
    return np.array([[hi[0] if c & 1 else lo[0], hi[1] if c & 2 else lo[1], hi[2] if c & 4 else lo[2]]
                     for c in range(8)])


def noise_max(octaves: int, gain: float) -> float:
    return sum(gain ** i for i in range(octaves))


def displacement_lipschitz(n: T.SdDisplace) -> float:
    if n.function == "sines":
        return n.frequency * math.sqrt(3.0)
    return sum((n.gain ** i) * 3.0 * math.sqrt(3.0) * n.frequency * n.lacunarity ** i for i in range(n.octaves))


def bounds(node) -> Box:
    """Local bounding box of the surface of `node`, or None when unbounded."""
    t = node.type
    if t == "sphere":
        r = node.radius
        return _box([-r] * 3, [r] * 3)
    if t == "box":
        return _box(-np.array(node.half_size), node.half_size)
    if t == "round_box":
        h = np.array(node.half_size) + node.radius
        return _box(-h, h)
    if t == "torus":
        R = node.major_radius + node.minor_radius
        return _box([-R, -R, -node.minor_radius], [R, R, node.minor_radius])
    if t in ("cone", "plane"):
        return None
    if t == "capsule":
        a, b = np.array(node.a), np.array(node.b)
        return _box(np.minimum(a, b) - node.radius, np.maximum(a, b) + node.radius)
    if t == "cylinder":
        return _box([-node.radius, -node.radius, -node.half_height], [node.radius, node.radius, node.half_height])
    if t == "capped_cone":
        r = max(node.radius_bottom, node.radius_top)
        return _box([-r, -r, -node.half_height], [r, r, node.half_height])
    if t == "ellipsoid":
        return _box(-np.array(node.radii), node.radii)
    if t == "octahedron":
        return _box([-node.size] * 3, [node.size] * 3)
    if t == "hex_prism":
        r = node.radius * 2 / math.sqrt(3)   # the circumradius
        return _box([-r, -r, -node.half_length], [r, r, node.half_length])
    if t in ("union", "smooth_union"):
        bs = [bounds(c) for c in node.children]
        if any(b is None for b in bs):
            return None
        grow = node.k / 4 if t == "smooth_union" else 0.0   # smin(a, b, k) >= min(a, b) - k/4
        return _box(np.min([b[0] for b in bs], 0) - grow, np.max([b[1] for b in bs], 0) + grow)
    if t in ("intersection", "smooth_intersection"):
        bs = [b for b in (bounds(c) for c in node.children) if b is not None]
        if not bs:
            return None
        lo, hi = np.max([b[0] for b in bs], 0), np.min([b[1] for b in bs], 0)
        return _box(lo, np.maximum(hi, lo))
    if t in ("subtraction", "smooth_subtraction"):
        return bounds(node.children[0])
    if t == "transform":
        b = bounds(node.child)
        if b is None:
            return None
        M = np.asarray(node.matrix, float).reshape(4, 4)
        c = _corners(b) @ M[:3, :3].T + M[:3, 3]
        return _box(c.min(0), c.max(0))
    if t == "scale":
        b = bounds(node.child)
        return None if b is None else _box(b[0] * node.factor, b[1] * node.factor)
    if t == "repeat":
        b = bounds(node.child)
        if b is None:
            return None
        lo, hi = b[0].copy(), b[1].copy()
        for i, c in enumerate(node.period):
            if c > 0:
                if node.count is None:
                    return None
                lo[i] -= node.count[i] * c
                hi[i] += node.count[i] * c
        return _box(lo, hi)
    if t == "twist":
        b = bounds(node.child)
        if b is None:
            return None
        R = float(np.max(np.hypot(_corners(b)[:, 0], _corners(b)[:, 1])))
        return _box([-R, -R, b[0][2]], [R, R, b[1][2]])
    if t == "bend":
        b = bounds(node.child)
        if b is None:
            return None
        R = float(np.max(np.hypot(_corners(b)[:, 0], _corners(b)[:, 2])))
        return _box([-R, b[0][1], -R], [R, b[1][1], R])
    if t == "displace":
        b = bounds(node.child)
        if b is None:
            return None
        amp = abs(node.amplitude) * (1.0 if node.function == "sines" else noise_max(node.octaves, node.gain))
        return _box(b[0] - amp, b[1] + amp)
    raise ValueError(f"unknown SDF node {t!r}")


class _Program:
    def __init__(self, lipschitz: bool):
        self.ops: list[tuple[int, int]] = []
        self.params: list[float] = []
        self.lipschitz = lipschitz
        self.dsp = self.psp = self.max_d = self.max_p = 0

    def emit(self, name: str, *params: float) -> None:
        self.ops.append((OP[name], len(self.params)))
        self.params.extend(float(p) for p in params)
        code = OP[name]
        if code < 32:
            self.dsp += 1
        elif code < 64:
            self.dsp -= 1
        elif code in (68, 69, 70):
            self.psp -= 1
        elif code < 96:
            self.psp += 1
        self.max_d, self.max_p = max(self.max_d, self.dsp), max(self.max_p, self.psp)


def _emit(node, prog: _Program) -> None:
    t = node.type
    if t == "sphere":
        prog.emit(t, node.radius)
    elif t == "box":
        prog.emit(t, *node.half_size)
    elif t == "round_box":
        prog.emit(t, *node.half_size, node.radius)
    elif t == "torus":
        prog.emit(t, node.major_radius, node.minor_radius)
    elif t == "cone":
        a = math.radians(node.angle)
        prog.emit(t, math.cos(a), -math.sin(a))
    elif t == "plane":
        n = np.asarray(node.normal, float)
        n = n / np.linalg.norm(n)
        prog.emit(t, *n, node.offset)
    elif t == "capsule":
        prog.emit(t, *node.a, *node.b, node.radius)
    elif t == "cylinder":
        prog.emit(t, node.radius, node.half_height)
    elif t == "capped_cone":
        prog.emit(t, node.half_height, node.radius_bottom, node.radius_top)
    elif t == "ellipsoid":
        prog.emit(t, *node.radii)
    elif t == "octahedron":
        prog.emit(t, node.size)
    elif t == "hex_prism":
        prog.emit(t, node.radius, node.half_length)
    elif t in ("union", "intersection", "subtraction", "smooth_union", "smooth_intersection", "smooth_subtraction"):
        _emit(node.children[0], prog)
        for c in node.children[1:]:
            _emit(c, prog)
            if t.startswith("smooth"):
                prog.emit(t, node.k)
            else:
                prog.emit(t)
    elif t == "transform":
        M = np.asarray(node.matrix, float).reshape(4, 4)
        inv = affine_inverse(M)
        s_min = float(np.linalg.svd(M[:3, :3], compute_uv=False).min())
        prog.emit("push_transform", *inv[:3].ravel())
        _emit(node.child, prog)
        prog.emit("pop", s_min)
    elif t == "scale":
        s = node.factor
        inv = np.diag([1 / s, 1 / s, 1 / s, 1.0])
        prog.emit("push_transform", *inv[:3].ravel())
        _emit(node.child, prog)
        prog.emit("pop", s)
    elif t == "repeat":
        count = node.count if node.count is not None else (-1.0, -1.0, -1.0)
        prog.emit("push_repeat", *node.period, *count)
        _emit(node.child, prog)
        prog.emit("pop", 1.0)
    elif t in ("twist", "bend"):
        prog.emit("push_" + t, node.rate)
        _emit(node.child, prog)
        prog.emit("pop_" + t, node.rate, 1.0 if prog.lipschitz else 0.0)
    elif t == "displace":
        _emit(node.child, prog)
        lam = 1.0 + abs(node.amplitude) * displacement_lipschitz(node) if prog.lipschitz else 1.0
        prog.emit("displace", 0.0 if node.function == "sines" else 1.0, node.amplitude, node.frequency,
                  node.octaves, node.gain, node.lacunarity, node.seed, 1.0 / lam)
    else:
        raise ValueError(f"unknown SDF node {t!r}")


def compile_sdf(root, lipschitz: bool = True) -> tuple[np.ndarray, np.ndarray, Box]:
    """(ops (n, 2) int32, params float64, bounds or None)."""
    prog = _Program(lipschitz)
    _emit(root, prog)
    if prog.max_d > STACK or prog.max_p > STACK:
        raise ValueError(f"SDF tree too deep for the evaluator ({max(prog.max_d, prog.max_p)} > {STACK} "
                         "stack entries); flatten unions into one node with many children")
    ops = np.array(prog.ops, np.int32).reshape(-1, 2)
    return ops, np.array(prog.params, np.float64), bounds(root)


def sdf_settings(shape: T.Sdf, box: Box) -> np.ndarray:
    from .records import ENUMS, SDF
    r = SDF.row()
    r[SDF.method] = ENUMS["sdf_method"][shape.method]
    r[SDF.epsilon_abs], r[SDF.epsilon_rel], r[SDF.step] = shape.epsilon_abs, shape.epsilon, shape.step
    r[SDF.interpolate] = 1.0 if shape.interpolate else 0.0
    r[SDF.max_distance], r[SDF.max_steps], r[SDF.omega] = shape.max_distance, shape.max_steps, shape.over_relaxation
    r[SDF.normal_method] = ENUMS["sdf_normal"][shape.normal]
    r[SDF.normal_eps_abs], r[SDF.normal_eps_rel] = shape.normal_epsilon_abs, shape.normal_epsilon
    if box is not None:
        # pad by the hit threshold so rays stop on the surface, not at the box
        pad = 2 * shape.epsilon_abs + 1e-6 * max(1.0, float(np.abs(np.concatenate(box)).max()))
        r[SDF.bounded] = 1.0
        r[SDF.bounds] = np.concatenate([np.asarray(box[0]) - pad, np.asarray(box[1]) + pad])
    return r


def pack_sdf(shape: T.Sdf) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ops, params, box = compile_sdf(shape.root, shape.lipschitz_correction)
    return ops, params, sdf_settings(shape, box)
