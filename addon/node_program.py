"""Blender shader node graphs compiled into node programs (the scene format's NodeTexture), which
the C core evaluates at every shading point (tracer/csrc/nodes.c, with Cycles' formulas).

The exporter tries node_chain.py first (a chain over constants and one image is baked there, free
at render time); what it cannot bake (texture coordinates, procedural textures, a vector into an
image) comes here.  Each node becomes a few rows; a socket's value is a row.  Converted: Texture
Coordinate (Generated, UV, Object), Geometry (Position, Normal, Incoming), UV Map, Mapping, Math, Vector Math,
Mix (float, colour, vector), MixRGB, Separate/Combine XYZ and Color (RGB), Map Range (float),
Clamp, ColorRamp and RGB Curves (Cycles' 256-entry tables, from Blender's own evaluation), Invert,
Hue/Saturation/Value, RGB to BW, Value,
RGB, Fresnel, Layer Weight, Checker, Gradient, Noise (3-D fBM), Voronoi (3-D F1, one octave), Wave, Magic, Brick and
Image textures (at any coordinates), Color Attribute, reroutes and node groups.  Anything else raises Unsupported naming the node, and the exporter warns and uses the
socket's default.  Generated coordinates are the mesh attribute vertex_generated, which the
exporter writes: (position - texture space location) / (2 x its size) + 1/2 per vertex, as Cycles
maps its orco attribute (the evaluated mesh's positions: a deforming modifier's shift is kept).
"""
from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np

from tracer.scene import types as T

from .node_chain import Unsupported, through

GENERATED = "<generated>"         # the attribute name the exporter writes Generated coordinates under
LUMA = (0.2126, 0.7152, 0.0722)

VECTOR_MATH = {"ADD": "add", "SUBTRACT": "subtract", "MULTIPLY": "multiply", "DIVIDE": "divide",
               "MULTIPLY_ADD": "multiply_add", "CROSS_PRODUCT": "cross_product", "PROJECT": "project",
               "REFLECT": "reflect", "DOT_PRODUCT": "dot_product", "DISTANCE": "distance", "LENGTH": "length",
               "SCALE": "scale", "NORMALIZE": "normalize", "SNAP": "snap", "FLOOR": "floor", "CEIL": "ceil",
               "MODULO": "modulo", "WRAP": "wrap", "FRACTION": "fraction", "ABSOLUTE": "absolute",
               "MINIMUM": "minimum", "MAXIMUM": "maximum", "SINE": "sine", "COSINE": "cosine", "TANGENT": "tangent"}
FLOAT_OUT = {"dot_product", "distance", "length"}       # Vector Math ops whose result is the Value output
BLEND = {"MIX": "mix", "ADD": "add", "MULTIPLY": "multiply", "SUBTRACT": "subtract", "SCREEN": "screen",
         "DIVIDE": "divide", "DIFFERENCE": "difference", "EXCLUSION": "exclusion", "DARKEN": "darken",
         "LIGHTEN": "lighten", "OVERLAY": "overlay", "DODGE": "dodge", "BURN": "burn", "SOFT_LIGHT": "soft_light",
         "LINEAR_LIGHT": "linear_light", "HUE": "hue", "SATURATION": "saturation", "VALUE": "value", "COLOR": "color"}


def euler_matrix(rx: float, ry: float, rz: float) -> np.ndarray:
    """Blender's XYZ Euler rotation: about X first, then Y, then Z (Rz Ry Rx)."""
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def mapping_affine(kind: str, loc, rot, scale) -> tuple[np.ndarray, str]:
    """Cycles' svm_mapping as a 3x4 affine and the transform op's variant: Point R (v s) + L,
    Texture (R^T (v - L)) / s, Vector R (v s), Normal normalize(R (v / s)); a zero scale divides to 0."""
    R = euler_matrix(*rot)
    s = np.asarray(scale, float)
    inv_s = np.where(s != 0, 1.0 / np.where(s != 0, s, 1.0), 0.0)
    L = np.asarray(loc, float)
    if kind == "POINT":
        A, t, variant = R @ np.diag(s), L, "point"
    elif kind == "TEXTURE":
        A = np.diag(inv_s) @ R.T
        A, t, variant = A, -A @ L, "point"
    elif kind == "VECTOR":
        A, t, variant = R @ np.diag(s), np.zeros(3), "vector"
    else:
        A, t, variant = R @ np.diag(inv_s), np.zeros(3), "normal"
    return np.c_[A, t], variant


