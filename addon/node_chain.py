"""Shader node chains between textures and a BSDF input, evaluated at export (exporter.py).

A chain of per-point colour and value nodes (Math, Mix, Separate / Combine Color, Invert,
Gamma, Bright/Contrast, Hue/Saturation, ColorRamp, RGB to BW, Clamp, Map Range, RGB, Value,
Reroute, node groups) over constants and at most one image's texels is evaluated here, with
Cycles' formulas (intern/cycles/kernel/svm/*.h): on constants it is a constant; on an image it
is a new image of the same size, each texel the chain applied to that texel (baked), looked up
as the image would be.  The one difference from Cycles: Cycles filters the image first and then
applies the chain, this bakes first, so between texels of a non-linear chain (a ColorRamp's step)
bilinear filtering rounds differently; with Closest interpolation the two agree.  Anything else
(procedural textures, two different images, texture coordinates) raises Unsupported, and the
exporter compiles the graph into a node program the C core evaluates at each shading point
(node_program.py) instead; baked here, a chain over an image costs nothing at render time.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LUMA = np.array([0.2126, 0.7152, 0.0722])   # Cycles' rgb_to_y for linear Rec.709 (colour -> float)


@dataclass
class Field:
    """Values over one image's texels: (H, W) for a float, (H, W, 3) for a colour, with the
    image's lookup (the key: its size, wrap, filter and uv transform)."""
    data: np.ndarray
    key: tuple


class Unsupported(Exception):
    pass


def _is_color(v) -> bool:
    return (isinstance(v, Field) and v.data.ndim == 3) or (isinstance(v, tuple) and len(v) == 3)


def _arr(v):
    return v.data if isinstance(v, Field) else (np.asarray(v, float) if isinstance(v, tuple) else float(v))


def _per_channel(v):
    """A float's values ready to scale a colour's channels (a float field gains a channel axis)."""
    a = _arr(v)
    return a[..., None] if isinstance(v, Field) and a.ndim == 2 else a


def _key(*vals):
    keys = {v.key for v in vals if isinstance(v, Field)}
    if len(keys) > 1:
        raise Unsupported("two different images combined")
    return keys.pop() if keys else None


def _wrap(out, *vals):
    """A result as a Field when any input was one, else a constant (tuple or float)."""
    key = _key(*vals)
    if key is not None:
        return Field(np.asarray(out, np.float64), key)
    out = np.asarray(out, float)
    return tuple(float(x) for x in out) if out.ndim == 1 else float(out)


def as_float(v):
    if _is_color(v):
        a = _arr(v)
        return _wrap(a @ LUMA if isinstance(v, Field) else float(np.dot(a, LUMA)), v)
    return v


def as_color(v):
    if _is_color(v):
        return v
    if isinstance(v, Field):
        return Field(np.repeat(v.data[..., None], 3, axis=2), v.key)
    return (float(v),) * 3


def _rgb_to_hsv(c: np.ndarray):
    """colorsys's rgb_to_hsv on rows of RGB (what Cycles' rgb_to_hsv computes)."""
    mx, mn = c.max(1), c.min(1)
    d = mx - mn
    s = np.where(mx > 0, d / np.where(mx > 0, mx, 1), 0.0)
    safe = np.where(d > 0, d, 1)
    r, g, b = c[:, 0], c[:, 1], c[:, 2]
    h = np.where(mx == r, (g - b) / safe, np.where(mx == g, 2.0 + (b - r) / safe, 4.0 + (r - g) / safe))
    h = np.where(d > 0, (h / 6.0) % 1.0, 0.0)
    return h, s, mx


def _hsv_to_rgb(h, s, v):
    i = np.floor(h * 6.0)
    f = h * 6.0 - i
    p, q, t = v * (1 - s), v * (1 - s * f), v * (1 - s * (1 - f))
    i = i.astype(int) % 6
    r = np.choose(i, [v, q, p, p, t, v])
    g = np.choose(i, [t, v, v, q, p, p])
    b = np.choose(i, [p, p, t, v, v, q])
    return np.stack([r, g, b], 1)


