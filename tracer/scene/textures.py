"""Textures of the scene format: checkerboard, image, mesh attribute."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Optional, Union

import numpy as np

from .fields import Color, Vec2, param


# --------------------------------------------------------------------------- textures

@dataclass
class CheckerTexture:
    """Two-colour checkerboard in texture space: color1 where floor(u') + floor(v') is odd.

    (u', v') = R(rotation) ((u, v) * scale) + offset.  Planes use their in-plane coordinates in metres
    as (u, v), spheres longitude/latitude in [0, 1], meshes their PLY texture coordinates.
    """
    type: Literal["checker"] = param("checker", "texture kind")
    color0: Color = param((0.8, 0.8, 0.8), "colour of the even squares", kind="color")
    color1: Color = param((0.2, 0.2, 0.2), "colour of the odd squares", kind="color")
    scale: Vec2 = param((1.0, 1.0), "texture-coordinate scale (squares per unit)")
    rotation: float = param(0.0, "texture-coordinate rotation after the scale, counter-clockwise about the uv origin",
                            unit="deg")
    offset: Vec2 = param((0.0, 0.0), "texture-coordinate offset")


@dataclass
class ImageTexture:
    """An image file read through OpenImageIO.

    (u', v') = R(rotation) ((u, v) * scale) + offset; v' = 1 is the image's top row.  8-bit and
    sRGB-tagged files are decoded with the exact sRGB transfer function; float files
    (EXR, HDR) are taken as linear.  In the Python API `pixels` may hold an (H, W, 3) float
    array instead of a file.
    """
    type: Literal["image"] = param("image", "texture kind")
    file: str = param("", "image path, relative to the scene file")
    colorspace: Literal["auto", "srgb", "linear"] = param("auto", "how to decode the file's values")
    scale: Vec2 = param((1.0, 1.0), "texture-coordinate scale")
    rotation: float = param(0.0, "texture-coordinate rotation after the scale, counter-clockwise about the uv origin",
                            unit="deg")
    offset: Vec2 = param((0.0, 0.0), "texture-coordinate offset")
    filter: Literal["bilinear", "nearest"] = param("bilinear", "bilinear between texel centres, or the nearest texel")
    wrap: Literal["repeat", "mirror", "clamp"] = param(
        "repeat", "outside [0, 1): repeat the image, mirror it about its edges, or clamp to the edge texels")
    pixels: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory linear RGB pixels", "api_only": True})


@dataclass
class AttributeTexture:
    """A mesh attribute as a colour (Mitsuba's `mesh_attribute`): `vertex_<name>` values
    interpolated over each triangle, or `face_<name>` constant per triangle; one channel is
    grey.  Black on shapes that are not meshes or meshes without the attribute."""
    type: Literal["attribute"] = param("attribute", "texture kind")
    name: str = param("vertex_color", "attribute name: vertex_... or face_... (PLY properties name_0, name_1, ...)")


# a node program's ops: (inputs read, params at most, whether it looks a texture up); nodes.h says
# what each computes
NODE_OPS = {
    "value": (0, 3, False), "input": (0, 0, False), "texture": (0, 0, True), "image": (1, 0, True),
    "math": (3, 1, False), "vector_math": (3, 0, False), "mix": (3, 2, False), "separate": (1, 0, False),
    "combine": (3, 0, False), "map_range": (5, 2, False), "clamp": (3, 0, False), "ramp": (1, 1, False),
    "transform": (1, 12, False), "checker": (4, 0, False), "gradient": (1, 0, False), "rgb_to_bw": (1, 0, False),
    "invert": (2, 0, False), "noise": (5, 2, False), "fresnel": (2, 1, False), "layer_weight": (2, 1, False),
    "voronoi": (4, 1, False), "wave": (5, 4, False), "magic": (3, 1, False),
    "curves": (2, 3, False), "brick": (4, 10, False), "hsv": (5, 0, False),
}
TABLE_OPS = ("ramp", "curves")   # the ops with a table of RAMP_SIZE RGBA entries
# each op's variants, the first the default (the C core's enums of nodes.h, in the same order:
# tests/test_nodes.py checks them against tracer._core.ENUMS)
NODE_VARIANTS = {
    "input": ("uv", "position", "object", "normal", "incoming"),
    "math": ("add", "subtract", "multiply", "divide", "multiply_add", "power", "logarithm", "sqrt", "inverse_sqrt",
             "absolute", "exponent", "minimum", "maximum", "less_than", "greater_than", "sign", "compare",
             "smooth_min", "smooth_max", "round", "floor", "ceil", "trunc", "fract", "modulo", "floored_modulo",
             "wrap", "snap", "pingpong", "sine", "cosine", "tangent", "arcsine", "arccosine", "arctangent",
             "arctan2", "sinh", "cosh", "tanh", "radians", "degrees"),
    "vector_math": ("add", "subtract", "multiply", "divide", "multiply_add", "cross_product", "project", "reflect",
                    "dot_product", "distance", "length", "scale", "normalize", "snap", "floor", "ceil", "modulo",
                    "wrap", "fraction", "absolute", "minimum", "maximum", "sine", "cosine", "tangent"),
    "mix": ("mix", "add", "multiply", "subtract", "screen", "divide", "difference", "exclusion", "darken", "lighten",
            "overlay", "dodge", "burn", "soft_light", "linear_light", "hue", "saturation", "value", "color"),
    "map_range": ("linear", "stepped", "smoothstep", "smootherstep"),
    "transform": ("point", "vector", "normal"),
    "gradient": ("linear", "quadratic", "easing", "diagonal", "radial", "quadratic_sphere", "spherical"),
    "separate": ("x", "y", "z"), "clamp": ("minmax", "range"), "ramp": ("constant", "linear"),
    "checker": ("color", "fac"), "noise": ("fac", "color"), "layer_weight": ("fresnel", "facing"),
    "voronoi": ("distance", "color", "position"), "wave": ("sine", "saw", "triangle"),
    "magic": ("color", "fac"), "brick": ("color", "fac"),
}
VORONOI_METRICS = ("euclidean", "manhattan", "chebyshev", "minkowski")   # voronoi's params[0]: the index
RAMP_SIZE = 256          # Cycles' ColorRamp table (nodes.h's TR_NODE_RAMP_SIZE)
MAX_NODE_ROWS = 1024     # a program's rows at most, a ramp's table included (nodes.h)


@dataclass
class NodeOp:
    """One row of a node program: its value (an RGB triple; a float is (f, f, f)) is `op` of the
    values of earlier rows (`inputs`, their indices) and of its constants.  Ops (Cycles' nodes of the
    same names; nodes.h): value (params: the RGB), input (variant: uv, position, object, normal, incoming), texture
    (`texture` at the hit), image (`texture`, an image, at the x, y of input 0), math, vector_math,
    mix (variant: the blend mode; params: clamp the factor, clamp the result), separate (x, y, z),
    combine, map_range (value, from min, from max, to min, to max; params: clamp, steps), clamp,
    ramp (params: 1 for the alpha; `table`: Cycles' 256 RGBA entries), transform (params: a 3x4 affine,
    row-major; variant point, vector, normal), checker (vector, colour 1, colour 2, scale), gradient,
    rgb_to_bw, invert (factor, colour), noise (Blender's Noise Texture, fBM: vector, scale, detail,
    roughness, distortion; params: lacunarity, normalize; variant fac or color), fresnel (ior, normal)
    and layer_weight (blend, normal; variant fresnel or facing) as Cycles' nodes, toward the viewer
    (params: 1 to use the normal input, else the hit's turned to the viewer), voronoi (Blender's
    Voronoi Texture, F1 of one octave: vector, scale, randomness, exponent; params: the metric's
    index in VORONOI_METRICS; variant distance, color or position), wave (Blender's Wave Texture:
    vector, scale, distortion, detail, detail scale; params: 1 for rings (else bands), the direction
    0-3 (x, y, z, then diagonal bands or spherical rings), the detail's roughness, the phase; variant
    the profile), magic (Blender's Magic Texture: vector, scale, distortion; params: the depth 0-10;
    variant color or fac), curves (Cycles' RGB Curves: factor, colour; params: the table's x range,
    1 to extrapolate past it; `table`: its 256 RGB entries, the fourth number of each unused), brick
    (Blender's Brick Texture: vector, colour 1, colour 2, mortar colour; params: scale, mortar size,
    mortar smooth, bias, brick width, row height, offset, offset frequency, squash, squash
    frequency; variant color or fac), hsv (Cycles' Hue/Saturation/Value: hue, saturation, value,
    factor, colour)."""
    op: Literal["value", "input", "texture", "image", "math", "vector_math", "mix", "separate", "combine",
                "map_range", "clamp", "ramp", "transform", "checker", "gradient", "rgb_to_bw", "invert", "noise",
                "fresnel", "layer_weight", "voronoi", "wave", "magic", "curves", "brick", "hsv"] = \
        param("value", "the operation")
    variant: str = param("", "the operation's variant (a math operation, a blend mode, ...; empty: the first)")
    inputs: list[int] = param([], "the earlier rows it reads, in the op's order")
    params: list[float] = param([], "its constants")
    texture: Optional[Union[CheckerTexture, ImageTexture, AttributeTexture]] = param(
        None, "texture and image: what it looks up")
    table: list[float] = param([], f"ramp and curves: {RAMP_SIZE} RGBA entries (Cycles' tables), 4 numbers each")


@dataclass
class NodeTexture:
    """A shader node graph (Blender's, compiled by the add-on) as a program evaluated at each shading
    point: its value is its last row's.  Cycles' SVM in spirit: every row an operation on the rows
    before it and on the hit (texture coordinates, position, normal)."""
    type: Literal["nodes"] = param("nodes", "texture kind")
    ops: list[NodeOp] = param([], "the program's rows, in order")


Texture = Union[CheckerTexture, ImageTexture, AttributeTexture, NodeTexture]


def uv_matrix(t: Union[CheckerTexture, ImageTexture]) -> np.ndarray:
    """A texture's 2 x 2 uv map R(rotation) diag(scale): (u', v') = uv_matrix(t) (u, v) + offset."""
    a = math.radians(t.rotation)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c * t.scale[0], -s * t.scale[1]], [s * t.scale[0], c * t.scale[1]]])
