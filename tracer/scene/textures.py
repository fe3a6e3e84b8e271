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


Texture = Union[CheckerTexture, ImageTexture, AttributeTexture]


def uv_matrix(t: Union[CheckerTexture, ImageTexture]) -> np.ndarray:
    """A texture's 2 x 2 uv map R(rotation) diag(scale): (u', v') = uv_matrix(t) (u, v) + offset."""
    a = math.radians(t.rotation)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c * t.scale[0], -s * t.scale[1]], [s * t.scale[0], c * t.scale[1]]])