def through(node, out, groups: tuple):
    """Where the value of a node that only passes one on comes from: (the socket, the groups
    entered there) for a reroute, a node group's output (its Group Output's input) and a Group
    Input (the group node's input, one group out); None for any other node."""
    t = node.type
    if t == "REROUTE":
        return node.inputs[0], groups
    if t == "GROUP":
        tree = node.node_tree
        gout = next((n for n in tree.nodes if n.type == "GROUP_OUTPUT" and n.is_active_output), None) or \
            next((n for n in tree.nodes if n.type == "GROUP_OUTPUT"), None)
        if gout is None:
            raise Unsupported("a node group without an output")
        return next(i for i in gout.inputs if i.identifier == out.identifier), groups + (node,)
    if t == "GROUP_INPUT":
        if not groups:
            raise Unsupported("a group input outside its group")
        return next(i for i in groups[-1].inputs if i.identifier == out.identifier), groups[:-1]
    return None


class Evaluator:
    def __init__(self, ctx, mat, image_leaf):
        self.ctx, self.mat = ctx, mat
        self.image_leaf = image_leaf      # (node, output name) -> Field, from the exporter

    # ---- sockets --------------------------------------------------------------------------
    def socket(self, sock, groups=()):
        """The value reaching an input socket: its link's, else its default (Blender converts
        between colour and float as the socket's type wants)."""
        if sock.is_linked:
            link = sock.links[0]
            if getattr(link, "is_muted", False):
                return self._default(sock)
            v = self.output(link.from_node, link.from_socket, groups)
        else:
            return self._default(sock)
        return as_color(v) if sock.type == "RGBA" else (as_float(v) if sock.type == "VALUE" else v)

    def _default(self, sock):
        v = sock.default_value
        if sock.type == "RGBA":
            return tuple(float(c) for c in v[:3])
        if sock.type == "VALUE":
            return float(v)
        raise Unsupported(f"a {sock.type.lower()} input ({sock.name})")

    def _in(self, node, ident, groups):
        s = next((i for i in node.inputs if i.identifier == ident), None)
        if s is None:
            s = node.inputs[ident]
        return self.socket(s, groups)

    # ---- nodes ----------------------------------------------------------------------------
    def output(self, node, out, groups):
        t = node.type
        passed = through(node, out, groups)
        if passed is not None:
            return self.socket(*passed)
        if t == "TEX_IMAGE":
            return self.image_leaf(node, out.name)
        if t == "VALUE":
            return float(node.outputs[0].default_value)
        if t == "RGB":
            return tuple(float(c) for c in node.outputs[0].default_value[:3])
        f = getattr(self, "_" + t.lower(), None)
        if f is None:
            raise Unsupported(f"a {t} node")
        return f(node, out, groups)

    def _math(self, node, out, g):
        a, b, c = (self._in(node, k, g) for k in ("Value", "Value_001", "Value_002"))
        A, B, C = _arr(a), _arr(b), _arr(c)
        op = node.operation
        with np.errstate(all="ignore"):
            r = {"ADD": lambda: A + B, "SUBTRACT": lambda: A - B, "MULTIPLY": lambda: A * B,
                 "DIVIDE": lambda: np.where(B != 0, A / np.where(B != 0, B, 1), 0.0),
                 "MULTIPLY_ADD": lambda: A * B + C,
                 "POWER": lambda: np.where((A >= 0) | (np.floor(B) == B), np.power(A, B), 0.0),
                 "MINIMUM": lambda: np.minimum(A, B), "MAXIMUM": lambda: np.maximum(A, B),
                 "LESS_THAN": lambda: (A < B) * 1.0, "GREATER_THAN": lambda: (A > B) * 1.0,
                 "ABSOLUTE": lambda: np.abs(A), "SQRT": lambda: np.where(A > 0, np.sqrt(np.maximum(A, 0)), 0.0),
                 "ROUND": lambda: np.floor(A + 0.5), "FLOOR": lambda: np.floor(A), "CEIL": lambda: np.ceil(A),
                 "FRACT": lambda: A - np.floor(A), "MODULO": lambda: np.where(B != 0, np.fmod(A, np.where(B != 0, B, 1)), 0.0),
                 "SINE": lambda: np.sin(A), "COSINE": lambda: np.cos(A), "SIGN": lambda: np.sign(A),
                 "EXPONENT": lambda: np.exp(A)}.get(op)
            if r is None:
                raise Unsupported(f"the Math node's {op}")
            v = r()
        if node.use_clamp:
            v = np.clip(v, 0.0, 1.0)
        return _wrap(np.nan_to_num(v), a, b, c)

    def _mix(self, node, out, g):
        dt = node.data_type
        if dt not in ("FLOAT", "RGBA"):
            raise Unsupported(f"a {dt} Mix node")
        suf = "Float" if dt == "FLOAT" else "Color"
        fac = self._in(node, "Factor_Float", g)
        a, b = self._in(node, f"A_{suf}", g), self._in(node, f"B_{suf}", g)
        return self._blend(node.blend_type if dt == "RGBA" else "MIX", fac, a, b, node.clamp_factor,
                           getattr(node, "clamp_result", False))

    def _mix_rgb(self, node, out, g):
        return self._blend(node.blend_type, self._in(node, "Fac", g), self._in(node, "Color1", g),
                           self._in(node, "Color2", g), True, node.use_clamp)

    def _blend(self, mode, fac, a, b, clamp_fac, clamp_res):
        t, A, B = (_per_channel(fac) if _is_color(a) else _arr(fac)), _arr(a), _arr(b)
        if clamp_fac:
            t = np.clip(t, 0.0, 1.0)
        with np.errstate(all="ignore"):
            r = {"MIX": lambda: A + t * (B - A), "ADD": lambda: A + t * B, "MULTIPLY": lambda: A * (1 - t + t * B),
                 "SUBTRACT": lambda: A - t * B, "SCREEN": lambda: 1 - (1 - t + t * (1 - B)) * (1 - A),
                 "DIVIDE": lambda: np.where(B != 0, A * (1 - t) + t * A / np.where(B != 0, B, 1), A),
                 "DIFFERENCE": lambda: A + t * (np.abs(A - B) - A), "DARKEN": lambda: A + t * (np.minimum(A, B) - A),
                 "LIGHTEN": lambda: A + t * (np.maximum(A, B) - A),
                 "OVERLAY": lambda: np.where(A < 0.5, A * (1 - t + 2 * t * B), 1 - (1 - t + 2 * t * (1 - B)) * (1 - A))
                 }.get(mode)
            if r is None:
                raise Unsupported(f"the {mode} blend")
            v = r()
        if clamp_res:
            v = np.clip(v, 0.0, 1.0)
        return _wrap(v, fac, a, b)

    def _separate_color(self, node, out, g):
        if node.mode != "RGB":
            raise Unsupported(f"Separate Color in {node.mode}")
        c = self._in(node, "Color", g)
        k = {"Red": 0, "Green": 1, "Blue": 2}[out.identifier]
        return _wrap(_arr(c)[..., k], c)

    def _combine_color(self, node, out, g):
        if node.mode != "RGB":
            raise Unsupported(f"Combine Color in {node.mode}")
        ch = [self._in(node, k, g) for k in ("Red", "Green", "Blue")]
        key = _key(*ch)
        if key is None:
            return tuple(float(x) for x in ch)
        shape = next(v.data.shape for v in ch if isinstance(v, Field))
        return Field(np.stack([np.broadcast_to(_arr(v), shape) for v in ch], -1), key)

    def _invert(self, node, out, g):
        f, c = self._in(node, "Fac", g), self._in(node, "Color", g)
        t, C = _per_channel(f), _arr(c)
        return _wrap(C + t * (1 - C - C), f, c)

    def _gamma(self, node, out, g):
        c, gm = self._in(node, "Color", g), self._in(node, "Gamma", g)
        C, G = _arr(c), _per_channel(gm)
        return _wrap(np.where(C > 0, np.power(np.maximum(C, 1e-30), G), C), c, gm)

    def _brightcontrast(self, node, out, g):
        c, br, co = (self._in(node, k, g) for k in ("Color", "Bright", "Contrast"))
        C, B, K = _arr(c), _per_channel(br), _per_channel(co)
        a = 1 + K
        return _wrap(np.maximum(a * C + (B - K * 0.5), 0.0), c, br, co)

    def _hue_sat(self, node, out, g):
        h, s, v, f, c = (self._in(node, k, g) for k in ("Hue", "Saturation", "Value", "Fac", "Color"))
        if any(isinstance(x, Field) for x in (h, s, v, f)):
            raise Unsupported("a textured Hue/Saturation factor")
        C = np.atleast_2d(np.asarray(_arr(c), float)).reshape(-1, 3)
        hh, ss, vv = _rgb_to_hsv(np.maximum(C, 0.0))
        outc = _hsv_to_rgb((hh + h + 0.5) % 1.0, np.clip(ss * s, 0.0, 1.0), vv * v)
        res = np.maximum(C + f * (outc - C), 0.0).reshape(np.shape(_arr(c)))
        return _wrap(res, c)

    def _valtorgb(self, node, out, g):
        x = self._in(node, "Fac", g)
        ramp = node.color_ramp
        if isinstance(x, Field):
            lut_x = np.linspace(0.0, 1.0, 1025)
            lut = np.array([tuple(ramp.evaluate(float(u))) for u in lut_x])
            X = np.clip(x.data, 0.0, 1.0)
            if ramp.interpolation == "CONSTANT":
                vals = np.array([tuple(ramp.evaluate(float(u))) for u in X.ravel()]).reshape(X.shape + (4,))
            else:
                i = X * 1024
                lo = np.floor(i).astype(int).clip(0, 1024)
                hi = np.minimum(lo + 1, 1024)
                w = (i - lo)[..., None]
                vals = lut[lo] * (1 - w) + lut[hi] * w
            return Field(vals[..., :3] if out.identifier == "Color" else vals[..., 3], x.key)
        c = tuple(ramp.evaluate(min(max(float(x), 0.0), 1.0)))
        return tuple(float(v) for v in c[:3]) if out.identifier == "Color" else float(c[3])

    def _rgbtobw(self, node, out, g):
        return as_float(self._in(node, "Color", g))

    def _clamp(self, node, out, g):
        v, lo, hi = (self._in(node, k, g) for k in ("Value", "Min", "Max"))
        V, L, H = _arr(v), _arr(lo), _arr(hi)
        if node.clamp_type == "RANGE":
            L, H = np.minimum(L, H), np.maximum(L, H)
        return _wrap(np.minimum(np.maximum(V, L), H), v, lo, hi)

    def _map_range(self, node, out, g):
        if node.data_type != "FLOAT" or node.interpolation_type != "LINEAR":
            raise Unsupported(f"a {node.data_type} {node.interpolation_type} Map Range")
        v, a, b, c, d = (self._in(node, k, g) for k in ("Value", "From Min", "From Max", "To Min", "To Max"))
        V, A, B, C, D = (_arr(x) for x in (v, a, b, c, d))
        with np.errstate(all="ignore"):
            r = np.where(B != A, C + (V - A) / np.where(B != A, B - A, 1) * (D - C), 0.0)
        if node.clamp:
            r = np.clip(r, np.minimum(C, D), np.maximum(C, D))
        return _wrap(r, v, a, b, c, d)