class Compiler:
    """Rows of a program for the values reaching sockets; `leaf(node, output name)` is the
    exporter's texture for an Image Texture on the UV map or a colour attribute (or None), and
    `image(node, output name)` its image texture looked up at given coordinates (identity uv map)."""

    def __init__(self, ctx, mat, leaf: Callable, image: Callable):
        self.ctx, self.mat, self.leaf, self.image = ctx, mat, leaf, image
        self.ops: list[T.NodeOp] = []
        self.kind: list[str] = []          # each row's value: "float", "color" or "vector"
        self.memo: dict = {}

    def emit(self, kind: str, op: str, inputs=(), variant: str = "", params=(), texture=None, table=()) -> int:
        key = (op, tuple(inputs), variant, tuple(params), id(texture) if texture is not None else None,
               len(table) and hash(tuple(table)))
        if key in self.memo:
            return self.memo[key]
        self.ops.append(T.NodeOp(op=op, variant=variant, inputs=list(inputs), params=[float(p) for p in params],
                                 texture=texture, table=[float(x) for x in table]))
        self.kind.append(kind)
        self.memo[key] = len(self.ops) - 1
        return len(self.ops) - 1

    def value(self, v) -> int:
        if isinstance(v, (int, float)):
            return self.emit("float", "value", params=(float(v),) * 3)
        return self.emit("color", "value", params=tuple(float(x) for x in v[:3]))

    def as_float(self, r: int) -> int:
        k = self.kind[r]
        if k == "color":
            return self.emit("float", "rgb_to_bw", [r])
        if k == "vector":       # Cycles' vector to float: the mean of the components
            third = self.value(1.0 / 3.0)
            return self.emit("float", "vector_math", [r, third, third], "dot_product")
        return r

    def component(self, r: int, axis: str) -> int:
        return self.emit("float", "separate", [r], axis)

    def generated(self) -> int:
        tex = T.AttributeTexture(name="vertex_generated")
        tex._blender_name = GENERATED
        return self.emit("vector", "texture", texture=self.memo.setdefault("generated", tex))

    # ---- sockets ---------------------------------------------------------------------------
    def socket(self, sock, groups=(), implicit: Optional[str] = None) -> int:
        """The row of the value reaching an input socket, converted to the socket's type; implicit:
        what an unlinked vector input means ("generated" or "uv": a texture node's coordinates)."""
        if sock.is_linked and not getattr(sock.links[0], "is_muted", False):
            link = sock.links[0]
            r = self.output(link.from_node, link.from_socket, groups)
        elif sock.type == "VECTOR" and implicit is not None:
            return self.generated() if implicit == "generated" else self.emit("vector", "input", variant="uv")
        elif sock.type == "VALUE":
            return self.value(float(sock.default_value))
        elif sock.type in ("RGBA", "VECTOR"):
            r = self.value(tuple(sock.default_value))
            self.kind[r] = "color" if sock.type == "RGBA" else "vector"
            return r
        else:
            raise Unsupported(f"a {sock.type.lower()} input ({sock.name})")
        if sock.type == "VALUE":
            return self.as_float(r)
        return r                      # floats are (f, f, f); colours and vectors carry alike

    def _in(self, node, ident, groups, implicit=None) -> int:
        s = next((i for i in node.inputs if i.identifier == ident), None) or node.inputs[ident]
        return self.socket(s, groups, implicit)

    def _const(self, node, name):
        s = node.inputs[name]
        if s.is_linked:
            raise Unsupported(f"a {node.type} node's linked {name}")
        return s.default_value

    # ---- nodes -----------------------------------------------------------------------------
    def output(self, node, out, groups) -> int:
        t = node.type
        passed = through(node, out, groups)
        if passed is not None:
            return self.socket(*passed)
        if t == "VALUE":
            return self.value(float(node.outputs[0].default_value))
        if t == "RGB":
            return self.value(tuple(node.outputs[0].default_value))
        f = getattr(self, "_" + t.lower(), None)
        if f is None:
            raise Unsupported(f"a {t} node")
        return f(node, out, groups)

    def _tex_coord(self, node, out, g):
        name = out.name
        if name == "Generated":
            return self.generated()
        if name == "UV":
            return self.emit("vector", "input", variant="uv")
        if name == "Object" and getattr(node, "object", None) is None:
            return self.emit("vector", "input", variant="object")
        raise Unsupported(f"the Texture Coordinate node's {name} output" +
                          (" of another object" if name == "Object" else ""))

    def _new_geometry(self, node, out, g):
        if out.name == "Position":
            return self.emit("vector", "input", variant="position")
        if out.name == "Normal":
            return self.emit("vector", "input", variant="normal")
        if out.name == "Incoming":
            return self.emit("vector", "input", variant="incoming")
        raise Unsupported(f"the Geometry node's {out.name} output")

    def _normal_input(self, node, g):
        """(the row of a linked Normal input, 1.0), or (a zero row, 0.0): the hit's normal."""
        sock = node.inputs["Normal"]
        if sock.is_linked:
            return self.socket(sock, g), 1.0
        return self.value(0.0), 0.0

    def _fresnel(self, node, out, g):
        normal, given = self._normal_input(node, g)
        return self.emit("float", "fresnel", [self._in(node, "IOR", g), normal], params=[given])

    def _layer_weight(self, node, out, g):
        normal, given = self._normal_input(node, g)
        return self.emit("float", "layer_weight", [self._in(node, "Blend", g), normal], out.name.lower(), [given])

    def _uvmap(self, node, out, g):
        return self.emit("vector", "input", variant="uv")

    def _mapping(self, node, out, g):
        v = self._in(node, "Vector", g)
        loc = tuple(self._const(node, "Location")) if "Location" in node.inputs else (0, 0, 0)
        rot = tuple(self._const(node, "Rotation")) if "Rotation" in node.inputs else (0, 0, 0)
        scl = tuple(self._const(node, "Scale")) if "Scale" in node.inputs else (1, 1, 1)
        A, variant = mapping_affine(node.vector_type, loc, rot, scl)
        return self.emit("vector", "transform", [v], variant, A.ravel())

    def _math(self, node, out, g):
        a, b, c = (self._in(node, k, g) for k in ("Value", "Value_001", "Value_002"))
        op = node.operation.lower()
        if op not in T.NODE_VARIANTS["math"]:
            raise Unsupported(f"the Math node's {node.operation}")
        return self.emit("float", "math", [a, b, c], op, [1.0 if node.use_clamp else 0.0])

    def _vect_math(self, node, out, g):
        op = VECTOR_MATH.get(node.operation)
        if op is None:
            raise Unsupported(f"the Vector Math node's {node.operation}")
        a, b, c = (self._in(node, k, g) for k in ("Vector", "Vector_001", "Vector_002"))
        if op == "scale":
            c = self._in(node, "Scale", g)
        r = self.emit("float" if op in FLOAT_OUT else "vector", "vector_math", [a, b, c], op)
        return r

    def _mix(self, node, out, g):
        dt = node.data_type
        if dt not in ("FLOAT", "RGBA", "VECTOR"):
            raise Unsupported(f"a {dt} Mix node")
        if dt == "VECTOR" and node.factor_mode != "UNIFORM":
            raise Unsupported("a Mix node's non-uniform factor")
        suf = {"FLOAT": "Float", "RGBA": "Color", "VECTOR": "Vector"}[dt]
        fac = self._in(node, "Factor_Float", g)
        a, b = self._in(node, f"A_{suf}", g), self._in(node, f"B_{suf}", g)
        mode = BLEND.get(node.blend_type if dt == "RGBA" else "MIX")
        if mode is None:
            raise Unsupported(f"the Mix node's {node.blend_type} blend")
        clamp_res = dt == "RGBA" and getattr(node, "clamp_result", False)
        return self.emit({"FLOAT": "float", "RGBA": "color", "VECTOR": "vector"}[dt], "mix", [fac, a, b], mode,
                         [1.0 if node.clamp_factor else 0.0, 1.0 if clamp_res else 0.0])

    def _mix_rgb(self, node, out, g):
        mode = BLEND.get(node.blend_type)
        if mode is None:
            raise Unsupported(f"the MixRGB node's {node.blend_type} blend")
        fac, a, b = (self._in(node, k, g) for k in ("Fac", "Color1", "Color2"))
        return self.emit("color", "mix", [fac, a, b], mode, [1.0, 1.0 if node.use_clamp else 0.0])

    def _separate_xyz(self, node, out, g):
        return self.component(self._in(node, "Vector", g), out.identifier.lower())

    def _combine_xyz(self, node, out, g):
        return self.emit("vector", "combine", [self._in(node, k, g) for k in ("X", "Y", "Z")])

    _sepxyz, _combxyz = _separate_xyz, _combine_xyz        # (the nodes' type names)

    def _separate_color(self, node, out, g):
        if node.mode != "RGB":
            raise Unsupported(f"Separate Color in {node.mode}")
        return self.component(self._in(node, "Color", g), {"Red": "x", "Green": "y", "Blue": "z"}[out.identifier])

    def _combine_color(self, node, out, g):
        if node.mode != "RGB":
            raise Unsupported(f"Combine Color in {node.mode}")
        return self.emit("color", "combine", [self._in(node, k, g) for k in ("Red", "Green", "Blue")])

    def _map_range(self, node, out, g):
        if node.data_type != "FLOAT":
            raise Unsupported(f"a {node.data_type} Map Range")
        ins = [self._in(node, k, g) for k in ("Value", "From Min", "From Max", "To Min", "To Max")]
        steps = float(self._const(node, "Steps")) if node.interpolation_type == "STEPPED" else 4.0
        return self.emit("float", "map_range", ins, node.interpolation_type.lower(),
                         [1.0 if node.clamp else 0.0, steps])

    def _clamp(self, node, out, g):
        ins = [self._in(node, k, g) for k in ("Value", "Min", "Max")]
        return self.emit("float", "clamp", ins, node.clamp_type.lower())

    def _valtorgb(self, node, out, g):
        fac = self._in(node, "Fac", g)
        ramp = node.color_ramp
        table = np.array([tuple(ramp.evaluate(i / (T.RAMP_SIZE - 1))) for i in range(T.RAMP_SIZE)])
        variant = "constant" if ramp.interpolation == "CONSTANT" else "linear"
        alpha = out.identifier == "Alpha"
        return self.emit("float" if alpha else "color", "ramp", [fac], variant, [1.0 if alpha else 0.0],
                         table=table.ravel())

    def _curve_rgb(self, node, out, g):
        """Cycles' RGB Curves: a table of 256 entries over the curves' x range (the combined curve,
        then each channel's, as Cycles' sync builds it from Blender's own curve evaluation)."""
        fac, col = self._in(node, "Fac", g), self._in(node, "Color", g)
        m = node.mapping
        m.initialize()
        curves = list(m.curves)
        if len(curves) != 4:
            raise Unsupported("an RGB Curves node without its four curves")
        lo = min(c.points[0].location[0] for c in curves)
        hi = max(c.points[len(c.points) - 1].location[0] for c in curves)
        r, gr, b, comb = curves
        table = []
        for i in range(T.RAMP_SIZE):
            t = m.evaluate(comb, lo + i / (T.RAMP_SIZE - 1) * (hi - lo))
            table += [m.evaluate(r, t), m.evaluate(gr, t), m.evaluate(b, t), 0.0]
        return self.emit("color", "curves", [fac, col],
                         params=[lo, hi, 1.0 if m.extend == "EXTRAPOLATED" else 0.0], table=table)

    def _hue_sat(self, node, out, g):
        return self.emit("color", "hsv", [self._in(node, k, g) for k in ("Hue", "Saturation", "Value", "Fac", "Color")])

    def _invert(self, node, out, g):
        return self.emit("color", "invert", [self._in(node, "Fac", g), self._in(node, "Color", g)])

    def _rgbtobw(self, node, out, g):
        return self.emit("float", "rgb_to_bw", [self._in(node, "Color", g)])

    def _tex_checker(self, node, out, g):
        v = self._in(node, "Vector", g, implicit="generated")
        c1, c2, s = (self._in(node, k, g) for k in ("Color1", "Color2", "Scale"))
        fac = out.name == "Fac"
        return self.emit("float" if fac else "color", "checker", [v, c1, c2, s], "fac" if fac else "color")

    def _tex_gradient(self, node, out, g):
        v = self._in(node, "Vector", g, implicit="generated")
        return self.emit("float", "gradient", [v], node.gradient_type.lower())

    def _tex_noise(self, node, out, g):
        if node.noise_dimensions != "3D":
            raise Unsupported(f"a {node.noise_dimensions} Noise Texture")
        if getattr(node, "noise_type", "FBM") != "FBM":
            raise Unsupported(f"a Noise Texture of type {node.noise_type}")
        v = self._in(node, "Vector", g, implicit="generated")
        ins = [self._in(node, k, g) for k in ("Scale", "Detail", "Roughness", "Distortion")]
        lacunarity = float(self._const(node, "Lacunarity")) if "Lacunarity" in node.inputs else 2.0
        color = out.name == "Color"
        return self.emit("color" if color else "float", "noise", [v] + ins, "color" if color else "fac",
                         [lacunarity, 1.0 if getattr(node, "normalize", True) else 0.0])

    def _tex_voronoi(self, node, out, g):
        if node.voronoi_dimensions != "3D" or node.feature != "F1":
            raise Unsupported(f"a {node.voronoi_dimensions} {node.feature} Voronoi Texture")
        if float(self._const(node, "Detail")) != 0.0 or getattr(node, "normalize", False):
            raise Unsupported("a fractal or normalised Voronoi Texture")
        metric = node.distance.lower()
        if metric not in T.VORONOI_METRICS:
            raise Unsupported(f"a Voronoi Texture's {node.distance} distance")
        v = self._in(node, "Vector", g, implicit="generated")
        ins = [self._in(node, k, g) for k in ("Scale", "Randomness", "Exponent")]
        variant = {"Distance": "distance", "Color": "color", "Position": "position"}.get(out.name)
        if variant is None:
            raise Unsupported(f"a Voronoi Texture's {out.name} output")
        return self.emit({"distance": "float", "color": "color", "position": "vector"}[variant], "voronoi", [v] + ins,
                         variant, [float(T.VORONOI_METRICS.index(metric))])

    def _tex_wave(self, node, out, g):
        rings = node.wave_type == "RINGS"
        direction = node.rings_direction if rings else node.bands_direction
        dirs = ("X", "Y", "Z", "SPHERICAL") if rings else ("X", "Y", "Z", "DIAGONAL")
        profiles = {"SIN": "sine", "SAW": "saw", "TRI": "triangle"}
        if direction not in dirs or node.wave_profile not in profiles:
            raise Unsupported(f"a Wave Texture's {direction} {node.wave_profile}")
        v = self._in(node, "Vector", g, implicit="generated")
        ins = [self._in(node, k, g) for k in ("Scale", "Distortion", "Detail", "Detail Scale")]
        rough, phase = (float(self._const(node, k)) for k in ("Detail Roughness", "Phase Offset"))
        return self.emit("float", "wave", [v] + ins, profiles[node.wave_profile],
                         [1.0 if rings else 0.0, float(dirs.index(direction)), rough, phase])

    def _tex_magic(self, node, out, g):
        v = self._in(node, "Vector", g, implicit="generated")
        ins = [self._in(node, k, g) for k in ("Scale", "Distortion")]
        fac = out.name == "Fac"
        return self.emit("float" if fac else "color", "magic", [v] + ins, "fac" if fac else "color",
                         [float(node.turbulence_depth)])

    def _tex_brick(self, node, out, g):
        v = self._in(node, "Vector", g, implicit="generated")
        cols = [self._in(node, k, g) for k in ("Color1", "Color2", "Mortar")]
        consts = [float(self._const(node, k)) for k in ("Scale", "Mortar Size", "Mortar Smooth", "Bias", "Brick Width",
                                                        "Row Height")]
        params = consts + [float(node.offset), float(node.offset_frequency), float(node.squash),
                           float(node.squash_frequency)]
        fac = out.name == "Fac"
        return self.emit("float" if fac else "color", "brick", [v] + cols, "fac" if fac else "color", params)

    def _tex_image(self, node, out, g):
        if node.image is None:
            raise Unsupported("an Image Texture without an image")
        vec = node.inputs["Vector"]
        if not vec.is_linked:
            tex = self.leaf(node, out.name)
            if tex is None:
                raise Unsupported("an Image Texture that is not exported")
            return self.emit("float" if out.name == "Alpha" else "color", "texture", texture=tex)
        if node.projection != "FLAT":
            raise Unsupported(f"an Image Texture's {node.projection} projection")
        v = self.socket(vec, g)
        tex = self.image(node, out.name)
        return self.emit("float" if out.name == "Alpha" else "color", "image", [v], texture=tex)

    def _vertex_color(self, node, out, g):
        if out.name not in ("Color", "Fac"):
            raise Unsupported(f"a colour attribute's {out.name} output")
        tex = self.leaf(node, out.name)
        if tex is None:
            raise Unsupported("a colour attribute that is not exported")
        r = self.emit("color", "texture", texture=tex)
        if out.name == "Fac":                 # Cycles' attribute factor: the colour's mean
            third = self.value(1.0 / 3.0)
            return self.emit("float", "vector_math", [r, third, third], "dot_product")
        return r

    _attribute = _vertex_color


def compile_socket(ctx, mat, socket, leaf: Callable, image: Callable) -> T.NodeTexture:
    """The program of the value reaching a linked socket (Unsupported where a node is not converted)."""
    c = Compiler(ctx, mat, leaf, image)
    r = c.socket(socket)
    if r != len(c.ops) - 1:          # (a row made earlier: the program's value is its last row's)
        c.ops.append(T.NodeOp(op="vector_math", variant="add", inputs=[r, c.value(0.0), c.value(0.0)]))
    return T.NodeTexture(ops=c.ops)
